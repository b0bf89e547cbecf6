"""Material properties of the two media: the interstitial fluid and the grains.

Grain rheologies, selected by ``kind``:

* :class:`CoulombRheology` (``"coulomb"``): constant basal friction tan δ;
* :class:`MuIRheology` (``"mu_i"``): the μ(I) law of Jop, Forterre & Pouliquen
  in the depth-averaged form of Gray & Edwards (2014),
  μ(I) = μ1 + (μ2 − μ1)/(I0/I + 1), with the dimensionally corrected scale
  I0 = 5βd/(2𝓛√φ^g) (Eq. 83).

The grains of the saturated mixture layer (:class:`~graflow.schemas.mixture.Mixture`)
may instead follow :class:`MuIvRheology` (``"mu_iv"``): the μ(Iv) law of Boyer,
Guazzelli & Pouliquen (2011), paper Eq. 86,
μ(Iv) = μ1^s + (μ2^s − μ1^s)/(I0^s/Iv + 1) + Iv + (5/2) φ^c √Iv, with the viscous
number Iv = η^f γ̇^s / p^p.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from graflow.physics.friction import mu_of_inertial_number
from graflow.physics.mixture import mu_of_viscous_number
from graflow.schemas.base import Real, NO_UNITS, SchemaModel, SchemaProblems, quantity

__all__ = ["CoulombRheology", "Fluid", "Grains", "MuIRheology", "MuIvRheology", "Rheology"]


class Fluid(SchemaModel):
    """The interstitial / free-surface fluid (Newtonian, shallow water)."""

    density: Real = quantity(
        1000.0, description="fluid density, in kg m-3, in (0, 1e5]", units="kg m-3", symbol="ρ^f", gt=0.0, le=1e5
    )
    viscosity: Real = quantity(
        1.0e-3, description="dynamic viscosity, in Pa s, in (0, 1e4]", units="Pa s", symbol="η^f", gt=0.0, le=1e4
    )
    manning_n: Real = quantity(
        0.0,
        description="Manning bed-roughness coefficient, in s m-1/3, in [0, 1] (0 = frictionless)",
        units="s m-1/3",
        symbol="n",
        ge=0.0,
        le=1.0,
    )


class CoulombRheology(SchemaModel):
    """Coulomb basal friction with a constant friction angle δ."""

    kind: Literal["coulomb"] = quantity("coulomb", description="rheology kind discriminator: 'coulomb'", units=NO_UNITS)
    friction_angle: Real = quantity(
        description="basal friction angle δ, in degrees, in (0, 90)", units="degree", symbol="δ", gt=0.0, lt=90.0
    )

    @property
    def tan_delta(self) -> float:
        """Basal friction coefficient tan δ (dimensionless)."""
        return math.tan(math.radians(self.friction_angle))


class MuIRheology(SchemaModel):
    """μ(I) friction law, μ(I) = μ1 + (μ2 − μ1)/(I0/I + 1)."""

    kind: Literal["mu_i"] = quantity("mu_i", description="rheology kind discriminator: 'mu_i'", units=NO_UNITS)
    mu1: Real = quantity(
        description="static friction coefficient μ1 = tan ζ1 (limit I → 0), dimensionless, > 0",
        units="1",
        symbol="μ1",
        gt=0.0,
    )
    mu2: Real = quantity(
        description="dynamic friction coefficient μ2 = tan ζ2 (limit I → ∞), dimensionless, > mu1",
        units="1",
        symbol="μ2",
        gt=0.0,
    )
    beta: Real = quantity(
        0.136,
        description="dimensionless constant β of the h_stop law (Pouliquen 1999), > 0",
        units="1",
        symbol="β",
        gt=0.0,
    )
    length_scale: Real = quantity(
        0.825e-3,
        description="characteristic length 𝓛 of the h_stop law (Gray & Edwards 2014), in m, > 0",
        units="m",
        symbol="𝓛",
        gt=0.0,
    )

    @model_validator(mode="after")
    def _check(self) -> MuIRheology:
        if not self.mu2 > self.mu1:
            raise SchemaProblems.single(("mu2",), f"must be greater than mu1 ({self.mu1})", self.mu2)
        return self

    def inertial_number_scale(self, diameter: float, volume_fraction: float) -> float:
        """I0 = 5βd/(2𝓛√φ^g) (dimensionless), for grain diameter d (m) and volume fraction φ^g."""
        return 5.0 * self.beta * diameter / (2.0 * self.length_scale * math.sqrt(volume_fraction))

    def friction_coefficient(self, inertial_number: np.ndarray | float, i0: float) -> np.ndarray:
        """μ(I) = μ1 + (μ2 − μ1) I/(I0 + I), vectorised; μ(0) = μ1."""
        i = np.asarray(inertial_number, dtype=float)
        return mu_of_inertial_number.py_func(i, self.mu1, self.mu2, i0)


class MuIvRheology(SchemaModel):
    """μ(Iv) friction law of fluid-saturated grains (Boyer et al. 2011; paper Eq. 86).

    μ(Iv) = μ1^s + (μ2^s − μ1^s)/(I0^s/Iv + 1) + Iv + (5/2) φ^c √Iv, where Iv is the
    viscous number and φ^c the critical volume fraction of ``mixture``.
    """

    kind: Literal["mu_iv"] = quantity("mu_iv", description="rheology kind discriminator: 'mu_iv'", units=NO_UNITS)
    mu1: Real = quantity(
        0.32,
        description="friction coefficient μ1^s of the saturated grains (limit Iv → 0), dimensionless, > 0",
        units="1",
        symbol="μ1^s",
        gt=0.0,
    )
    mu2: Real = quantity(
        0.7,
        description="friction coefficient μ2^s of the saturated grains (Eq. 86), dimensionless, > mu1",
        units="1",
        symbol="μ2^s",
        gt=0.0,
    )
    i0: Real = quantity(
        0.005,
        description="viscous-number scale I0^s of the μ(Iv) law (Eq. 86), dimensionless, > 0",
        units="1",
        symbol="I0^s",
        gt=0.0,
    )

    @model_validator(mode="after")
    def _check(self) -> MuIvRheology:
        if not self.mu2 > self.mu1:
            raise SchemaProblems.single(("mu2",), f"must be greater than mu1 ({self.mu1})", self.mu2)
        return self

    def friction_coefficient(
        self, viscous_number: np.ndarray | float, critical_volume_fraction: float
    ) -> np.ndarray:
        """μ(Iv) of Eq. 86, vectorised; μ(0) = μ1^s (Iv clipped at 0)."""
        iv = np.maximum(np.asarray(viscous_number, dtype=float), 0.0)
        return _MU_IV(iv, self.mu1, self.mu2, self.i0, critical_volume_fraction)


#: the registry's μ(Iv) (graflow.physics.laws), elementwise
# the Python function (py_func; under NUMBA_DISABLE_JIT=1 the function itself)
_MU_IV = np.vectorize(getattr(mu_of_viscous_number, "py_func", mu_of_viscous_number),
                      otypes=[float])

#: Any grain rheology, discriminated on ``kind``.
Rheology = Annotated[CoulombRheology | MuIRheology, Field(discriminator="kind")]


class Grains(SchemaModel):
    """Monodisperse grains (Savage–Hutter avalanche layer)."""

    diameter: Real = quantity(description="grain diameter, in m, in (0, 1]", units="m", symbol="d", gt=0.0, le=1.0)
    density: Real = quantity(
        2650.0,
        description="intrinsic grain density, in kg m-3, in (0, 1e5]",
        units="kg m-3",
        symbol="ρ^g",
        gt=0.0,
        le=1e5,
    )
    volume_fraction: Real = quantity(
        0.6,
        description="solids volume fraction of the pure-grain layer, dimensionless, in (0, 0.74]",
        units="1",
        symbol="φ^g",
        gt=0.0,
        le=0.74,
    )
    rheology: Rheology = quantity(description="basal friction law: 'coulomb' or 'mu_i'", units=NO_UNITS)
