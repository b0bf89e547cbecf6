"""Initial-condition profiles q(x) built from a background, shapes and a table.

A :class:`Profile` is generic: its values are in the unit of the quantity it
describes (the ``thickness`` of an initial layer in m, its ``velocity`` in
m s-1). Field metadata therefore carries ``units="inherited"`` for values and
``"m"`` for positions along the bed.

``Profile.evaluate(x) = background + Σ shapes(x) + table(x)``, where the table
is interpolated linearly and contributes 0 outside its x range.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from graflow.schemas.base import (Real, as_array as _as_array, quiet as _quiet,
                                  INHERITED_UNITS, NO_UNITS, SchemaModel, SchemaProblems, quantity)

__all__ = ["Box", "Gaussian", "Profile", "ProfileTable", "Ramp", "Shape", "Trapezoid"]

_VALUE_UNITS = "in the unit of the profiled quantity (m for a thickness, m s-1 for a velocity)"




def _check_order(pairs: list[tuple[str, float, str, float]], strict: bool) -> None:
    """Raise if ``lo < hi`` (strict) or ``lo <= hi`` fails for (lo_name, lo, hi_name, hi) pairs."""
    problems = []
    for lo_name, lo, hi_name, hi in pairs:
        if (strict and not hi > lo) or (not strict and not hi >= lo):
            rel = ">" if strict else ">="
            problems.append(((hi_name,), f"must be {rel} {lo_name} ({lo})", hi))
    if problems:
        raise SchemaProblems(problems)


class Box(SchemaModel):
    """``value`` on [start, end), 0 outside."""

    kind: Literal["box"] = quantity("box", description="shape kind discriminator: 'box'", units=NO_UNITS)
    start: Real = quantity(description="left end of the box (included), in m", units="m")
    end: Real = quantity(description="right end of the box (excluded), in m, > start", units="m")
    value: Real = quantity(description=f"value inside the box, {_VALUE_UNITS}", units=INHERITED_UNITS)

    @model_validator(mode="after")
    def _check(self) -> Box:
        _check_order([("start", self.start, "end", self.end)], strict=True)
        return self

    @_quiet
    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Shape values at x."""
        x = _as_array(x)
        return np.where((x >= self.start) & (x < self.end), self.value, 0.0)


class Trapezoid(SchemaModel):
    """Linear rise 0→value on [start, top_start], plateau, linear fall to 0 on [top_end, end]."""

    kind: Literal["trapezoid"] = quantity(
        "trapezoid", description="shape kind discriminator: 'trapezoid'", units=NO_UNITS
    )
    start: Real = quantity(description="where the rise from 0 begins, in m", units="m")
    top_start: Real = quantity(description="where the plateau begins, in m, >= start", units="m")
    top_end: Real = quantity(description="where the plateau ends, in m, >= top_start", units="m")
    end: Real = quantity(description="where the fall reaches 0, in m, >= top_end and > start", units="m")
    value: Real = quantity(description=f"plateau value, {_VALUE_UNITS}", units=INHERITED_UNITS)

    @model_validator(mode="after")
    def _check(self) -> Trapezoid:
        _check_order(
            [
                ("start", self.start, "top_start", self.top_start),
                ("top_start", self.top_start, "top_end", self.top_end),
                ("top_end", self.top_end, "end", self.end),
            ],
            strict=False,
        )
        _check_order([("start", self.start, "end", self.end)], strict=True)
        return self

    @_quiet
    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Shape values at x (0 outside [start, end])."""
        x = _as_array(x)
        out = np.zeros_like(x)
        if self.top_start > self.start:
            rise = (x >= self.start) & (x < self.top_start)
            # the fraction first: value × (x − start) can underflow for tiny widths and values
            out = np.where(rise, self.value * ((x - self.start) / (self.top_start - self.start)),
                           out)
        out = np.where((x >= self.top_start) & (x <= self.top_end), self.value, out)
        if self.end > self.top_end:
            fall = (x > self.top_end) & (x <= self.end)
            out = np.where(fall, self.value * ((self.end - x) / (self.end - self.top_end)), out)
        return out


class Ramp(SchemaModel):
    """Linear from value_start at start to value_end at end on [start, end], 0 outside."""

    kind: Literal["ramp"] = quantity("ramp", description="shape kind discriminator: 'ramp'", units=NO_UNITS)
    start: Real = quantity(description="left end of the ramp (included), in m", units="m")
    end: Real = quantity(description="right end of the ramp (included), in m, > start", units="m")
    value_start: Real = quantity(description=f"value at start, {_VALUE_UNITS}", units=INHERITED_UNITS)
    value_end: Real = quantity(description=f"value at end, {_VALUE_UNITS}", units=INHERITED_UNITS)

    @model_validator(mode="after")
    def _check(self) -> Ramp:
        _check_order([("start", self.start, "end", self.end)], strict=True)
        return self

    @_quiet
    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Shape values at x."""
        x = _as_array(x)
        s = (x - self.start) / (self.end - self.start)
        inside = (x >= self.start) & (x <= self.end)
        return np.where(inside, self.value_start + (self.value_end - self.value_start) * s, 0.0)


