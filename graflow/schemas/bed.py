"""Bed geometry: the local downslope inclination ζ(x) and curvature κ(x).

The coordinate x is measured *along the bed* (arc length). ζ is the local
downslope inclination: positive ζ means the bed descends as x grows. The
curvature is κ = −dζ/dx (m-1). Inclinations are given in degrees in the
schema and returned in radians by :meth:`inclination`.

Three kinds, selected by ``kind``:

* :class:`ConstantBed` (``"constant"``): a uniform incline, κ = 0;
* :class:`SegmentedBed` (``"segments"``): straight segments joined by circular
  arcs of one radius R. The arc joining segments k and k+1 at x_j spans, in
  arc length, [x_j − R|Δζ|/2, x_j + R|Δζ|/2]; on it ζ varies linearly from
  ζ_k to ζ_{k+1}, so κ = −(ζ_{k+1} − ζ_k)/(R|Δζ|) (magnitude 1/R); κ = 0 on
  the straight parts;
* :class:`TableBed` (``"table"``): ζ tabulated and interpolated linearly,
  constant outside the table; κ piecewise constant (0 outside).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from graflow.schemas.base import (Real, as_array as _as_array, quiet as _quiet,
                                  NO_UNITS, SchemaModel, SchemaProblems, quantity)

__all__ = ["Bed", "BedSegment", "ConstantBed", "SegmentedBed", "TableBed"]

_INCLINATION_DOC = "downslope inclination ζ (positive: the bed descends as x grows), in degrees, in (-90, 90)"




class _BedBase(SchemaModel):
    """What every bed kind has besides its shape."""

    velocity: Real = quantity(
        0.0,
        description="velocity of the bed along itself, in m s-1 (a rotating drum's wall: ω R); basal "
        "friction acts on the flow's velocity relative to it",
        units="m s-1",
        symbol="u_b",
    )


class ConstantBed(_BedBase):
    """A straight bed of uniform inclination (κ = 0)."""

    kind: Literal["constant"] = quantity("constant", description="bed kind discriminator: 'constant'", units=NO_UNITS)
    inclination_deg: Real = quantity(
        0.0,
        alias="inclination",
        description=f"uniform {_INCLINATION_DOC}",
        units="degree",
        symbol="ζ",
        gt=-90.0,
        lt=90.0,
    )

    def inclination(self, x: np.ndarray | float) -> np.ndarray:
        """ζ(x) in radians (constant)."""
        return np.full_like(_as_array(x), math.radians(self.inclination_deg))

    def curvature(self, x: np.ndarray | float) -> np.ndarray:
        """κ(x) = 0 (m-1)."""
        return np.zeros_like(_as_array(x))


class BedSegment(SchemaModel):
    """One straight segment of a :class:`SegmentedBed`."""

    end: Real | None = quantity(
        None,
        description=(
            "x where this straight segment ends, in m (the first segment starts at -inf); "
            "may be omitted (null = +inf) only on the last segment. Beyond the last segment's "
            "end the bed keeps the last inclination"
        ),
        units="m",
    )
    inclination: Real = quantity(description=_INCLINATION_DOC, units="degree", symbol="ζ", gt=-90.0, lt=90.0)


class SegmentedBed(_BedBase):
    """Straight segments joined by circular arcs of radius ``arc_radius``."""

    kind: Literal["segments"] = quantity("segments", description="bed kind discriminator: 'segments'", units=NO_UNITS)
    segments: list[BedSegment] = quantity(
        description="straight segments in order of increasing x; ends strictly increasing", units=NO_UNITS, min_length=1
    )
    arc_radius: Real = quantity(
        description="radius R of the circular arcs joining consecutive segments, in m, > 0",
        units="m",
        symbol="R",
        gt=0.0,
    )

    @model_validator(mode="after")
    def _check_segments(self) -> SegmentedBed:
        problems = []
        for i, seg in enumerate(self.segments[:-1]):
            if seg.end is None:
                problems.append(
                    (
                        ("segments", i, "end"),
                        "only the last segment may omit its end (+inf); give this segment's end",
                        None,
                    )
                )
        if problems:
            raise SchemaProblems(problems)
        for i in range(1, len(self.segments)):
            prev, end = self.segments[i - 1].end, self.segments[i].end
            if end is not None and not end > prev:  # type: ignore[operator]
                problems.append(
                    (("segments", i, "end"), f"segment ends must be strictly increasing (previous end is {prev})", end)
                )
        if problems:
            raise SchemaProblems(problems)
        junctions, half = self.junctions(), self.arc_half_lengths()
        for j in range(len(junctions) - 1):
            if junctions[j] + half[j] > junctions[j + 1] - half[j + 1]:
                problems.append(
                    (
                        ("segments", j + 1, "end"),
                        (
                            f"the arc around x={junctions[j]} spans [{junctions[j] - half[j]:.6g}, "
                            f"{junctions[j] + half[j]:.6g}] and overlaps the arc around x={junctions[j + 1]} "
                            f"spanning [{junctions[j + 1] - half[j + 1]:.6g}, {junctions[j + 1] + half[j + 1]:.6g}]; "
                            "lengthen segment or reduce arc_radius"
                        ),
                        junctions[j + 1],
                    )
                )
        if problems:
            raise SchemaProblems(problems)
        return self

    def junctions(self) -> np.ndarray:
        """x of the junctions between consecutive segments (m), one per arc."""
        return np.array([s.end for s in self.segments[:-1]], dtype=float)

    def _angles(self) -> np.ndarray:
        return np.radians([s.inclination for s in self.segments])

    def arc_half_lengths(self) -> np.ndarray:
        """Half arc length R|Δζ|/2 of each junction arc (m)."""
        return 0.5 * self.arc_radius * np.abs(np.diff(self._angles()))

    @_quiet
    def inclination(self, x: np.ndarray | float) -> np.ndarray:
        """ζ(x) in radians."""
        x = _as_array(x)
        zeta = self._angles()
        junctions = self.junctions()
        out = zeta[np.searchsorted(junctions, x, side="right")]  # straight parts: exact segment angle
        for j, (xj, a) in enumerate(zip(junctions, self.arc_half_lengths(), strict=True)):
            if a > 0.0:
                on_arc = (x > xj - a) & (x < xj + a)
                out = np.where(on_arc, zeta[j] + (zeta[j + 1] - zeta[j]) * (x - (xj - a)) / (2.0 * a), out)
        return out

    def curvature(self, x: np.ndarray | float) -> np.ndarray:
        """κ(x) = −dζ/dx in m-1: ∓1/R on the arcs, 0 on the straight parts."""
        x = _as_array(x)
        out = np.zeros_like(x)
        for xj, a, dz in zip(self.junctions(), self.arc_half_lengths(), np.diff(self._angles()), strict=True):
            if a > 0.0:
                out = np.where((x >= xj - a) & (x < xj + a), -np.sign(dz) / self.arc_radius, out)
        return out


class TableBed(_BedBase):
    """Tabulated inclination, linear between points and constant outside."""

    kind: Literal["table"] = quantity("table", description="bed kind discriminator: 'table'", units=NO_UNITS)
    x: list[Real] = quantity(
        description="positions of the table points along the bed, in m, strictly increasing (at least 2)",
        units="m",
        min_length=2,
    )
    inclination_deg: list[Real] = quantity(
        alias="inclination",
        description=f"{_INCLINATION_DOC}, at each table point (same length as x)",
        units="degree",
        symbol="ζ",
    )

    @model_validator(mode="after")
    def _check_table(self) -> TableBed:
        problems = []
        if len(self.inclination_deg) != len(self.x):
            problems.append(
                (("inclination",), f"must have the same length as x ({len(self.x)})", len(self.inclination_deg))
            )
        for i in range(1, len(self.x)):
            if not self.x[i] > self.x[i - 1]:
                problems.append(
                    (("x", i), f"table x must be strictly increasing (previous value is {self.x[i - 1]})", self.x[i])
                )
        for i, v in enumerate(self.inclination_deg):
            if not -90.0 < v < 90.0:
                problems.append((("inclination", i), "inclination must be in (-90, 90) degree", v))
        if problems:
            raise SchemaProblems(problems)
        return self

    def inclination(self, x: np.ndarray | float) -> np.ndarray:
        """ζ(x) in radians, linear between table points, constant outside."""
        return np.interp(_as_array(x), self.x, np.radians(self.inclination_deg))

    @_quiet
    def curvature(self, x: np.ndarray | float) -> np.ndarray:
        """κ(x) = −dζ/dx in m-1, piecewise constant, 0 outside the table."""
        x = _as_array(x)
        xs = np.asarray(self.x)
        slopes = -np.diff(np.radians(self.inclination_deg)) / np.diff(xs)
        idx = np.searchsorted(xs, x, side="right") - 1
        inside = (idx >= 0) & (idx < len(slopes))
        return np.where(inside, slopes[np.clip(idx, 0, len(slopes) - 1)], 0.0)


#: Any bed kind, discriminated on ``kind``.
Bed = Annotated[ConstantBed | SegmentedBed | TableBed, Field(discriminator="kind")]
