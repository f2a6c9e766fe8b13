"""Hypothesis strategies: generated scenarios of boxes with fingers on their faces."""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

FACES = ("+x", "-x", "+y", "-y", "+z")


@st.composite
def finger_point(draw: st.DrawFn, size: list[float]) -> list[float]:
    a, b, c = (s / 2 for s in size)
    face = draw(st.sampled_from(FACES))
    u = draw(st.floats(-0.8, 0.8))
    v = draw(st.floats(-0.8, 0.8))
    return {
        "+x": [a, u * b, v * c],
        "-x": [-a, u * b, v * c],
        "+y": [u * a, b, v * c],
        "-y": [u * a, -b, v * c],
        "+z": [u * a, v * b, c],
    }[face]


@st.composite
def scenarios(draw: st.DrawFn, n_min: int = 2, n_max: int = 3) -> dict[str, Any]:
    size = [draw(st.floats(0.5, 3.0)) for _ in range(3)]
    n = draw(st.integers(n_min, n_max))
    fingers = [
        {"point": draw(finger_point(size)), "mu": draw(st.floats(0.1, 1.0)), "f_max": draw(st.floats(1.0, 20.0))}
        for _ in range(n)
    ]
    kind = draw(st.sampled_from(["slide", "slide", "still", "tumble"]))
    if kind == "slide":
        import math

        t = draw(st.floats(0, 2 * math.pi))
        motion: dict[str, Any] = {"linear": [math.cos(t), math.sin(t), 0.0]}
    elif kind == "still":
        motion = {}
    else:
        motion = {"angular": [0, 1, 0], "about": [size[0] / 2, 0, -size[2] / 2]}
    return _box_scenario(draw, size, fingers, motion)


def _box_scenario(
    draw: st.DrawFn, size: list[float], fingers: list[dict[str, Any]], motion: dict[str, Any]
) -> dict[str, Any]:
    """A box of ``size`` on the floor with ``fingers`` and ``motion``; its mass, the floor's mu and the
    cone edges drawn."""
    return {
        "format": "graspless-scenario/1",
        "object": {"shape": {"box": size}, "mass": draw(st.floats(0.2, 5.0))},
        "environment": {"floor": {"mu": draw(st.floats(0.05, 0.6))}},
        "motion": motion,
        "gravity": 9.8,
        "fingers": fingers,
        "model": {"cone_edges": draw(st.sampled_from([4, 6, 8]))},
    }


@st.composite
def mirrored_scenarios(draw: st.DrawFn) -> dict[str, Any]:
    """A box on the floor with two fingers at (x, +-y, z) on its +-y faces, perhaps a third on the plane
    y = 0, and a motion that keeps the mirror symmetry (a slide along x, none, a tumble about y)."""
    size = [draw(st.floats(0.5, 3.0)) for _ in range(3)]
    a, b, c = (s / 2 for s in size)
    u, v = draw(st.floats(-0.8, 0.8)), draw(st.floats(-0.8, 0.8))
    mu, f_max = draw(st.floats(0.1, 1.0)), draw(st.floats(1.0, 20.0))
    fingers: list[dict[str, Any]] = [
        {"point": [u * a, b, v * c], "mu": mu, "f_max": f_max},
        {"point": [u * a, -b, v * c], "mu": mu, "f_max": f_max},
    ]
    if draw(st.booleans()):
        fingers.insert(
            draw(st.integers(0, 2)),
            {
                "point": [a, 0.0, draw(st.floats(-0.8, 0.8)) * c],
                "mu": draw(st.floats(0.1, 1.0)),
                "f_max": draw(st.floats(1.0, 20.0)),
            },
        )
    motion: dict[str, Any] = draw(
        st.sampled_from(
            [
                {"linear": [1.0, 0.0, 0.0]},
                {"linear": [-1.0, 0.0, 0.0]},
                {},
                {"angular": [0, 1, 0], "about": [a, 0, -c]},
            ]
        )
    )
    return _box_scenario(draw, size, fingers, motion)
