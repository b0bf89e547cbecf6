"""Whether a small disturbance of a uniform two-phase flow grows or decays, by wavelength and
Δx (issue 11): the linear stability of the model with all its sources, measured.

A uniform flow (``--state``: ``run-out``, the Taylor-Noonan run-out state of docs/two-phase.md,
Section 6: 7.6 mm of pure grains over 35.2 mm of mixture at φ^s = 0.565, all at 4 m/s; or
``chute``, its body on the chute at t = 2 s, x = 7.9 m: 8.8 mm over 22.2 mm at φ^s = 0.52,
6.1 m/s; the case's materials) on a straight bed of ``--slope`` degrees, ``--length`` long
(2 m by default; roll waves grow first at long wavelengths, so give room) with outflow ends,
is run twice:
as it is and with its mixture thickness multiplied by 1 + 1e-4 sin(2πx/λ). The deviation
between the two runs is measured downstream of what the inflow end can reach by the end
(x > 1.2 (|u| + √(g (h^g + h^m))) t_end, up to 1.9 m: the copied ghost cells of the inflow end
send in a disturbance of their own, which made an early version of this tool report growth
where there was none) at ``--outputs`` times in the norm E = mean of g h'² + h u'² over the layers (plus g (h^m)² φ'² for the
mixture's composition), which the two families of travelling waves share without beating
against each other as much as a thickness alone does; σ is the least-squares slope of ½ ln E
against time [s-1]: > 0 the disturbance grows, < 0 it decays. Refining Δx at a fixed λ shows
whether σ is the model's (it converges) or the scheme's damping (it moves with cells per
wavelength). A σ that keeps rising as λ shrinks would mean an ill-posed model. The states are
not steady (grains accelerate on a 30° chute, the mixture relaxes towards its equilibrium
packing): two slightly different thicknesses then part by their own evolution, and ``σ``
includes that. ``--uniform`` measures it alone (the whole mixture thickness disturbed); a
wave grows as a wave only where its σ exceeds that one. (E of the uniform disturbance grows
algebraically, ½ ln E by 0.25, 0.16, … per 0.03 s: its σ is a fit over the window, not a
rate of an exponential.)

    python workflows/disturbance_growth.py [--slope 0] [--wavelengths 0.025 0.05 0.1 0.2]
        [--cells 800 1600 3200] [--t-end 0.2] [--state run-out|chute] [--length 2]
        [--out FILE.json]
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import math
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
#: the states ``--state`` names: the run-out one, and the body on the chute above the bend
#: (x = 7.9 m, t = 2.0 s, Courant 0.0125; rounded; grains 6.12, mixture grains 6.09 m/s)
STATES = {"run-out": STATE,
          "chute": {"grain_thickness": 0.0088, "mixture_thickness": 0.0222,
                    "solid_volume_fraction": 0.52, "velocity": 6.1}}

_spec = importlib.util.spec_from_file_location("dt_convergence",
                                               ROOT / "workflows" / "dt_convergence.py")
_dtc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_dtc)


def scene(cells: int, wavelength: float, amplitude: float, slope: float, t_end: float,
          outputs: int, state: dict = STATE, courant: float = 0.4, length: float = LENGTH):
    """The uniform flow of the module docstring, disturbed by ``amplitude`` (a sine of
    ``wavelength``; ``math.inf``: the whole mixture thickness, a uniform disturbance)."""
    data = copy.deepcopy(next(iter(_dtc.case_scenes(["taylor-noonan-2022-saturated"])
                                   .values())))
    data["domain"] = {"length": length, "cells": cells, "origin": 0.0, "left": "outflow",
                      "right": "outflow", "geometry": "cartesian"}
    data["bed"] = {"kind": "constant", "inclination": slope}
    xs = np.linspace(0.0, length, 2000 * int(np.ceil(length)) + 1)
    shape = np.ones_like(xs) if math.isinf(wavelength) else np.sin(2 * np.pi * xs / wavelength)
    hm = state["mixture_thickness"] * (1.0 + amplitude * shape)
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


def deviation_norm(base, disturbed, start: float, gravity: float = 9.81,
                   length: float = LENGTH) -> np.ndarray:
    """E(t) of the module docstring between two runs on the same grid [m³ s-2], over
    start < x < 0.95 L."""
    x = np.asarray(base.x)
    w = (x > start) & (x < WINDOW_END * length)
    if w.sum() < 20:
        raise ValueError(f"t_end too long for the domain: the window from {start:.2f} m "
                         f"holds {int(w.sum())} cells")
    hg, ug, hm, phi, us, uw = (f[:, w] for f in _fields(base))
    hg1, ug1, hm1, phi1, us1, uw1 = (f[:, w] for f in _fields(disturbed))
    e = (gravity * (hg1 - hg) ** 2 + hg * (ug1 - ug) ** 2 + gravity * (hm1 - hm) ** 2
         + hm * ((us1 - us) ** 2 + (uw1 - uw) ** 2) + gravity * hm ** 2 * (phi1 - phi) ** 2)
    return e.mean(axis=1)


def growth_rate(cells: int, wavelength: float, slope: float, t_end: float, outputs: int,
                state: dict = STATE, length: float = LENGTH, courant: float = 0.4):
    """``(σ, E)``: the fitted rate [s-1] and the norm at the output times."""
    base, disturbed = (_dtc.completed(run(scene(cells, wavelength, a, slope, t_end, outputs,
                                                state, courant, length)), f"the {what} run")
                       for a, what in ((0.0, "base"), (AMPLITUDE, "disturbed")))
    E = deviation_norm(base, disturbed, window_start(state, t_end), length=length)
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
    ap.add_argument("--state", choices=sorted(STATES), default="run-out")
    ap.add_argument("--length", type=float, default=LENGTH, help="domain length [m]")
    ap.add_argument("--courant", type=float, default=0.4)
    ap.add_argument("--uniform", action="store_true",
                    help="also a uniform disturbance (infinite wavelength) at each --cells: "
                         "how fast the base state's own evolution separates two thicknesses")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    state = STATES[args.state]
    rows = []
    t0 = time.perf_counter()
    for lam in [*args.wavelengths, *([math.inf] if args.uniform else [])]:
        for n in args.cells:
            per_wave = lam / (args.length / n)
            if per_wave < 4:
                continue
            sigma, E = growth_rate(n, lam, args.slope, args.t_end, args.outputs, state,
                                   args.length, args.courant)
            uniform = math.isinf(lam)
            rows.append({"wavelength": None if uniform else lam, "uniform": uniform,
                         "cells": n, "dx": args.length / n,
                         "cells_per_wavelength": None if uniform else per_wave,
                         "sigma": sigma, "norm": np.sqrt(E).tolist()})
            where = "uniform" if uniform else f"λ = {lam:g} m"
            per = "" if uniform else f" ({per_wave:.0f} cells per wavelength)"
            print(f"{where}, N = {n}{per}: σ = {sigma:.2f} s-1", flush=True)
    if args.out:
        write_json(args.out, {"command": "disturbance_growth.py", "slope": args.slope,
                              "t_end": args.t_end, "state_name": args.state, "state": state,
                              "length": args.length, "courant": args.courant,
                              "amplitude": AMPLITUDE,
                              "rows": rows, "wall_s": time.perf_counter() - t0})


if __name__ == "__main__":
    main()
