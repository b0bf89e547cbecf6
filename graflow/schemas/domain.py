"""The 1-D computational domain along the bed and its boundary conditions."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import model_validator

from graflow.schemas.base import Count, Real, NO_UNITS, SchemaModel, SchemaProblems, quantity

__all__ = ["Boundary", "Domain"]

#: Boundary condition at one end of the domain.
Boundary = Literal["wall", "outflow", "periodic"]


class Domain(SchemaModel):
    """Uniform grid of ``cells`` finite volumes on [origin, origin + length]."""

    length: Real = quantity(description="domain length along the bed, in m, > 0", units="m", symbol="L", gt=0.0)
    cells: Count = quantity(
        description="number of finite-volume cells, in [2, 10_000_000]", units="1", ge=2, le=10_000_000
    )
    origin: Real = quantity(0.0, description="x of the left end, measured along the bed, in m", units="m")
    left: Boundary = quantity(
        "wall", description="left boundary condition: 'wall', 'outflow' or 'periodic'", units=NO_UNITS
    )
    right: Boundary = quantity(
        "wall", description="right boundary condition: 'wall', 'outflow' or 'periodic'", units=NO_UNITS
    )
    geometry: Literal["cartesian", "axisymmetric"] = quantity(
        "cartesian",
        description="'cartesian' (a plane flow per unit width) or 'axisymmetric' (x is the radius r >= 0 "
        "from the axis, a radially spreading flow on a level bed; the left end at r = 0 must be a wall)",
        units=NO_UNITS,
    )

    @model_validator(mode="after")
    def _check_axisymmetric(self) -> Domain:
        if self.geometry == "axisymmetric":
            if self.origin < 0.0:
                raise SchemaProblems.single(
                    ("origin",), "an axisymmetric domain starts at a radius >= 0", self.origin)
            if self.left == "periodic":
                raise SchemaProblems.single(
                    ("left",), "an axisymmetric domain cannot be periodic: use 'wall' at r = 0", self.left)
            if self.origin == 0.0 and self.left != "wall":
                raise SchemaProblems.single(
                    ("left",), "the axis r = 0 is a symmetry line: left must be 'wall'", self.left)
        return self

    @model_validator(mode="after")
    def _check_periodic(self) -> Domain:
        if (self.left == "periodic") != (self.right == "periodic"):
            end, other, value = (
                ("left", "right", self.right) if self.left == "periodic" else ("right", "left", self.left)
            )
            raise SchemaProblems.single(
                (other,), f"{end} is 'periodic', so {other} must be 'periodic' too (periodic needs both ends)", value
            )
        return self

    @property
    def dx(self) -> float:
        """Cell width length/cells (m)."""
        return self.length / self.cells

    def cell_centres(self) -> np.ndarray:
        """x of the cell centres, origin + (i + 0.5) dx, i = 0..cells-1 (m)."""
        return self.origin + (np.arange(self.cells) + 0.5) * self.dx

    def cell_edges(self) -> np.ndarray:
        """x of the cells+1 cell edges, origin + i dx (m)."""
        return self.origin + np.arange(self.cells + 1) * self.dx
