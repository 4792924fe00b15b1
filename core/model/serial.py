"""Results as JSON, declared once: a result is a frozen dataclass, and its JSON form and
schema are pydantic's reading of its fields (`to_json`, `schema_of`). The package's
report, the job's stored result and the API's answers all go through here, and the API
reads a stored result back into the same dataclass to serve it, so a field's name, type
and meaning live in one place.

Annotations on a field say what JSON cannot: `Num9` and `Num6` round a float on the
way out (9 or 6 decimals) and write a non-finite one as null, reading null back as
infinity; `Pairs` writes ``((key, value), ...)`` as an object. A field not written is
annotated ``Field(exclude=True)`` and has a default, so that the JSON reads back; a
field named otherwise in JSON has ``Field(alias=...)`` and its class ``BY_ALIAS``."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BeforeValidator, ConfigDict, PlainSerializer, TypeAdapter


def _rounder(digits: int) -> PlainSerializer:
    def out(value: float) -> float | None:
        return round(float(value), digits) if math.isfinite(value) else None

    return PlainSerializer(out, return_type=float | None)


def _infinite_when_null(value: Any) -> Any:
    return math.inf if value is None else value


def _pairs_out(pairs: tuple[tuple[str, float], ...]) -> dict[str, float | None]:
    return {key: (round(float(v), 9) if math.isfinite(v) else None) for key, v in pairs}


def _pairs_in(value: Any) -> Any:
    if isinstance(value, dict):
        return tuple((k, _infinite_when_null(v)) for k, v in value.items())
    return value


# the config of a result whose fields have an alias: JSON names them by it
BY_ALIAS = ConfigDict(serialize_by_alias=True)
Num9 = Annotated[float, BeforeValidator(_infinite_when_null), _rounder(9)]
Num6 = Annotated[float, BeforeValidator(_infinite_when_null), _rounder(6)]
Pairs = Annotated[
    tuple[tuple[str, float], ...],
    BeforeValidator(_pairs_in),
    PlainSerializer(_pairs_out, return_type=dict[str, float | None]),
]


_ADAPTERS: dict[type[Any], TypeAdapter[Any]] = {}


def schema_of(kind: type[Any]) -> TypeAdapter[Any]:
    """The pydantic adapter of a result type (built once per type)."""
    adapter = _ADAPTERS.get(kind)
    if adapter is None:
        adapter = _ADAPTERS[kind] = TypeAdapter(kind)
    return adapter


def to_json(value: Any) -> Any:
    """``value`` (a result dataclass) as JSON-ready Python: dicts, lists, numbers."""
    return schema_of(type(value)).dump_python(value, mode="json", by_alias=True)


def from_json(kind: type[Any], data: Any) -> Any:
    """The result of type ``kind`` that ``data`` (its `to_json` form) writes."""
    return schema_of(kind).validate_python(data)
