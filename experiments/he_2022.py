"""He et al. (2022): collapse of dry and partially immersed granular columns on a level bed.
Model paper Section 4.2, Figures 5–6.

Values and their sources (Section 4.2): column L0 = 0.13 m long and H0 = 0.16 m high against
the back wall; partially immersed: the lower 0.08 m saturated with water, the upper 0.08 m
dry; ceramic beads d = 0.84 mm (fine) or 6.02 mm (coarse), ρ^s* = 3600 kg m-3, φ = 0.6;
water ρ^f* = 1000 kg m-3, η^f = 1e-3 Pa s; pure-grain friction μ(I) with μ1 = tan 24.57°,
μ2 = tan 36.5° (the paper, after Meng et al. 2022); mixture μ(Iv) 0.32, 0.7, 0.005 and the
dilatancy constants of Table 2.

Friction of the coarse beads: He et al. measured one friction angle per bead size, 24.8–26.0°
(fine) and 29.8–31.0° (coarse) (Section 4.2). The paper takes μ1 = tan 24.57° because it
"closely match[es] the friction coefficient for fine dry particles" and does not give a
separate coarse value. Its rule (μ1 from the measured angle of the beads, μ2 = tan 36.5° from
Meng et al. 2022) gives the coarse beads μ1 = tan 30.4°, the middle of their measured range:
the coarse runs (he-2022-immersed-coarse and the fine case's coarse reference) use it, still
below μ2. μ(I) of Eq. 81–83 does not depend on d (I/I0 = βh/(𝓛 Fr) after the typo fix of
model-notes item 1), so the bead size cannot carry the difference. Sensitivity: μ1 = tan
24.57° (the fine beads', as the case had before) — docs/cases.md.

Chosen here: the flume length (1.2 m, longer than any run-out), Manning n = 0.01 s m^-1/3
(water, the lower end of Chertock et al.'s range, Section 2.8), and the end time 1.0 s
(t/√(H0/g) ≈ 7.8, past the paper's last snapshot).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import Field

from .base import ALIASES, ExperimentCase, Measurement, Signature, register
from .common import GRAINY, MOST, fmt, front, front_regimes, share, water_ahead

L0, H0, H_WET = 0.13, 0.16, 0.08
FINE, COARSE = 0.84e-3, 6.02e-3  # bead diameters [m] (Section 4.2)
T_SCALE = math.sqrt(H0 / 9.81)  # the paper's time scale √(H0/g) [s]


class _He(ExperimentCase):
    reference: ClassVar[str] = ("He et al. (2022), dry and partially immersed granular column "
                                "collapses; model paper Section 4.2")
    profile_times: ClassVar[tuple[float, ...]] = tuple(
        round(k * T_SCALE, 4) for k in (0.0, 1.0, 2.0, 3.0, 5.0))
    data_folder: ClassVar[str] = "he-2022"

    cells: int = Field(600, ge=10, description="cells over the 1.2 m flume (2 mm)")
    length: float = Field(1.2, gt=0.2, description="flume length [m] (chosen)")
    end_time: float = Field(1.0, gt=0, description="simulated time [s]")
    grain_density: float = Field(3600.0, description="ρ^s* [kg m-3] (Section 4.2)")
    volume_fraction: float = Field(0.6, description="φ (Section 4.2)")
    mu1: float = Field(math.tan(math.radians(24.57)), description="μ1 of the fine beads = "
                       "tan 24.57° (Sec. 4.2, after Meng et al. 2022; measured 24.8–26.0°)")
    mu1_coarse: float = Field(math.tan(math.radians(30.4)), description="μ1 of the coarse "
                              "beads = tan 30.4°, the middle of the measured 29.8–31.0° "
                              "(Sec. 4.2; the paper's rule: μ1 from the measured angle)")
    mu2: float = Field(math.tan(math.radians(36.5)), description="μ2 = tan 36.5° (Sec. 4.2)")
    manning_n: float = Field(0.01, description="Manning n [s m-1/3] (water: the lower end of "
                             "Section 2.8's range 0.01–0.1)")

    def sensitivities(self):
        return {"Manning n = 0.03": {"manning_n": 0.03}}

    def _scene(self, diameter: float, immersed: bool):
        from graflow.schemas import parse_scene

        box = lambda h: {"shapes": [{"kind": "box", "start": 0.0, "end": L0, "value": h}]}
        data = {
            # the run's own title: the fine case's coarse reference is the coarse case's run
            "title": (f"He et al. (2022) {'partially immersed' if immersed else 'dry'} column, "
                      f"d = {diameter * 1e3:g} mm"),
            "domain": {"length": self.length, "cells": self.cells, "left": "wall",
                       "right": "wall"},
            "grains": {"diameter": diameter, "density": self.grain_density,
                       "volume_fraction": self.volume_fraction,
                       "rheology": {"kind": "mu_i", "mu2": self.mu2,
                                    "mu1": self.mu1_coarse if diameter == COARSE else self.mu1}},
            "numerics": {"end_time": self.end_time,
                         "output_times": sorted(set(self.profile_times)
                                                | set(np.round(np.linspace(0, self.end_time, 21), 4)))},
        }
        if immersed:
            data["fluid"] = {"density": 1000.0, "viscosity": 1e-3, "manning_n": self.manning_n}
            data["initial"] = {
                "mixture_layer": {"thickness": box(H_WET),
                                  "solid_volume_fraction": {"background": self.volume_fraction}},
                "grain_layer": {"thickness": box(H0 - H_WET)}}
        else:
            data["initial"] = {"grain_layer": {"thickness": box(H0)}}
        return parse_scene(data)


@register
class HeDry(_He):
    name: ClassVar[str] = "he-2022-dry"
    title: ClassVar[str] = "He et al. (2022) dry column, fine beads"
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("dry_profiles.csv", "dry", "profile", "surface profiles (Fig. 5)"),)

    def runs(self):
        return {"dry": self._scene(FINE, immersed=False)}

    def signatures(self, results):
        ds = results["dry"]
        u = np.abs(ds["grain_layer_velocity"].values[-1]).max()
        return [Signature("dry_column_comes_to_rest", "the dry column collapses and stops",
                          bool(u < 1e-3 and front(ds)[-1] > 1.5 * L0),
                          f"final max |u| = {fmt(u)} m/s, run-out {fmt(front(ds)[-1])} m")]


class _HeImmersed(_He):
    diameter: ClassVar[float]

    def runs(self):
        return {"immersed": self._scene(self.diameter, immersed=True)}


@register
class HeImmersedFine(_HeImmersed):
    name: ClassVar[str] = "he-2022-immersed-fine"
    title: ClassVar[str] = "He et al. (2022) partially immersed column, fine beads (0.84 mm)"
    diameter: ClassVar[float] = FINE
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("immersed_fine_profiles.csv", "immersed", "profile", "Fig. 6, right"),)

    def runs(self):
        return {"immersed": self._scene(self.diameter, True),
                "coarse_reference": self._scene(COARSE, True)}

    def signatures(self, results):
        fine, coarse = results["immersed"], results["coarse_reference"]
        k = min(len(fine["time"]), len(coarse["time"])) // 4  # early collapse
        f_fine, f_coarse = front(fine)[k], front(coarse)[k]
        fronts = front_regimes(fine)[1:]  # every output time after the release
        grain_front = sum(1 for f in fronts if f.size and f[-1] in GRAINY)
        pe = fine["basal_excess_pore_pressure"].values
        return [
            Signature("coarse_collapses_faster",
                      "the coarse immersed column collapses faster than the fine one",
                      bool(f_coarse > f_fine),
                      f"front at t = {float(fine['time'][k]):.3g} s: coarse {fmt(f_coarse)} m, "
                      f"fine {fmt(f_fine)} m"),
            Signature("fine_pure_grain_front_over_dilating_mixture",
                      "the fine column forms a pure-grain front over a slow, dilating mixture "
                      "(negative excess pore pressure)",
                      bool(grain_front > MOST * len(fronts) and pe.min() < 0),
                      f"pure-grain/under-saturated front at {grain_front} of "
                      f"{len(fronts)} output times; min p_e = {fmt(pe.min())} Pa"),
        ]


@register
class HeImmersedCoarse(_HeImmersed):
    name: ClassVar[str] = "he-2022-immersed-coarse"
    title: ClassVar[str] = "He et al. (2022) partially immersed column, coarse beads (6.02 mm)"
    diameter: ClassVar[float] = COARSE
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("immersed_coarse_profiles.csv", "immersed", "profile", "Fig. 6, left"),)

    def sensitivities(self):
        return {"Manning n = 0.03": {"manning_n": 0.03},
                "μ1 = tan 24.57° (the fine beads')": {"mu1_coarse": math.tan(math.radians(24.57))}}

    def signatures(self, results):
        ds = results["immersed"]
        # Fig. 6e, 6g are the later half of the collapse: free water beyond the grain front
        # (the ambient water of the tank counts only where it lies ahead of the grains)
        later = range(len(ds["time"]) // 2, len(ds["time"]))
        ahead = [water_ahead(ds, k, threshold=1e-4) for k in later]
        return [Signature("water_flows_out_ahead",
                          "water flows out of the coarse mixture at the front in the later "
                          "collapse (Fig. 6e, 6g)",
                          bool(share(ahead) > MOST),
                          f"free water (> 0.1 mm) beyond the grain front at {sum(ahead)} of "
                          f"{len(ahead)} output times of the later half")]


ALIASES["he-2022"] = ("he-2022-dry", "he-2022-immersed-fine", "he-2022-immersed-coarse")
