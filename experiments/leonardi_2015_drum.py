"""Leonardi et al. (2015) rotating drum, as simulated in the model paper (Section 4.4,
Figure 11): an initially saturated grain–fluid mixture in a drum of radius 4.75 m turning at
ω = 0.01 and 0.1 rad/s, run to a steady state. Qualitative only (the paper makes no
quantitative comparison: the experiment's 32.6 mm grains and Bingham fluid are outside the
model).

Values and their sources (Section 4.4): R = 4.75 m, ρ^s* = 2420 kg m-3, ρ^f* = 1420 kg m-3,
d = 6 mm, φ^s = 0.6, η^f = 0.01 Pa s; μ(I), μ(Iv) and dilatancy constants of Table 2.
Manning n = 0.027 s m^-1/3 (chosen): Section 2.8 (after Eq. 87) takes "a larger value … for
the fluid with higher viscosity" in Chertock et al.'s (2015) range 0.01–0.1 without giving
the values; graflow scales water's 0.01 as √ν (a laminar film's bed shear at a fixed depth and
speed): ν = 0.01/1420 = 7.0e-6 m² s-1, n = 0.01 √7.0 = 0.027 (docs/cases.md).

The drum as a bed (model-notes): x is the arc length along the wall from its lowest point,
ζ(x) = −x/R (the wall rises on both sides), κ = 1/R, and the wall moves along itself at ω R
towards +x, so basal friction acts on the velocity relative to it. The material is carried up
the x > 0 side and avalanches back: its front (relative to the wall) is its −x end.
Chosen here: the initial layer (0.4 m over 5 m, 2 m³ per metre of drum), the bed section
(±75° from the bottom, walls beyond), the end time 400 s (steady state
checked by the change of the profile over the last 10 s; at 300 s, the former end time, the
fast drum at 400 cells had only just settled: 5.2 mm over the last 10 s, against 1.3 mm at
400 s).

The end wall (docs/cases.md; workflows/drum_case_tables.py at 3.1 cm cells, 400 s): the
slow drum's rear stops at 50.4°, 2 m short of the +75° wall. The fast drum's rear is a film
carried up the rising wall to within about one cell of the end of every section tried (±60°,
±75°, ±88°: rear at 58.7° / 74.1° / 86.3°, below 1 mm thick in the last cell). The section
sets the fast drum's wet length (6.99 / 8.27 / 9.27 m); the body does not move with it (front
−25.7° / −25.7° / −25.5°, peak 0.589 / 0.590 / 0.591 m at 11.3–11.4°, grain layer 0.905 /
0.905 / 0.911 m²). A full circumference cannot be posed: the bed schema and the
depth-averaged theory need |ζ| < 90° (g cos ζ > 0).

Known result (docs/two-phase.md, Section 9; workflows/drum_steady_state.py, 600 s): the
fast drum reaches a steady state (0.9–3.5 mm per 10 s at N = 200, 3.9 mm at N = 400), whose partition into grain layer, free water and mixture does not depend on Δt
(grain layer 0.874–0.875 m² at Cr 0.05–0.4, N = 200) and converges with N (0.874 / 0.906 /
0.922 m² at N = 200 / 400 / 800). Not reproduced: the fast drum's over-saturated middle (its
middle is under-saturated), and its thinner profile (it is longer but thicker than the slow
drum's: 0.590 against 0.533 m).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import Field

from .base import ExperimentCase, Signature, register
from .common import REGIMES, fmt

RADIUS = 4.75
SPEEDS = {"slow": 0.01, "fast": 0.1}  # rad/s


def _extent(ds, k=-1, threshold=1e-3):
    h = sum(ds[v].values[k] for v in ("grain_layer_thickness", "fluid_layer_thickness",
                                      "mixture_layer_thickness"))
    x = ds["x"].values
    wet = np.where(h > threshold)[0]
    return (x[wet[0]], x[wet[-1]], h.max()) if wet.size else (np.nan, np.nan, 0.0)


@register
class LeonardiDrum(ExperimentCase):
    name: ClassVar[str] = "leonardi-2015-drum"
    title: ClassVar[str] = "Leonardi et al. (2015) rotating drum, ω = 0.01 and 0.1 rad/s"
    reference: ClassVar[str] = ("Leonardi, A., Cabrera, M., Wittel, F. K., Kaitna, R., "
                                "Mendoza, M., Wu, W., & Herrmann, H. J. (2015); model paper "
                                "Section 4.4")
    profile_times: ClassVar[tuple[float, ...]] = (0.0, 60.0, 150.0, 300.0, 400.0)

    cells: int = Field(400, ge=10, description="cells over the ±75° wall section (3.1 cm)")
    end_time: float = Field(400.0, gt=0, description="simulated time [s]: both drums settle "
                            "by about 310 s (workflows/long_run_drum.py, N = 150), so the "
                            "last 10 s checked for steadiness lie well inside the steady state")
    span_deg: float = Field(75.0, gt=10, lt=89, description="wall section ±span [degree] (chosen)")
    manning_n: float = Field(0.027, description="Manning n [s m-1/3] (chosen: Section 2.8's "
                             "larger n for a more viscous fluid, 0.01 √(ν/ν_water); docs/cases.md)")

    def sensitivities(self):
        # the paper: the steady state does not depend on the initial layer (Meng et al. 2018).
        # The fast drum's thin rear film reaches the end wall of every section (±60°, ±75°,
        # ±88°; docs/cases.md): ±88° (the schema allows |ζ| < 90°) shows what the wall sets
        return {"wall section ±88°": {"span_deg": 88.0},
                "Manning n = 0.01 (water's)": {"manning_n": 0.01}}

    def runs(self):
        from graflow.schemas import parse_scene

        half = RADIUS * math.radians(self.span_deg)
        out = {}
        for run, omega in SPEEDS.items():
            out[run] = parse_scene({
                "title": f"{self.title}: {run}",
                "domain": {"origin": -half, "length": 2 * half, "cells": self.cells,
                           "left": "wall", "right": "wall"},
                "bed": {"kind": "table", "x": [-half, half],
                        "inclination": [self.span_deg, -self.span_deg],
                        "velocity": omega * RADIUS},
                "fluid": {"density": 1420.0, "viscosity": 0.01, "manning_n": self.manning_n},
                "grains": {"diameter": 6e-3, "density": 2420.0, "volume_fraction": 0.6,
                           "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
                "initial": {"mixture_layer": {
                    "thickness": {"shapes": [{"kind": "box", "start": -2.5, "end": 2.5,
                                              "value": 0.4}]},
                    "solid_volume_fraction": {"background": 0.6}}},
                "numerics": {"end_time": self.end_time, "output_interval": 5.0},
            })
        return out

    def signatures(self, results):
        sig = []
        shape = {}
        for run in SPEEDS:
            ds = results[run]
            regime = ds["flow_regime"].values[-1]
            front_x, rear_x, hmax = _extent(ds)  # front: the −x end
            shape[run] = (front_x, rear_x, hmax)
            wet = np.where(regime != REGIMES["empty"])[0]
            third = max(len(wet) // 3, 1)
            front_reg, mid_reg, rear_reg = (regime[wet[:third]], regime[wet[third:-third]],
                                            regime[wet[-third:]])
            h_now = ds["mixture_layer_thickness"].values
            k10 = int(np.searchsorted(ds["time"].values, ds["time"].values[-1] - 10.0))
            drift = float(np.abs(h_now[-1] - h_now[k10]).max())
            sig.append(Signature(f"{run}_steady", f"{run}: steady state reached "
                                 "(thickness change over the last 10 s below 5 mm)",
                                 bool(drift < 5e-3), f"max change {fmt(drift * 1000, 3)} mm"))
            count = lambda reg, code: int((reg == REGIMES[code]).sum())
            if run == "slow":
                ok = (count(front_reg, "over_saturated") + count(front_reg, "pure_fluid") > 0
                      and count(rear_reg, "under_saturated") > 0)
                desc = "slow: over-saturated front and under-saturated rear (Fig. 11a)"
            else:
                ok = (count(front_reg, "under_saturated") > 0
                      and count(mid_reg, "over_saturated") > 0)
                desc = "fast: under-saturated front, over-saturated middle (Fig. 11b)"
            detail = ", ".join(f"{part}: " + " ".join(
                f"{name}={count(reg, name)}" for name in REGIMES if count(reg, name))
                for part, reg in (("front", front_reg), ("middle", mid_reg), ("rear", rear_reg)))
            sig.append(Signature(f"{run}_regimes", desc, bool(ok), detail))
        (fs, rs, hs), (ff, rf, hf) = shape["slow"], shape["fast"]
        sig.append(Signature("fast_longer_and_thinner",
                             "the fast drum's profile is longer and thinner (Fig. 11)",
                             bool((rf - ff) > (rs - fs) and hf < hs),
                             f"length {fmt(rf - ff)} m vs {fmt(rs - fs)} m, max thickness "
                             f"{fmt(hf)} m vs {fmt(hs)} m (fast vs slow)"))
        return sig
