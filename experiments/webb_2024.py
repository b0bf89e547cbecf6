"""Webb et al. (2024): axisymmetric collapses in air of a cylinder of water-saturated glass
beads, and of water alone, with the fluid front and the grain front tracked against time.
Real measurements (CC BY 4.0), shipped in data/webb-2024 (see its README for provenance).

Values and their sources (data/webb-2024/Experimental_Conditions.txt, tests 20210816_*):
column radius r0 = 0.054 m, 0.05 m of grains and 0.05 m of water (the column is just
saturated), g = 9.81 m s-2; 4 mm beads ρ_p = 2661.87 kg m-3, φ_p = 0.6006; 8 mm beads
ρ_p = 2632.25 kg m-3, φ_p = 0.6064; water ρ_f = 1000 kg m-3, μ_f = 1.0e-3 Pa s.

Chosen here (not measured): glass-bead friction μ(I) with μ1 = 0.4, μ2 = 0.6 (β, 𝓛 of Gray &
Edwards 2014); the mixture closures of the model paper's Table 2; Manning n = 0.01; the radial
domain 0.4 m; the time origin, aligned so that the model's fluid front reaches the first
measured radius at the first video frame (frame 0 is shortly after the release).
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
from pydantic import Field

from experiments.base import ExperimentCase, Measurement, Signature, register
from experiments.common import fmt

R0, H0, FPS = 0.054, 0.05, 240.0
TESTS = {"water": ("20210816_00g_010w_050_050_001", None, None, None),
         "beads_4mm": ("20210816_04g_010w_050_050_001", 4e-3, 2661.87, 0.600609),
         "beads_8mm": ("20210816_08g_010w_050_050_001", 8e-3, 2632.25, 0.60636)}
def _data_dir() -> Path:
    """data/webb-2024/Runout_Output_Files: under $GRAFLOW_DATA_DIR, the current directory's
    data/ (the repository root, where README's commands run) or beside this package."""
    import os

    rel = Path("webb-2024") / "Runout_Output_Files"
    for root in (os.environ.get("GRAFLOW_DATA_DIR"), Path.cwd() / "data",
                 Path(__file__).resolve().parents[1] / "data"):
        if root and (Path(root) / rel).is_dir():
            return Path(root) / rel
    return Path.cwd() / "data" / rel


DATA = _data_dir()


def load_fronts(test: str, data_dir: Path = DATA):
    """(t [s], r_f [m], r_p [m]) of camera 1, t = frame / 240 s; r_p NaN without particles."""
    table = np.genfromtxt(data_dir / f"{test}.txt", skip_header=1)
    return table[:, 0] / FPS, table[:, 1], table[:, 3]


def model_fronts(ds, threshold=1e-3):
    """Fluid-front and grain-front radius per output time (thickness of each phase > 1 mm)."""
    r = ds["x"].values
    zero = np.zeros_like(ds["fluid_layer_thickness"].values if "fluid_layer_thickness" in ds
                         else ds["grain_layer_thickness"].values)
    get = lambda name: ds[name].values if name in ds else zero
    # the mixture's phase volumes (its solid fraction is missing in films below h_min)
    fluid = get("fluid_layer_thickness") + get("mixture_layer_fluid_equivalent_thickness")
    grains = get("grain_layer_thickness") + get("mixture_layer_grain_equivalent_thickness")
    front = lambda h: np.array([r[w].max() if w.any() else np.nan for w in h > threshold])
    return front(fluid), front(grains)


@register
class Webb2024(ExperimentCase):
    name: ClassVar[str] = "webb-2024"
    title: ClassVar[str] = "Webb et al. (2024) axisymmetric saturated column collapses in air"
    reference: ClassVar[str] = ("Webb, W. (2024), Zenodo doi:10.5281/zenodo.10912850; Webb et "
                                "al., Granular Matter (2024), doi:10.1007/s10035-024-01408-4")
    profile_times: ClassVar[tuple[float, ...]] = (0.0, 0.1, 0.2, 0.4)
    measurements: ClassVar[tuple[Measurement, ...]] = tuple(
        Measurement(f"Runout_Output_Files/{test}.txt", run, "front", "fluid and grain fronts")
        for run, (test, *_rest) in TESTS.items())
    compared_in_signatures: ClassVar[bool] = True

    cells: int = Field(400, ge=10, description="cells over the 0.4 m radius (1 mm)")
    radius: float = Field(0.4, gt=0.1, description="radial domain [m] (chosen)")
    end_time: float = Field(0.8, gt=0, description="simulated time [s] (the 8 mm series lasts 0.77 s)")
    mu1: float = Field(0.4, description="μ1 of the beads (chosen)")
    mu2: float = Field(0.6, description="μ2 of the beads (chosen)")
    tolerance: float = Field(0.015, description="front-radius RMS error accepted [m] (chosen: "
                                                "a quarter of the run-out beyond r0)")

    def sensitivities(self):
        return {"bead friction 0.35 / 0.55": {"mu1": 0.35, "mu2": 0.55},
                "bead friction 0.45 / 0.65": {"mu1": 0.45, "mu2": 0.65}}

    def runs(self):
        from graflow.schemas import parse_scene

        out = {}
        for run, (_test, d, rho, phi) in TESTS.items():
            box = {"shapes": [{"kind": "box", "start": 0.0, "end": R0, "value": H0}]}
            data = {"title": f"{self.title}: {run}",
                    "domain": {"length": self.radius, "cells": self.cells, "left": "wall",
                               "right": "wall", "geometry": "axisymmetric"},
                    "fluid": {"density": 1000.0, "viscosity": 1.0e-3, "manning_n": 0.01},
                    "numerics": {"end_time": self.end_time, "output_interval": 0.01}}
            if d is None:
                data["initial"] = {"fluid_layer": {"thickness": box}}
            else:
                data["grains"] = {"diameter": d, "density": rho, "volume_fraction": phi,
                                  "rheology": {"kind": "mu_i", "mu1": self.mu1, "mu2": self.mu2}}
                data["initial"] = {"mixture_layer": {"thickness": box,
                                                     "solid_volume_fraction": {"background": phi}}}
            out[run] = parse_scene(data)
        return out

    def compare(self, run, ds):
        """RMS errors [m] of the fluid and grain fronts against camera 1, time-aligned."""
        test = TESTS[run][0]
        t_d, rf_d, rp_d = load_fronts(test)
        t_m = ds["time"].values
        rf_m, rp_m = model_fronts(ds)
        ok = np.isfinite(rf_m)
        t0 = np.interp(rf_d[0], rf_m[ok], t_m[ok])  # model time of the first measured radius
        tt = t0 + t_d - t_d[0]
        inside = tt <= t_m[-1]
        rf_i = np.interp(tt[inside], t_m[ok], rf_m[ok])
        err_f = float(np.sqrt(np.nanmean((rf_i - rf_d[inside]) ** 2)))
        err_p = np.nan
        if np.isfinite(rp_d).any():
            rp_i = np.interp(tt[inside], t_m, np.nan_to_num(rp_m, nan=0.0))
            mask = np.isfinite(rp_d[inside])  # frames where particles were tracked
            err_p = float(np.sqrt(np.mean((rp_i[mask] - rp_d[inside][mask]) ** 2)))
        last = lambda a: float(a[np.isfinite(a)][-1]) if np.isfinite(a).any() else np.nan
        k = int(np.searchsorted(t_m, tt[inside][-1])) if inside.any() else -1
        k = min(k, len(t_m) - 1)
        return {"t0": float(t0), "rms_fluid_front": err_f, "rms_grain_front": err_p,
                "final_fluid_front_model": float(rf_m[k]), "final_fluid_front_data": last(rf_d),
                "final_grain_front_model": float(rp_m[k]), "final_grain_front_data": last(rp_d)}

    def measurement_errors(self, results):
        """Run → its largest front-radius RMS error against the data [m] (for the report's
        resolution check)."""
        out = {}
        for run in TESTS:
            if run in results:
                c = self.compare(run, results[run])
                out[run] = float(np.nanmax([c["rms_fluid_front"], c["rms_grain_front"]]))
        return out

    def signatures(self, results):
        out = []
        for run in TESTS:
            if run not in results or not DATA.exists():
                out.append(Signature(f"{run}_fronts_match", "front radii against the data",
                                     None, "run or data missing"))
                continue
            c = self.compare(run, results[run])
            worst = max(c["rms_fluid_front"], 0 if np.isnan(c["rms_grain_front"])
                        else c["rms_grain_front"])
            out.append(Signature(
                f"{run}_fronts_match",
                f"{run}: fluid- and grain-front radius against time within "
                f"{self.tolerance * 100:g} cm RMS of the measurements",
                bool(worst < self.tolerance),
                f"RMS fluid front {fmt(c['rms_fluid_front'] * 100, 3)} cm, grain front "
                f"{fmt(c['rms_grain_front'] * 100, 3)} cm; final fluid front model "
                f"{fmt(c['final_fluid_front_model'])} m vs data {fmt(c['final_fluid_front_data'])} m; "
                f"grain front model {fmt(c['final_grain_front_model'])} m vs data "
                f"{fmt(c['final_grain_front_data'])} m (time shift {fmt(c['t0'], 3)} s)"))
            if TESTS[run][1] is not None:
                rf, rp = model_fronts(results[run])
                leads = np.nanmax(rf - rp)
                out.append(Signature(
                    f"{run}_fluid_front_leads", f"{run}: the fluid front leads the grain front "
                    "(as measured)", bool(leads > 0), f"max lead {fmt(leads * 1000, 3)} mm"))
        return out
