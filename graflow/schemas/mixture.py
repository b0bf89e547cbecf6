"""Closures of the saturated grain–fluid mixture layer (paper Sections 2.3, 2.6–2.8).

Defaults are those of the paper's Table 2 (Ceccato et al. 2020 column collapses):
φ^c = 0.585, K2 = 25, K3 = 4.09, K4 = 1.8 and the μ(Iv) law with μ1^s = 0.32,
μ2^s = 0.7, I0^s = 0.005 (Boyer et al. 2011; Pailha & Pouliquen 2009).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from graflow.schemas.base import Flag, Real, NO_UNITS, SchemaModel, SchemaProblems, quantity
from graflow.schemas.media import CoulombRheology, MuIvRheology

__all__ = ["Mixture", "MixtureRheology"]

#: Basal friction of the mixture grains, discriminated on ``kind``: 'coulomb' or 'mu_iv'.
MixtureRheology = Annotated[CoulombRheology | MuIvRheology, Field(discriminator="kind")]


class Mixture(SchemaModel):
    """Closures of the saturated grain–fluid mixture layer (always present, defaults of Table 2).

    * ``dilatancy`` on: granular dilatancy, tanψ^b = K3(φ^s − φ^c + 3 K2 η^f |ū^s|/(p_b h^m))
      (Eqs. 17, 18, 73) and the excess pore pressure in the particle basal pressure (Eq. 80);
      off: p_b^p = (ρ^s − ρ^f) h^m φ^s g cosζ (Eq. 79) and tanψ = 0.
    * ``rheology`` is the basal friction of the mixture grains (default μ(Iv), Eq. 86).
      The friction at the interface between a pure-grain upper layer and the mixture
      (under-saturated regime, Eqs. 48–49, 84) uses ``grains.rheology``, not this one.
    * ``max_volume_fraction`` bounds φ^s of the mixture (closest packing) and must exceed
      ``critical_volume_fraction``; ``grains.volume_fraction`` is not required to lie below it.
    """

    dilatancy: Flag = quantity(
        True,
        description=(
            "granular dilatancy and excess pore pressure (Eqs. 73, 80); false: "
            "p_b = (ρ^s − ρ^f) h φ^s g cosζ (Eq. 79) and tanψ = 0"
        ),
        units=NO_UNITS,
    )
    critical_volume_fraction: Real = quantity(
        0.585,
        description="critical solid volume fraction φ^c of the dilatancy law (Eq. 18) and of μ(Iv) (Eq. 86), "
        "dimensionless, in (0, 0.74)",
        units="1",
        symbol="φ^c",
        gt=0.0,
        lt=0.74,
    )
    k2: Real = quantity(
        25.0,
        description="dilatancy constant K2 of φ^eq = φ^c − K2 Iv (Eq. 18), dimensionless, >= 0",
        units="1",
        symbol="K2",
        ge=0.0,
    )
    k3: Real = quantity(
        4.09,
        description="dilatancy constant K3 of tanψ = K3 (φ^s − φ^eq) (Eq. 17), dimensionless, >= 0",
        units="1",
        symbol="K3",
        ge=0.0,
    )
    k4: Real = quantity(
        1.8,
        description="constant K4 of the excess pore pressure in the particle basal pressure (Eq. 80), "
        "dimensionless, >= 0",
        units="1",
        symbol="K4",
        ge=0.0,
    )
    max_volume_fraction: Real = quantity(
        0.675,
        description="closest-packing bound φ_max of the mixture solid volume fraction φ^s, dimensionless, "
        "in (0, 0.74], > critical_volume_fraction",
        units="1",
        symbol="φ_max",
        gt=0.0,
        le=0.74,
    )
    min_equilibrium_volume_fraction: Real = quantity(
        0.4,
        description="floor φ_lo of the equilibrium packing φ^eq = φ^c − K2 Iv (Eq. 18): the linear law "
        "is a small-Iv expansion (Pailha & Pouliquen 2009) and falls below zero at Iv > φ^c/K2; graflow "
        "clamps φ^eq to [φ_lo, φ^c] (docs/two-phase.md, Section 3.2), dimensionless, in "
        "(settling_volume_fraction, critical_volume_fraction)",
        units="1",
        symbol="φ_lo",
        gt=0.0,
        lt=0.74,
    )
    settling_volume_fraction: Real = quantity(
        0.05,
        description="below this solid volume fraction the mixture's grains form no skeleton: the layer "
        "settles at once into a saturated mixture at the pure-grain packing φ^g with its excess fluid "
        "on top (graflow's closure, not in the paper: it keeps fluid that has seeped out of the grains "
        "from travelling as a grain-free 'mixture'), dimensionless, in [0, 0.5)",
        units="1",
        symbol="φ_settle",
        ge=0.0,
        lt=0.5,
    )
    slip_limit: Flag = quantity(
        True,
        description="bound the slip between an upper layer and the mixture by the internal wave speed "
        "√(g cosζ (1 − ρ_upper/ρ_mixture) H), beyond which the two-layer system is not hyperbolic "
        "(graflow's regularisation, docs/model.md); false runs the printed equations",
        units=NO_UNITS,
    )
    rheology: MixtureRheology = quantity(
        default_factory=MuIvRheology,
        description="basal friction law of the mixture grains: 'mu_iv' (default, Eq. 86) or 'coulomb'",
        units=NO_UNITS,
    )

    @model_validator(mode="after")
    def _check(self) -> Mixture:
        if not self.max_volume_fraction > self.critical_volume_fraction:
            raise SchemaProblems.single(
                ("max_volume_fraction",),
                f"must be greater than critical_volume_fraction ({self.critical_volume_fraction})",
                self.max_volume_fraction,
            )
        if not self.min_equilibrium_volume_fraction < self.critical_volume_fraction:
            raise SchemaProblems.single(
                ("min_equilibrium_volume_fraction",),
                f"must be less than critical_volume_fraction ({self.critical_volume_fraction})",
                self.min_equilibrium_volume_fraction,
            )
        if not self.min_equilibrium_volume_fraction > self.settling_volume_fraction:
            raise SchemaProblems.single(
                ("min_equilibrium_volume_fraction",),
                f"must be greater than settling_volume_fraction ({self.settling_volume_fraction})",
                self.min_equilibrium_volume_fraction,
            )
        return self
