"""Shared building blocks of the scene schema.

Every scene model derives from :class:`SchemaModel` (``extra="forbid"``,
``frozen=True``, non-finite floats rejected) and declares its fields with
:func:`quantity`, which attaches a human-readable description and a
``units`` entry (a UDUNITS string) to the field's JSON-schema metadata.

Units conventions
-----------------
* physical quantities carry their SI UDUNITS string (``"m"``, ``"s"``,
  ``"kg m-3"``, ...); dimensionless numbers carry ``"1"``;
* fields that are not physical quantities (names, titles, ``kind``
  discriminators, nested sub-models) carry the empty string ``""``;
* fields of the generic :class:`~graflow.schemas.profiles.Profile` family whose
  unit depends on which quantity is being profiled (thickness in m, velocity
  in m s-1) carry :data:`INHERITED_UNITS` (``"inherited"``): their unit is the
  one declared on the field holding the profile.

Model validators report problems by raising :class:`SchemaProblems`, which
carries each problem's location *relative to the model being validated*; the
scene loader (:mod:`graflow.schemas.loading`) joins it to the outer location
so that every message names the offending field exactly.
"""

from __future__ import annotations

import functools
import reprlib
from typing import Annotated, Any, Literal

import numpy as np

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, Strict, ValidationError,
                      WrapValidator)
from pydantic_core import PydanticCustomError

__all__ = [
    "Count",
    "Flag",
    "INHERITED_UNITS",
    "NO_UNITS",
    "SchemaModel",
    "Real",
    "SchemaProblems",
    "auto_or_real",
    "format_loc",
    "format_problem",
    "format_value",
    "quantity",
]

#: ``units`` entry of fields that are not physical quantities.
NO_UNITS = ""
#: ``units`` entry of profile fields whose unit is that of the profiled quantity.
INHERITED_UNITS = "inherited"

Loc = tuple[str | int, ...]


def _numpy_scalar(value: Any) -> Any:
    """A numpy number (not a numpy bool) as the Python number it holds; anything else as is."""
    if isinstance(value, np.generic) and not isinstance(value, np.bool_):
        return value.item()
    return value


# Strict input: pydantic's strict mode per field type. A number must be a number
# (an int or a float, never a bool nor a numeric string: `courant: true`, `limiter_theta: yes`
# and `courant: "0.4"` are errors); a count must be an integer (`cells: 50.0` is an error); a
# switch must be a bool (`dilatancy: 1` or `"yes"` is an error). Numpy scalars built in Python
# count as the Python number they hold (np.float64 is a float, np.int64 an int).
#: A real number: int or float, no bool, no string.
Real = Annotated[float, Strict(), BeforeValidator(_numpy_scalar)]
#: A count: an int, no float (not even 50.0), no bool, no string.
Count = Annotated[int, Strict(), BeforeValidator(_numpy_scalar)]
#: A switch: true or false only.
Flag = Annotated[bool, Strict()]


def auto_or_real(*, gt: float | None = None, ge: float | None = None,
                 le: float | None = None, lt: float | None = None) -> Any:
    """A :data:`Real` within the given bounds, or the string ``'auto'`` (a value the solver
    resolves by path, e.g. ``numerics.courant``). A refused value gives one error that says
    both what the number must be and that ``'auto'`` is allowed (not one error per member
    of the union)."""
    low, high = (gt, "(") if gt is not None else (ge, "[")
    top, close = (le, "]") if le is not None else (lt, ")")
    allowed = f"{high}{low:g}, {top:g}{close}"
    number = Annotated[float, Strict(), Field(gt=gt, ge=ge, le=le, lt=lt),
                       BeforeValidator(_numpy_scalar)]

    def one_error(value: Any, handler: Any) -> Any:
        try:
            return handler(value)
        except ValidationError as exc:
            plain = _numpy_scalar(value)
            if isinstance(plain, int | float) and not isinstance(plain, bool):
                bound = next(e["msg"] for e in exc.errors() if e["type"] != "literal_error")
                raise PydanticCustomError(
                    "auto_or_number", "{bound}, or 'auto'", {"bound": bound}) from None
            hint = ""
            if isinstance(plain, bool | np.bool_):
                hint = ", not a boolean (true/false/yes/no/on/off)"
            elif isinstance(plain, str):
                try:
                    float(plain)
                    hint = ", not a string: write the number without quotes"
                except ValueError:
                    pass
            raise PydanticCustomError(
                "auto_or_number", "Input should be 'auto' or a number in {allowed}{hint}",
                {"allowed": allowed, "hint": hint}) from None

    return Annotated[number | Literal["auto"], WrapValidator(one_error)]


