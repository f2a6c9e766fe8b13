"""The panel's typed numbers are checked in words: the field's label and its limit, never a constant's name."""

from __future__ import annotations

import math

import pytest

from app.web import fields
from solver import ScenarioError


@pytest.mark.parametrize(
    ("field", "typed", "message"),
    [
        (fields.FINGER_MU, 1e9, "Finger \N{GREEK SMALL LETTER MU}: at most 100 (typed 1e+09)"),
        (fields.ENV_MU, -0.3, "Environment \N{GREEK SMALL LETTER MU}: at least 0 (typed -0.3)"),
        (fields.FINGER_MU, 1e-6, "Finger \N{GREEK SMALL LETTER MU}: 0 (frictionless) or at least 0.0001 (typed 1e-06)"),
        (fields.F_MAX, 0.0, "Finger f_max [N]: more than 0 (typed 0)"),
        (fields.CONE_EDGES, 6.5, "Cone edges s: a whole number (typed 6.5)"),
        (fields.CONE_EDGES, 129, "Cone edges s: at most 128 (typed 129)"),
        (fields.MASS, math.inf, "Mass [kg]: must be a number more than 0 and at most 1e+12, got inf"),
    ],
)
def test_a_refusal_names_the_field_and_its_limit_in_words(field: fields.Field, typed: float, message: str) -> None:
    with pytest.raises(ScenarioError) as err:
        field.check(typed)
    assert str(err.value) == message
    assert "MAX_" not in str(err.value) and "MIN_" not in str(err.value)


def test_a_value_within_the_limits_is_applied_exactly_as_typed() -> None:
    assert fields.GRAVITY.check(9.8125) == 9.8125
    assert fields.ENV_MU.check(0) == 0.0
    assert fields.BOX.check_all((2.0, 0.25, 1.0), 3) == (2.0, 0.25, 1.0)
    with pytest.raises(ScenarioError, match=r"^Box a, b, c \[m\]: more than 0"):
        fields.BOX.check_all((2.0, -1.0, 1.0), 3)