class Gaussian(SchemaModel):
    """``amplitude · exp(−((x − centre)/width)²)``: smooth data for convergence tests."""

    kind: Literal["gaussian"] = quantity("gaussian", description="shape kind discriminator: 'gaussian'", units=NO_UNITS)
    centre: Real = quantity(description="centre of the bump, in m", units="m")
    width: Real = quantity(description="e-folding half width of the bump, in m, > 0", units="m", gt=0.0)
    amplitude: Real = quantity(description=f"peak value, {_VALUE_UNITS}", units=INHERITED_UNITS)

    @_quiet
    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Shape values at x."""
        x = _as_array(x)
        return self.amplitude * np.exp(-(((x - self.centre) / self.width) ** 2))


#: Any shape, discriminated on ``kind``.
Shape = Annotated[Box | Trapezoid | Ramp | Gaussian, Field(discriminator="kind")]


class ProfileTable(SchemaModel):
    """Tabulated values, interpolated linearly, 0 outside [x[0], x[-1]]."""

    x: list[Real] = quantity(
        description="positions of the table points, in m, strictly increasing (at least 2)", units="m", min_length=2
    )
    values: list[Real] = quantity(
        description=f"values at the table points (same length as x), {_VALUE_UNITS}", units=INHERITED_UNITS
    )

    @model_validator(mode="after")
    def _check(self) -> ProfileTable:
        problems = []
        if len(self.values) != len(self.x):
            problems.append((("values",), f"must have the same length as x ({len(self.x)})", len(self.values)))
        for i in range(1, len(self.x)):
            if not self.x[i] > self.x[i - 1]:
                problems.append(
                    (("x", i), f"table x must be strictly increasing (previous value is {self.x[i - 1]})", self.x[i])
                )
        if problems:
            raise SchemaProblems(problems)
        return self

    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Interpolated values at x (0 outside the table range)."""
        return np.interp(_as_array(x), self.x, self.values, left=0.0, right=0.0)


class Profile(SchemaModel):
    """A profile q(x) = background + Σ shapes + table; zero by default."""

    background: Real = quantity(0.0, description=f"uniform background value, {_VALUE_UNITS}", units=INHERITED_UNITS)
    shapes: list[Shape] = quantity(
        default_factory=list,
        description="shapes added to the background (box, trapezoid, ramp, gaussian)",
        units=NO_UNITS,
    )
    table: ProfileTable | None = quantity(
        None, description="optional table added to the background and shapes (0 outside its range)", units=NO_UNITS
    )

    @_quiet  # an overflowing sum is reported by the scene validator as non-finite
    def evaluate(self, x: np.ndarray | float) -> np.ndarray:
        """Profile values at x (same shape as x)."""
        x = _as_array(x)
        out = np.full_like(x, self.background)
        for shape in self.shapes:
            out = out + shape.evaluate(x)
        if self.table is not None:
            out = out + self.table.evaluate(x)
        return out