class SchemaModel(BaseModel):
    """Base class of all scene models: strict keys, immutable, finite floats.

    A few fields use an alias (e.g. ``ConstantBed.inclination_deg`` is spelled
    ``inclination`` in scene files, where the Python name ``inclination`` is the
    method returning radians); models are validated and serialised by alias.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, serialize_by_alias=True)


def quantity(
    default: Any = ...,
    *,
    description: str,
    units: str,
    symbol: str | None = None,
    **constraints: Any,
) -> Any:
    """Declare a schema field with its description, units and optional symbol.

    ``constraints`` are passed on to :func:`pydantic.Field` (``gt``, ``le``,
    ``min_length``, ``pattern``, ``default_factory``, ``discriminator``, ...).
    """
    extra: dict[str, str] = {"units": units}
    if symbol is not None:
        extra["symbol"] = symbol
    if "default_factory" in constraints:
        return Field(description=description, json_schema_extra=extra, **constraints)
    return Field(default, description=description, json_schema_extra=extra, **constraints)


class SchemaProblems(ValueError):
    """One or more located problems found by a model validator.

    ``problems`` is a list of ``(loc, message, value)`` with ``loc`` relative to
    the model that raised it (``()`` = the model itself); ``value`` is the
    offending value, or :data:`NOTHING` when there is none worth showing.
    """

    NOTHING: Any = object()

    def __init__(self, problems: list[tuple[Loc, str, Any]]):
        self.problems = list(problems)
        super().__init__("; ".join(self.lines()))

    @classmethod
    def single(cls, loc: Loc, message: str, value: Any = NOTHING) -> SchemaProblems:
        """Build an exception holding exactly one problem."""
        return cls([(loc, message, value)])

    def lines(self) -> list[str]:
        """Problems formatted as ``loc: message (got value)`` strings."""
        return [format_problem(loc, msg, value) for loc, msg, value in self.problems]


def format_loc(loc: Loc) -> str:
    """Dotted location with list indices as ``[i]``: ``gauges.stations[0].x``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "<scene>"


_SHORT_REPR = reprlib.Repr()
_SHORT_REPR.maxlevel = 3
_SHORT_REPR.maxdict = _SHORT_REPR.maxlist = _SHORT_REPR.maxtuple = _SHORT_REPR.maxset = 8
_SHORT_REPR.maxstring = _SHORT_REPR.maxlong = _SHORT_REPR.maxother = 100


def format_value(value: Any, limit: int = 80) -> str:
    """Short ``repr`` of an offending value, truncated to ``limit`` characters.

    The repr is built bounded (a few levels and items of a container, reprlib), never in
    full: an offending value may be huge (a long table) or a YAML alias bomb."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        text = f"<an integer of about {int(value.bit_length() * 0.30103) + 1} digits>"
    elif isinstance(value, (bool, int, float, type(None))):
        text = repr(value)
    else:
        text = _SHORT_REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def format_problem(loc: Loc, message: str, value: Any = SchemaProblems.NOTHING) -> str:
    """One problem line: ``loc: message (got value)``."""
    line = f"{format_loc(loc)}: {message}"
    if value is not SchemaProblems.NOTHING:
        line += f" (got {format_value(value)})"
    return line


def as_array(x: np.ndarray | float) -> np.ndarray:
    """Positions or values as a float array."""
    return np.asarray(x, dtype=float)


def quiet(func):
    """Masked evaluation (beds, shapes) computes on whole arrays and selects with masks:
    overflow in the discarded entries (tiny arcs, subnormal rise widths) must not warn."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with np.errstate(over="ignore", divide="ignore", invalid="ignore", under="ignore"):
            return func(*args, **kwargs)

    return wrapper
