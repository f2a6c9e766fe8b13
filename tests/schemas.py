"""The JSON Schemas of docs/schemas/, loaded once, and ``validate(doc, kind)`` for any test to call.

``kind`` is the schema's file name without ``.schema.json``: ``scenario``, ``plan``, ``sweep``,
``schedule``, ``map``, ``placement``, ``batch-summary``.  The schemas refer to each other by their
``$id`` (``urn:graspless:schema:KIND``), resolved here from the same folder.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

from jsonschema import Draft202012Validator
from referencing import Registry, Resource

SCHEMAS = Path(__file__).resolve().parent.parent / "docs" / "schemas"


@functools.cache
def _schemas() -> dict[str, dict[str, Any]]:
    out = {}
    for path in sorted(SCHEMAS.glob("*.schema.json")):
        schema = json.loads(path.read_text())
        Draft202012Validator.check_schema(schema)
        out[path.name.removesuffix(".schema.json")] = schema
    return out


@functools.cache
def validator(kind: str) -> Draft202012Validator:
    """The draft 2020-12 validator of ``docs/schemas/KIND.schema.json`` (the others registered beside it)."""
    schemas = _schemas()
    if kind not in schemas:
        raise KeyError(f"no schema {kind!r} in {SCHEMAS} (have {sorted(schemas)})")
    registry: Registry = Registry().with_resources((s["$id"], Resource.from_contents(s)) for s in schemas.values())
    return Draft202012Validator(schemas[kind], registry=registry)


def errors(doc: Any, kind: str) -> list[str]:
    """Every violation of the schema, as ``path: message`` (empty when ``doc`` is valid)."""
    found = sorted(validator(kind).iter_errors(doc), key=lambda e: list(map(str, e.absolute_path)))
    return [f"{'/'.join(map(str, e.absolute_path)) or '(top)'}: {e.message}" for e in found]


def validate(doc: Any, kind: str) -> None:
    """Fail with every violation listed unless ``doc`` follows ``docs/schemas/KIND.schema.json``."""
    problems = errors(doc, kind)
    assert not problems, f"not a valid {kind} document:\n" + "\n".join(problems[:20])
