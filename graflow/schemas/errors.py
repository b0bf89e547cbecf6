"""Invalid-scene errors: :class:`SceneError` and the translation of pydantic's validation
errors into one line per problem, with the field's path, the value and what is allowed.

Kept apart from :mod:`graflow.schemas.loading` (which reads files) so that the scene model
can raise it without importing the loaders.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from graflow.schemas.base import SchemaProblems, format_problem

__all__ = ["SceneError"]

_NOTHING = SchemaProblems.NOTHING


class SceneError(ValueError):
    """An invalid scene (or an unreadable scene file).

    ``errors`` holds one message per problem; ``str()`` joins them with newlines.
    ``source`` is the file the scene came from, if any.
    """

    def __init__(self, errors: list[str], source: str | Path | None = None):
        self.errors = list(errors)
        self.source = None if source is None else str(source)
        super().__init__("\n".join(self.errors))

    @classmethod
    def from_validation_error(cls, exc: ValidationError, root: type[BaseModel],
                              source: str | Path | None = None) -> SceneError:
        """Convert a pydantic error on the model ``root`` (the :class:`Scene`) into one line
        per problem."""
        return cls(_describe(exc, root), source=source)


def _model_members(tp: Any) -> list[type[BaseModel]]:
    """Model classes of a (possibly Annotated / Optional / union) annotation."""
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return [m for arg in typing.get_args(tp) for m in _model_members(arg)]
    return []


def _strip(tp: Any) -> Any:
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return _strip(args[0])
    return tp


def _kind_of(model: type[BaseModel]) -> str | None:
    field = model.model_fields.get("kind")
    return None if field is None else field.default


def _resolve(loc: tuple[str | int, ...], root: type[BaseModel]
             ) -> tuple[tuple[str | int, ...], type[BaseModel] | None]:
    """Drop discriminator tags from a pydantic location in ``root``; return it and the model
    owning the last element."""
    out: list[str | int] = []
    tp: Any = root
    owner: type[BaseModel] | None = None
    for part in loc:
        tp = _strip(tp)
        members = _model_members(tp)
        if len(members) > 1 and isinstance(part, str):
            tagged = [m for m in members if _kind_of(m) == part]
            if tagged:
                tp = tagged[0]
                continue
        out.append(part)
        if typing.get_origin(tp) is list and isinstance(part, int):
            tp = typing.get_args(tp)[0]
        elif isinstance(tp, type) and issubclass(tp, BaseModel) and isinstance(part, str):
            owner = tp
            field = next((f for n, f in tp.model_fields.items() if (f.alias or n) == part), None)
            tp = None if field is None else field.annotation
        else:
            owner, tp = None, None
    return tuple(out), owner


def _allowed(model: type[BaseModel]) -> str:
    return ", ".join(f.alias or n for n, f in model.model_fields.items())


def _strict_hint(kind: str, value: Any) -> str:
    """Why a strict field refused a value that lax parsing would have taken."""
    if kind not in ("float_type", "int_type", "bool_type"):
        return ""
    if isinstance(value, bool):
        return ", not a boolean (true/false/yes/no/on/off)"
    if isinstance(value, str):
        if kind == "bool_type":
            return ", not a string: write true or false without quotes"
        return ", not a string: write the number without quotes"
    if kind == "int_type" and isinstance(value, float):
        return ", not a float: a count is written without a decimal point"
    if kind == "bool_type" and isinstance(value, int | float):
        return ", not a number: write true or false"
    return ""


def _describe(exc: ValidationError, root: type[BaseModel]) -> list[str]:
    lines: list[str] = []
    for err in exc.errors():
        loc, owner = _resolve(tuple(err["loc"]), root)
        original = err.get("ctx", {}).get("error")
        if isinstance(original, SchemaProblems):
            for sub_loc, message, value in original.problems:
                lines.append(format_problem(loc + tuple(sub_loc), message, value))
            continue
        message = err["msg"].removeprefix("Value error, ")
        value = err.get("input", _NOTHING)
        if err["type"] == "extra_forbidden":
            line = format_problem(loc, "unknown field", value)
            if owner is not None:
                line += f"; allowed fields: {_allowed(owner)}"
            lines.append(line)
            continue
        if err["type"] == "missing" or isinstance(value, Mapping | BaseModel):
            value = _NOTHING
        lines.append(format_problem(loc, message + _strict_hint(err["type"], value), value))
    return lines
