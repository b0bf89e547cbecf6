"""Ceccato et al. (2020): collapse of a water-saturated granular column in air in a 0.7 m
glass flume. Model paper Section 4.1, Table 2, Figure 4.

Values and their sources: column L0 = 0.04 m × H0 = 0.06 m against the back wall (Section
4.1); Table 2: d = 2.5 mm, ρ^f* = 1000 kg m-3, η^f = 0.02 Pa s, ρ^s* = 2650 kg m-3, φ^s0 = 0.6,
μ(I) 0.595 / 0.895 (Rauter 2021) with β, 𝓛 of Gray & Edwards (2014), μ(Iv) 0.32 / 0.7 / 0.005
and φ^c = 0.585 (Boyer et al. 2011), K2 = 25, K3 = 4.09, K4 = 1.8 (Pailha & Pouliquen 2009).
Profiles at t/t_ref = 2.2 and 5.0 (Figure 4) with t_ref = √(H0 / (g (1 − ρ^f*/ρ^s*))).

Grain density: Table 2 (the paper's model values) gives 2650 kg m-3, the text of Section 4.1
2626 kg m-3. The case keeps Table 2's 2650, the value the paper's simulation of Figure 4 used;
2626 is a sensitivity run (docs/cases.md: every front and the deposit move by less than a cell).

Chosen here (the paper leaves them open): Manning n = 0.045 s m^-1/3 and the pure-grain volume
fraction φ^g = 0.6. Section 2.8 (after Eq. 87) takes n in Chertock et al.'s (2015) range
0.01–0.1, "a larger value … for the fluid with higher viscosity", without the values; graflow
uses n = 0.01 for water (the water cases) and scales it as √ν, the dependence of the Manning n
that gives a laminar film's bed shear 3ηū/h at a fixed depth and speed: n = 0.01 √(ν/ν_water)
= 0.01 √20 = 0.045 for η^f = 0.02 Pa s (docs/cases.md; sensitivities n = 0.01 and 0.1).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import Field

from .base import ExperimentCase, Measurement, Signature, register
from .common import MOST, REGIMES, fmt, front, share, water_ahead

L0, H0, FLUME = 0.04, 0.06, 0.7
RHO_S = 2650.0  # Table 2 (the text of Section 4.1: 2626)
T_REF = math.sqrt(H0 / (9.81 * (1.0 - 1000.0 / RHO_S)))  # the snapshot times use Table 2's ρ^s*


@register
class Ceccato2020(ExperimentCase):
    name: ClassVar[str] = "ceccato-2020"
    title: ClassVar[str] = "Ceccato et al. (2020) saturated granular column collapse in air"
    reference: ClassVar[str] = ("Ceccato, F., Leonardi, A., Girardi, V., Simonini, P., & "
                                "Pirulli, M. (2020); model paper Section 4.1, Table 2")
    profile_times: ClassVar[tuple[float, ...]] = (0.0, round(2.2 * T_REF, 4),
                                                  round(5.0 * T_REF, 4))
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("profiles.csv", "saturated", "profile", "surface profiles (Fig. 4)"),)

    cells: int = Field(350, ge=10, description="cells over the 0.7 m flume (2 mm)")
    end_time: float = Field(0.6, gt=0, description="simulated time [s] (≈ 8 t_ref)")
    viscosity: float = Field(0.02, description="η^f [Pa s] (Table 2)")
    grain_density: float = Field(RHO_S, description="ρ^s* [kg m-3] (Table 2; the text of "
                                 "Section 4.1 says 2626: a sensitivity)")
    manning_n: float = Field(0.045, description="Manning n [s m-1/3] (chosen: Section 2.8's "
                             "larger n for a more viscous fluid, 0.01 √(ν/ν_water); docs/cases.md)")

    def sensitivities(self):
        return {"ρ^s* = 2626 (Section 4.1 text)": {"grain_density": 2626.0},
                "Manning n = 0.01 (water's)": {"manning_n": 0.01},
                "Manning n = 0.1 (top of Section 2.8's range)": {"manning_n": 0.1}}

    def runs(self):
        from graflow.schemas import parse_scene

        times = sorted(set(self.profile_times) | set(np.round(np.linspace(0, self.end_time, 25), 4)))
        return {"saturated": parse_scene({
            "title": self.title,
            "domain": {"length": FLUME, "cells": self.cells, "left": "wall", "right": "wall"},
            "fluid": {"density": 1000.0, "viscosity": self.viscosity,
                      "manning_n": self.manning_n},
            "grains": {"diameter": 2.5e-3, "density": self.grain_density, "volume_fraction": 0.6,
                       "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
            "mixture": {"critical_volume_fraction": 0.585, "k2": 25.0, "k3": 4.09, "k4": 1.8,
                        "rheology": {"kind": "mu_iv", "mu1": 0.32, "mu2": 0.7, "i0": 0.005}},
            "initial": {"mixture_layer": {
                "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": L0,
                                          "value": H0}]},
                "solid_volume_fraction": {"background": 0.6}}},
            "numerics": {"end_time": self.end_time, "output_times": times},
        })}

    def signatures(self, results):
        ds = results["saturated"]
        hg = ds["grain_layer_thickness"].values
        hm = ds["mixture_layer_thickness"].values
        hf = ds["fluid_layer_thickness"].values
        over_mixture = (hg > 1e-4) & (hm > 1e-4)
        regime = ds["flow_regime"].values
        later = range(1, len(ds["time"]))  # every output time after the release
        layered = [bool(over_mixture[k].any()) for k in later]
        leads = [water_ahead(ds, k) for k in later]
        return [
            Signature("pure_grain_layer_over_mixture",
                      "a pure-grain layer forms over the mixture during the flow (Fig. 4)",
                      bool(share(layered) > MOST),
                      f"pure grains over the mixture at {sum(layered)} of {len(layered)} output "
                      f"times; max thickness "
                      f"{fmt(hg[over_mixture].max() if over_mixture.any() else 0.0)} m; "
                      f"{int((regime == REGIMES['under_saturated']).sum())} under-saturated "
                      "cell-times"),
            Signature("thin_water_outflow_leads_the_front",
                      "a thin pure-water outflow leads the front (Fig. 4; at the deposit, "
                      "Fig. 4c)",
                      bool(share(leads) > MOST and leads[-1]),
                      f"free water ahead of the grain front at {sum(leads)} of {len(leads)} "
                      f"output times, at the last: {leads[-1]}; grain front at the end "
                      f"{fmt(front(ds)[-1])} m"),
        ]
