"""Taylor-Noonan et al. (2022) landslide flume: 0.4 m³ of ceramic beads, dry or initially
water-saturated, released behind a gate at the top of a 30° chute (8.23 m long, 2.09 m wide)
onto a horizontal run-out (33 m). Model paper Section 4.3, Figures 7–10.

Values and their sources (Section 4.3 unless stated): d = 3.84 mm, ρ^s* = 2241 kg m-3,
φ = 0.63 (dry and saturated), water ρ^f* = 1000 kg m-3 and η^f = 1e-3 Pa s; dry friction
μ1 = tan 22.2°, μ2 = tan 25.6° (Meng et al. 2024, adopted by the paper); μ(Iv) 0.32, 0.7,
0.005, φ^c = 0.585 and K2, K3, K4 of Table 2. The flow-height gauge is 6.23 m downstream of
the initial front.

Chosen here (the paper leaves them open; the report shows their effect):
- the headbox: the 0.4 m³ fill the box behind the gate level with a horizontal free surface,
  so on the 30° chute the thickness grows linearly up to the gate (a wedge of
  0.4/2.09 = 0.191 m² cross-section, 0.814 m long, 0.470 m deep at the gate);
- the bend between chute and run-out: a circular arc of radius `arc_radius` = 0.5 m;
- Manning n = 0.01 s m^-1/3 for water on the aluminium bed.
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from graflow.schemas import parse_scene

from .base import ALIASES, ExperimentCase, Measurement, Signature, register
from .common import (GRAINY, MOST, REGIMES, fmt, front, front_regimes, nearest_time,
                     share)

CHUTE, RUNOUT, WIDTH, VOLUME, SLOPE = 8.23, 33.0, 2.09, 0.4, 30.0
GAUGE_OFFSET = 6.23


class _TaylorNoonan(ExperimentCase):
    reference: ClassVar[str] = (
        "Taylor-Noonan, A. M., Bowman, E. T., McArdell, B. W., Kaitna, R., McElwaine, J. N., "
        "& Take, W. A. (2022), J. Geophys. Res. Earth Surf.; model paper Section 4.3")
    profile_times: ClassVar[tuple[float, ...]] = (0.0, 1.0, 2.0, 3.0, 4.0, 6.0)
    data_folder: ClassVar[str] = "taylor-noonan-2022"

    cells: int = Field(1650, ge=10, description="cells over the 41.23 m bed (2.5 cm)")
    arc_radius: float = Field(0.5, gt=0, description="radius of the chute–run-out bend [m] "
                                                     "(chosen; paper: a sharp corner)")
    headbox: Literal["level_fill", "uniform"] = Field(
        "level_fill", description="initial shape (chosen): level free surface behind the gate, "
                                  "or uniform thickness over 1 m")
    end_time: float = Field(10.0, gt=0, description="simulated time [s]")
    diameter: float = Field(3.84e-3, description="grain diameter d [m] (Section 4.3)")
    grain_density: float = Field(2241.0, description="ρ^s* [kg m-3] (Section 4.3)")
    volume_fraction: float = Field(0.63, description="φ of the release (Section 4.3)")
    mu1: float = Field(math.tan(math.radians(22.2)), description="μ1 = tan 22.2° (Meng 2024)")
    mu2: float = Field(math.tan(math.radians(25.6)), description="μ2 = tan 25.6° (Meng 2024)")
    manning_n: float = Field(0.01, description="Manning n of the bed [s m-1/3] (chosen)")

    def _geometry(self):
        area = VOLUME / WIDTH  # m²
        if self.headbox == "level_fill":
            length = math.sqrt(2 * area / math.tan(math.radians(SLOPE)))
            shape = {"kind": "ramp", "start": 0.0, "end": length, "value_start": 0.0,
                     "value_end": 2 * area / length}
        else:
            length = 1.0
            shape = {"kind": "box", "start": 0.0, "end": length, "value": area / length}
        return length, shape

    def gauges(self) -> dict[str, float]:
        return {"CAM": self._geometry()[0] + GAUGE_OFFSET}

    def sensitivities(self):
        return {"bend radius 0.25 m": {"arc_radius": 0.25},
                "bend radius 1.0 m": {"arc_radius": 1.0},
                "uniform 1 m headbox": {"headbox": "uniform"},
                "Manning n = 0.03": {"manning_n": 0.03}}

    def _scene(self, saturated: bool):
        length, shape = self._geometry()
        data = {
            # the run's own title (not the case's): the dry run of both cases is one scene
            "title": ("Taylor-Noonan et al. (2022) flume, "
                      + ("initially saturated mixture" if saturated else "dry grains")),
            "domain": {"length": CHUTE + RUNOUT, "cells": self.cells, "left": "wall",
                       "right": "outflow"},
            "bed": {"kind": "segments", "arc_radius": self.arc_radius,
                    "segments": [{"end": CHUTE, "inclination": SLOPE}, {"inclination": 0.0}]},
            "grains": {"diameter": self.diameter, "density": self.grain_density,
                       "volume_fraction": self.volume_fraction,
                       "rheology": {"kind": "mu_i", "mu1": self.mu1, "mu2": self.mu2}},
            "numerics": {"end_time": self.end_time, "output_interval": 0.5},
            "gauges": {"interval": 0.02, "stations": [
                {"name": "CAM", "x": length + GAUGE_OFFSET}]},
        }
        if saturated:
            data["fluid"] = {"density": 1000.0, "viscosity": 1e-3, "manning_n": self.manning_n}
            data["initial"] = {"mixture_layer": {
                "thickness": {"shapes": [shape]},
                "solid_volume_fraction": {"background": self.volume_fraction}}}
        else:
            data["initial"] = {"grain_layer": {"thickness": {"shapes": [shape]}}}
        return parse_scene(data)


@register
class TaylorNoonanDry(_TaylorNoonan):
    name: ClassVar[str] = "taylor-noonan-2022-dry"
    title: ClassVar[str] = "Taylor-Noonan et al. (2022) flume, dry grains"
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("dry_deposit.csv", "dry", "profile", "deposit surface (Fig. 7a)"),
        Measurement("dry_gauge.csv", "dry", "gauge", "flow height at CAM (Fig. 8a)"))

    def runs(self):
        return {"dry": self._scene(saturated=False)}

    def signatures(self, results):
        ds = results["dry"]
        h = ds["grain_layer_thickness"].values[-1]
        u = np.abs(ds["grain_layer_velocity"].values[-1])
        at_rest = h[u < 1e-3].sum() / h.sum()
        fronts = front(ds)
        t = ds["time"].values
        still = fronts[t >= t[-1] - 2.0]
        return [
            Signature("dry_deposit_at_rest", "the dry flow stops on the run-out by "
                      f"t = {self.end_time:g} s (a thin tail may still slide on the 30° "
                      "chute: μ2 = tan 25.6° < tan 30°)",
                      bool(at_rest > 0.99 and np.ptp(still) == 0 and fronts[-1] > CHUTE),
                      f"{100 * at_rest:.2f} % of the volume at rest; front at "
                      f"{fmt(fronts[-1])} m, unchanged over the last 2 s: "
                      f"{bool(np.ptp(still) == 0)}"),
        ]


@register
class TaylorNoonanSaturated(_TaylorNoonan):
    name: ClassVar[str] = "taylor-noonan-2022-saturated"
    title: ClassVar[str] = "Taylor-Noonan et al. (2022) flume, initially saturated mixture"
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("saturated_deposit.csv", "saturated", "profile", "deposit (Fig. 7b)"),
        Measurement("saturated_gauge.csv", "saturated", "gauge", "height at CAM (Fig. 8b)"))

    def runs(self):
        # the dry run is the reference of the run-out signature (a campaign that also runs
        # taylor-noonan-2022-dry computes it once: graflow.campaign shares identical scenes)
        return {"saturated": self._scene(saturated=True), "dry": self._scene(saturated=False)}

    def signatures(self, results):
        sat, dry = results["saturated"], results["dry"]
        fronts_sat = front(sat)
        run_sat, run_dry = fronts_sat[-1], front(dry)[-1]
        # the run-out: the output times after 0 until the front is within 5 % of its final
        # position (Fig. 10 shows the flow at 0.5–6 s)
        moving = [k for k in range(1, len(fronts_sat))
                  if np.isfinite(fronts_sat[k]) and fronts_sat[k] < 0.95 * run_sat]
        front_cells = front_regimes(sat, cells=1)
        grainy = [front_cells[k].size > 0 and front_cells[k][-1] in GRAINY for k in moving]
        k2 = nearest_time(sat, 2.0)
        at_2s = front_cells[k2][-1] if front_cells[k2].size else -1
        regime = sat["flow_regime"].values[k2]
        holding = (sat["grain_layer_thickness"].values[k2]
                   + sat["mixture_layer_thickness"].values[k2]) > 1e-3
        dry_top = np.isin(regime[holding], GRAINY)
        k6 = nearest_time(sat, 6.0)
        hf = sat["fluid_layer_thickness"].values[k6]
        deposit = np.where(sat["mixture_layer_thickness"].values[k6]
                           + sat["grain_layer_thickness"].values[k6] > 1e-3)[0]
        water_front = water_tail = False
        if deposit.size:
            water_front = bool((hf[deposit[-1] - 5:] > 1e-5).any())
            water_tail = bool((hf[: deposit[0] + 5] > 1e-5).any())
        t = sat["time"].values
        return [
            Signature("saturated_runs_further",
                      "the saturated flow runs out further than the dry one (Fig. 7)",
                      bool(run_sat > run_dry),
                      f"front at {fmt(run_sat)} m (saturated) vs {fmt(run_dry)} m (dry)"),
            Signature("front_pure_grains_or_under_saturated",
                      "the front is pure grains or under-saturated mixture for most of the "
                      "run-out, and pure grains at t = 2 s (Fig. 10)",
                      bool(share(grainy) > MOST and at_2s == REGIMES["pure_grains"]),
                      f"front cell pure grains or under-saturated at {sum(grainy)} of "
                      f"{len(grainy)} run-out output times; at t = {t[k2]:g} s its regime "
                      f"is {int(at_2s)}"),
            Signature("mainly_under_saturated_at_2s",
                      "dilatancy makes the flow mainly under-saturated: a pure-grain layer "
                      "over the mixture (Fig. 10 at t = 2 s, Fig. 8b)",
                      bool(share(dry_top) > MOST),
                      f"{int(dry_top.sum())} of {int(holding.sum())} cells holding grains at "
                      f"t = {t[k2]:g} s are under-saturated or pure grains"),
            Signature("water_leaves_front_and_tail",
                      "water leaves the deposit at its front and its tail (Fig. 10, t = 6 s)",
                      bool(water_front and water_tail),
                      f"at t = {t[k6]:g} s free water at the front: {water_front}, at the "
                      f"tail: {water_tail}"),
        ]


ALIASES["taylor-noonan"] = ("taylor-noonan-2022-dry", "taylor-noonan-2022-saturated")
