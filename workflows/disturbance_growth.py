"""Whether a small disturbance of a uniform two-phase flow grows or decays, by wavelength and
Δx (issue 11): the linear stability of the model with all its sources, measured.

A uniform flow (by default the Taylor-Noonan run-out state of docs/two-phase.md, Section 6:
7.6 mm of pure grains over 35.2 mm of mixture at φ^s = 0.565, all at 4 m/s, the case's
materials) on a straight bed of ``--slope`` degrees, 2 m long with outflow ends, is run twice:
as it is and with its mixture thickness multiplied by 1 + 1e-4 sin(2πx/λ). The deviation
between the two runs is measured downstream of what the inflow end can reach by the end
(x > 1.2 (|u| + √(g (h^g + h^m))) t_end, up to 1.9 m: the copied ghost cells of the inflow end
send in a disturbance of their own, which made an early version of this tool report growth
where there was none) at ``--outputs`` times in the norm E = mean of g h'² + h u'² over the layers (plus g (h^m)² φ'² for the
mixture's composition), which the two families of travelling waves share without beating
against each other as much as a thickness alone does; σ is the least-squares slope of ½ ln E
against time [s-1]: > 0 the disturbance grows, < 0 it decays. Refining Δx at a fixed λ shows
whether σ is the model's (it converges) or the scheme's damping (it moves with cells per
wavelength). A σ that keeps rising as λ shrinks would mean an ill-posed model.

    python workflows/disturbance_growth.py [--slope 0] [--wavelengths 0.025 0.05 0.1 0.2]
        [--cells 800 1600 3200] [--t-end 0.2] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import time
from pathlib import Path

import numpy as np

from graflow.campaign.files import write_json
from graflow.schemas import parse_scene
from graflow.solver import run

ROOT = Path(__file__).resolve().parents[1]
LENGTH = 2.0  # m
AMPLITUDE = 1e-4  # relative, of the mixture thickness
WINDOW_END = 0.95  # share of the domain measured, at most
#: the Taylor-Noonan run-out state (cell 440, t = 2.5 s, Courant 0.0125; rounded)
STATE = {"grain_thickness": 0.0076, "mixture_thickness": 0.0352,
         "solid_volume_fraction": 0.565, "velocity": 4.0}

_spec = importlib.util.spec_from_file_location("dt_convergence",
                                               ROOT / "workflows" / "dt_convergence.py")
_dtc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_dtc)


def scene(cells: int, wavelength: float, amplitude: float, slope: float, t_end: float,
          outputs: int, state: dict = STATE, courant: float = 0.4):
    """The uniform flow of the module docstring, disturbed by ``amplitude``."""
    data = copy.deepcopy(next(iter(_dtc.case_scenes(["taylor-noonan-2022-saturated"])
                                   .values())))
    data["domain"] = {"length": LENGTH, "cells": cells, "origin": 0.0, "left": "outflow",
                      "right": "outflow", "geometry": "cartesian"}
    data["bed"] = {"kind": "constant", "inclination": slope}
    xs = np.linspace(0.0, LENGTH, 4001)
    hm = state["mixture_thickness"] * (1.0 + amplitude * np.sin(2 * np.pi * xs / wavelength))
    u = {"background": state["velocity"]}
    data["initial"] = {
        "grain_layer": {"thickness": {"background": state["grain_thickness"]}, "velocity": u},
        "mixture_layer": {"thickness": {"table": {"x": xs.tolist(), "values": hm.tolist()}},
                          "solid_volume_fraction": {"background":
                                                    state["solid_volume_fraction"]},
                          "grain_velocity": u, "fluid_velocity": u}}
    data["numerics"] = {**data["numerics"], "courant": courant, "end_time": t_end,
                        "output_interval": t_end / outputs}
    data.pop("gauges", None)
    return parse_scene(data)


def _fields(result):
    names = ("grain_layer_thickness", "grain_layer_velocity", "mixture_layer_thickness",
             "mixture_layer_solid_volume_fraction", "mixture_layer_grain_velocity",
             "mixture_layer_fluid_velocity")
    return [np.nan_to_num(np.asarray(result.fields[n], dtype=float)) for n in names]


def window_start(state: dict, t_end: float, gravity: float = 9.81) -> float:
    """Where the measured window begins [m]: beyond the reach of the inflow end by t_end,
    with a 20 % margin on the fastest speed |u| + √(g (h^g + h^m))."""
    speed = abs(state["velocity"]) + np.sqrt(gravity * (state["grain_thickness"]
                                                        + state["mixture_thickness"]))
    return 1.2 * speed * t_end


def deviation_norm(base, disturbed, start: float, gravity: float = 9.81) -> np.ndarray:
    """E(t) of the module docstring between two runs on the same grid [m³ s-2], over
    start < x < 0.95 L."""
    x = np.asarray(base.x)
    w = (x > start) & (x < WINDOW_END * LENGTH)
    if w.sum() < 20:
        raise ValueError(f"t_end too long for the domain: the window from {start:.2f} m "
                         f"holds {int(w.sum())} cells")
    hg, ug, hm, phi, us, uw = (f[:, w] for f in _fields(base))
    hg1, ug1, hm1, phi1, us1, uw1 = (f[:, w] for f in _fields(disturbed))
    e = (gravity * (hg1 - hg) ** 2 + hg * (ug1 - ug) ** 2 + gravity * (hm1 - hm) ** 2
         + hm * ((us1 - us) ** 2 + (uw1 - uw) ** 2) + gravity * hm ** 2 * (phi1 - phi) ** 2)
    return e.mean(axis=1)


def growth_rate(cells: int, wavelength: float, slope: float, t_end: float, outputs: int):
    """``(σ, E)``: the fitted rate [s-1] and the norm at the output times."""
    base = run(scene(cells, wavelength, 0.0, slope, t_end, outputs))
    disturbed = run(scene(cells, wavelength, AMPLITUDE, slope, t_end, outputs))
    E = deviation_norm(base, disturbed, window_start(STATE, t_end))
    t = np.asarray(base.times)
    sigma = float(np.polyfit(t[1:], 0.5 * np.log(E[1:]), 1)[0])
    return sigma, E


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slope", type=float, default=0.0, help="bed inclination [degree]")
    ap.add_argument("--wavelengths", type=float, nargs="+", default=[0.025, 0.05, 0.1, 0.2])
    ap.add_argument("--cells", type=int, nargs="+", default=[800, 1600, 3200])
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--outputs", type=int, default=10)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    rows = []
    t0 = time.perf_counter()
    for lam in args.wavelengths:
        for n in args.cells:
            per_wave = lam / (LENGTH / n)
            if per_wave < 4:
                continue
            sigma, E = growth_rate(n, lam, args.slope, args.t_end, args.outputs)
            rows.append({"wavelength": lam, "cells": n, "cells_per_wavelength": per_wave,
                         "sigma": sigma, "norm": np.sqrt(E).tolist()})
            print(f"λ = {lam:g} m, N = {n} ({per_wave:.0f} cells per wavelength): "
                  f"σ = {sigma:.2f} s-1", flush=True)
    if args.out:
        write_json(args.out, {"command": "disturbance_growth.py", "slope": args.slope,
                              "t_end": args.t_end, "state": STATE, "amplitude": AMPLITUDE,
                              "rows": rows, "wall_s": time.perf_counter() - t0})


if __name__ == "__main__":
    main()
