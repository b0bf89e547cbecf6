"""Where graflow's accuracy degrades at the extremes of issue 5's stability matrix.

``tests/verification/test_extremes.py`` asserts that every case of the matrix runs (no NaN,
no negative thickness, both phases conserved). This measures, on wider sweeps, finer grids
and longer runs, how *accurate* the runs stay:

1. ``h_min``: run-out of a release down a 30° chute onto a level run-out (5 m between walls,
   N = 400, 3 s, the flows stop) for h_min = 1e-6 … 1e-2 m, every regime; the front and the
   L1 change of the deposit against h_min = 1e-6; and the error against the exact Ritter
   (water) and Mangeney et al. (Coulomb grains) dam breaks.
2. Resolution: along every axis (h_min, ρ^f/ρ^s, φ^s, d, η, slope, initial slip) the
   difference of a coarse run from a 4× finer one (N = 100 from 400, and 200 from 800),
   relative L1, for the grain and the fluid volume profiles, the observed order (decay of
   the successive differences 100/200, 200/400, 400/800, least squares) and the grain
   front; the test matrix's base dam break (tests/verification/test_extremes.py) at 0.6 s,
   before the front reaches the wall.
3. Time step: steps per simulated second (N = 400) against the CFL prediction
   a_max/(Cr Δx) from the output states (a ratio near 1: the time step is set by the waves,
   not by the stiff drag or friction; d = 0.1 mm has a drag relaxation time ~3e-5 s), with
   the drag relaxation time of the initial mixture; and the temporal error (Cr 0.4 against
   0.05 at fixed N) along the diameter and viscosity axes, with the dilatancy on and off.
4. Courant number: 0.05 … 1 at N = 400 against Cr = 0.05, the realised mean Courant number,
   and whether the run completes without the step halving (``max_step_halvings = 0``).
5. Velocity differences: the fraction of two-layer cells where the quasi-linear system
   (flux Jacobian + non-conservative products, tests/verification/test_wave_speeds.py) has
   complex eigenvalues and where the slip exceeds the internal wave speed, with the slip
   limit on and off, against the coarse/fine difference and its observed order.

    python workflows/extremes_report.py [--quick]

Writes ``workflows/results/extremes.json`` (atomically: tmp + os.replace) and prints the
tables; docs/stability.md quotes them. ``--quick`` runs fewer points on coarser grids (a
smoke test of the script, not the figures of the docs).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from graflow._version import __version__  # noqa: E402
from graflow.schemas import parse_scene  # noqa: E402
from graflow.solver import run  # noqa: E402
from verification import test_wave_speeds as wave  # noqa: E402
from verification.exact import mangeney, ritter  # noqa: E402
from verification.test_extremes import (CONFIGS, GRAINS, WATER, _base, _box,  # noqa: E402
                                        _merge, _slip)

THICK = ("grain_layer_thickness", "fluid_layer_thickness", "mixture_layer_thickness")
FRONT_VOLUME = 5e-4  # m of grain (or fluid) volume per unit area: about 1 mm of material


# --- profiles -----------------------------------------------------------------------------

def phase_profiles(result, phi_g):
    """Grain volume φ^g h^g + φ^s h^m and fluid volume h^pf + (1 − φ^s) h^m per unit area
    (m), shape (time, x); a single-medium run has one of them."""
    f = result.fields
    zero = np.zeros((len(result.times), len(result.x)))
    hm = f.get("mixture_layer_thickness", zero)
    phi = f.get("mixture_layer_solid_volume_fraction", zero)
    grains = phi_g * f.get("grain_layer_thickness", zero) + hm * phi
    fluid = f.get("fluid_layer_thickness", zero) + hm * (1.0 - phi)
    return grains, fluid


def front(x, profile, threshold=FRONT_VOLUME):
    wet = profile > threshold
    return float(x[wet].max()) if wet.any() else float("nan")


def coarsen(profile, factor):
    """Average a fine profile onto the cells of a grid `factor` times coarser (exact for
    cell averages)."""
    return profile.reshape(-1, factor).mean(axis=1)


def rel_l1(coarse, fine):
    """L1 distance of a coarse profile from a finer one (averaged onto the coarse cells),
    relative to the L1 norm of the fine one."""
    f = coarsen(fine, len(fine) // len(coarse))
    norm = np.abs(f).sum()
    return float(np.abs(coarse - f).sum() / norm) if norm > 0 else 0.0


def run_scene(data):
    scene = parse_scene(data)
    t0 = time.perf_counter()
    r = run(scene)
    return scene, r, time.perf_counter() - t0


# --- 1. h_min: run-out on a chute ---------------------------------------------------------

def chute(initial, cells, h_min, end_time=3.0, media=("fluid", "grains")):
    data = {"domain": {"length": 5.0, "cells": cells, "left": "wall", "right": "wall"},
            "bed": {"kind": "segments", "arc_radius": 0.3,
                    "segments": [{"end": 1.5, "inclination": 30.0}, {"inclination": 0.0}]},
            "initial": copy.deepcopy(initial),
            "numerics": {"end_time": end_time, "output_interval": 0.25, "h_min": h_min}}
    if "fluid" in media:
        data["fluid"] = WATER
    if "grains" in media:
        data["grains"] = GRAINS
    return data


CHUTE_CASES = {
    **{name: (CONFIGS[name], ("fluid", "grains")) for name in CONFIGS},
    "pure_grains": ({"grain_layer": {"thickness": _box(0.1, 0.5, 0.1)}}, ("grains",)),
    "pure_fluid": ({"fluid_layer": {"thickness": _box(0.1, 0.5, 0.1)}}, ("fluid",)),
}


def hmin_runout(h_mins, cells):
    out = {}
    for name, (initial, media) in CHUTE_CASES.items():
        rows, ref = [], None
        for h_min in h_mins:
            # the water front reaches the far wall at ~2 s: it is measured at 1 s
            end = 1.0 if name == "pure_fluid" else 3.0
            scene, r, wall = run_scene(chute(initial, cells, h_min, end, media))
            phi_g = scene.grains.volume_fraction if scene.grains else 0.6
            g, w = phase_profiles(r, phi_g)
            main = w if name == "pure_fluid" else g
            cum = np.cumsum(main[-1])
            row = {"h_min": h_min, "status": r.status, "steps": r.steps,
                   "front_m": front(r.x, main[-1]),
                   "x99_m": float(r.x[np.searchsorted(cum, 0.99 * cum[-1])]),
                   "grain_speed_max_end_m_s": _max_speed(r, grains=name != "pure_fluid"),
                   "wall_s": wall}
            if ref is None:
                ref = main[-1]
            norm = np.abs(ref).sum()
            row["l1_change_vs_first"] = float(np.abs(main[-1] - ref).sum() / norm)
            rows.append(row)
        base = rows[0]
        for row in rows:
            row["front_change_m"] = row["front_m"] - base["front_m"]
            row["x99_change_m"] = row["x99_m"] - base["x99_m"]
        out[name] = rows
    return out


def _max_speed(result, grains=True):
    names = (("grain_layer_velocity", "mixture_layer_grain_velocity") if grains
             else ("fluid_layer_velocity",))
    return float(max(np.abs(result.fields[n][-1]).max() for n in names if n in result.fields))


def exact_vs_hmin(h_mins, cells):
    """L1 error and front error against Ritter (water, 1 m onto a dry bed, t = 0.15 s, flat)
    and Mangeney et al. (Coulomb grains, 0.2 m, 35° bed, δ = 25°, t = 0.5 s)."""
    out = {"ritter": [], "mangeney": []}
    for h_min in h_mins:
        data = {"domain": {"origin": -1.0, "length": 2.0, "cells": cells, "left": "outflow",
                           "right": "outflow"}, "fluid": {},
                "initial": {"fluid_layer": {"thickness": _box(-1.0, 0.0, 1.0)}},
                "numerics": {"end_time": 0.15, "h_min": h_min}}
        _, r, _ = run_scene(data)
        h = r.fields["fluid_layer_thickness"][-1]
        ex = ritter(r.x, 0.15)
        xf = np.linspace(-1, 1, 200001)
        out["ritter"].append({"h_min": h_min, "l1_m2": float(np.abs(h - ex).sum() * 2 / cells),
                              "front_m": front(r.x, h, 1e-3),
                              "front_exact_m": front(xf, ritter(xf, 0.15), 1e-3)})
        data = {"domain": {"origin": -2.0, "length": 4.0, "cells": cells, "left": "outflow",
                           "right": "outflow"},
                "bed": {"kind": "constant", "inclination": 35.0},
                "grains": {**GRAINS, "rheology": {"kind": "coulomb", "friction_angle": 25.0}},
                "initial": {"grain_layer": {"thickness": _box(-2.0, 0.0, 0.2)}},
                "numerics": {"end_time": 0.5, "h_min": h_min}}
        _, r, _ = run_scene(data)
        h = r.fields["grain_layer_thickness"][-1]
        ex, _ = mangeney(r.x, 0.5, 0.2, 35.0, 25.0)
        xf = np.linspace(-2, 2, 400001)
        out["mangeney"].append({"h_min": h_min,
                                "l1_m2": float(np.abs(h - ex).sum() * 4 / cells),
                                "front_m": front(r.x, h, 1e-3),
                                "front_exact_m": front(xf, mangeney(xf, 0.5, 0.2, 35.0, 25.0)[0],
                                                       1e-3)})
    for rows in out.values():
        for row in rows:
            row["front_error_m"] = row["front_m"] - row["front_exact_m"]
    return out


# --- 2./3. resolution and time step along each axis ---------------------------------------

def axes(quick):
    """Axis → {label: scene sections} (more points than the test matrix)."""
    pick = (lambda v: v[::2]) if quick else (lambda v: v)
    phi = lambda v: {"initial": {"mixture_layer": {"solid_volume_fraction": {"background": v}}}}
    return {
        "h_min": {f"{v:g}": {"numerics": {"h_min": v}}
                  for v in pick([1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2])},
        "density_ratio": {f"{v:g}": {"fluid": {"density": v * 2650.0}}
                          for v in pick([0.1, 0.3, 0.5, 0.7, 0.9])},
        "phi_s": {f"{v:g}": phi(v) for v in pick([0.02, 0.1, 0.3, 0.5, 0.575, 0.585, 0.595,
                                                   0.62, 0.65, 0.67, 0.675])},
        "diameter": {f"{v:g}": {"grains": {"diameter": v}}
                     for v in pick([1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2])},
        "viscosity": {f"{v:g}": {"fluid": {"viscosity": v}} for v in pick([1e-3, 1e-2, 0.1, 1.0])},
        "slope": {f"{v:g}": {"bed": {"inclination": v}}
                  for v in pick([0.0, 15.0, 30.0, 45.0, 60.0])},
    }


def drag_relaxation_time(scene):
    """1/λ of the Darcy drag of the initial mixture (two-phase.md 3.1):
    λ = C^d (1/(ρ^s φ^s) + 1/(ρ^f φ^f)), C^d = 150 η (φ^s)²/(φ^f d²)."""
    m = scene.initial.mixture_layer
    if m is None:
        return float("nan")
    phi = float(m.solid_volume_fraction.evaluate(np.array([0.3]))[0])
    eta, d = scene.fluid.viscosity, scene.grains.diameter
    cd = 150.0 * eta * phi**2 / ((1 - phi) * d**2)
    lam = cd * (1.0 / (scene.grains.density * phi) + 1.0 / (scene.fluid.density * (1 - phi)))
    return 1.0 / lam


def cfl_prediction(scene, result):
    """Steps the waves alone call for: ∫ a_max(t)/(Cr Δx) dt with a_max = max over cells of
    the largest layer speed + √(g cosζ H) (H the whole stack), sampled at the outputs
    (trapezoid rule)."""
    f = result.fields
    H = sum(f[k] for k in THICK if k in f)
    u = np.max([np.abs(v) for k, v in f.items() if k.endswith("_velocity")], axis=0)
    gc = scene.numerics.gravity * np.cos(result.bed_inclination)
    a = (u + np.sqrt(gc * H)).max(axis=1)
    dx = result.x[1] - result.x[0]
    from graflow.binding import courant  # 'auto' resolved by path

    return float(np.trapezoid(a, result.times) / (courant(scene) * dx))


def resolution_point(config, extra, cells, end_time):
    """Runs on the grid ladder ``cells`` (each twice the last): the relative L1 distance of
    each run from the run 4× finer, the observed order of the successive differences, the
    grain front, and step statistics of the third run (N = 400)."""
    profiles, info = {}, {}
    for n in cells:
        data = _base(config, **_merge(extra, {"domain": {"cells": n},
                                              "numerics": {"end_time": end_time,
                                                           "output_interval": end_time / 12}}))
        scene, r, wall = run_scene(data)
        if r.status != "completed":
            return {"status": r.status, "failure": r.failure.message, "cells": n}
        g, w = phase_profiles(r, scene.grains.volume_fraction)
        profiles[n] = (g[-1], w[-1], r.x)
        info[n] = (scene, r, wall)
    row = {"status": "completed"}
    for k, name in ((0, "grains"), (1, "fluid")):
        for a, b in zip(cells, cells[2:]):
            row[f"{name}_rel_l1_{a}_vs_{b}"] = rel_l1(profiles[a][k], profiles[b][k])
        # successive differences d_N = |u_N − u_2N|: their decay rate is the observed order
        # (least-squares over the ladder; one ratio alone is noisy on these flows)
        d = [rel_l1(profiles[a][k], profiles[b][k]) for a, b in zip(cells, cells[1:])]
        row[f"{name}_successive_rel_l1"] = d
        row[f"{name}_observed_order"] = (float(-np.polyfit(np.log(cells[:-1]), np.log(d), 1)[0])
                                         if min(d) > 0 else float("nan"))
    for n in (cells[0], cells[2]):
        row[f"grain_front_{n}_m"] = front(profiles[n][2], profiles[n][0])
    scene, r, wall = info[cells[2]]
    row["steps"] = r.steps
    row["steps_per_simulated_s"] = r.steps / end_time
    row["cfl_predicted_steps"] = cfl_prediction(scene, r)
    row["steps_over_cfl_prediction"] = r.steps / row["cfl_predicted_steps"]
    row["mean_dt_s"] = end_time / r.steps
    row["drag_relaxation_time_s"] = drag_relaxation_time(scene)
    row["wall_s"] = wall
    return row


LADDER = (100, 200, 400, 800)  # steps statistics: the 400-cell run (the test matrix's Δx/2)


def resolution(quick):
    cells = (50, 100, 200, 400) if quick else LADDER
    out = {}
    for axis, values in axes(quick).items():
        out[axis] = {}
        for config in CONFIGS:
            out[axis][config] = {label: resolution_point(config, extra, cells, 0.6)
                                 for label, extra in values.items()}
    return out, cells


def temporal_stiffness(quick):
    """Temporal error at fixed N = 400: Cr 0.4 against Cr 0.05 (relative L1 of the grain
    volume profile, saturated base scene at 0.6 s) along the diameter and viscosity axes,
    with the dilatancy (pore-pressure feedback, Eqs. 73, 80) on and off."""
    n = 200 if quick else 400
    points = {"diameter": [1e-4, 3e-4, 1e-3, 1e-2], "viscosity": [1e-3, 1e-2, 0.1, 1.0]}
    out = {}
    for axis, values in points.items():
        rows = []
        for v in (values[::2] if quick else values):
            extra = ({"grains": {"diameter": v}} if axis == "diameter"
                     else {"fluid": {"viscosity": v}})
            row = {axis: v}
            for dil in (True, False):
                prof = {}
                for cr in (0.05, 0.4):
                    data = _base("saturated", **_merge(extra, {
                        "mixture": {"dilatancy": dil}, "domain": {"cells": n},
                        "numerics": {"courant": cr, "end_time": 0.6, "output_interval": 0.05}}))
                    scene, r, _ = run_scene(data)
                    prof[cr] = phase_profiles(r, scene.grains.volume_fraction)[0][-1]
                    if cr == 0.4:
                        row[f"steps_dilatancy_{dil}"] = r.steps
                row[f"grains_rel_l1_cr0.4_vs_cr0.05_dilatancy_{dil}"] = float(
                    np.abs(prof[0.4] - prof[0.05]).sum() / np.abs(prof[0.05]).sum())
            row["drag_relaxation_time_s"] = drag_relaxation_time(parse_scene(_base(
                "saturated", **extra)))
            rows.append(row)
        out[axis] = {"cells": n, "rows": rows}
    return out


# --- 4. Courant number ----------------------------------------------------------------------

def courant(quick):
    crs = [0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 1.0] if quick else [
        0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
    n = 200 if quick else 400
    out = {}
    for config in CONFIGS:
        rows, ref = [], None
        for cr in crs:
            data = _base(config, domain={"cells": n},
                         numerics={"courant": cr, "end_time": 0.6, "output_interval": 0.05})
            scene, r, wall = run_scene(data)
            row = {"courant": cr, "status": r.status, "steps": r.steps, "wall_s": wall}
            if r.status == "completed":
                g, w = phase_profiles(r, scene.grains.volume_fraction)
                if ref is None:
                    ref = (g[-1], w[-1], r.steps)
                row["grains_rel_l1_vs_cr0.05"] = float(np.abs(g[-1] - ref[0]).sum()
                                                       / np.abs(ref[0]).sum())
                row["fluid_rel_l1_vs_cr0.05"] = float(np.abs(w[-1] - ref[1]).sum()
                                                      / np.abs(ref[1]).sum())
                row["realised_mean_courant"] = 0.05 * ref[2] / r.steps
            else:
                row["failure"] = r.failure.message
            plain = _merge(data, {"numerics": {"max_step_halvings": 0}})
            _, r0, _ = run_scene(plain)
            row["without_halving"] = (r0.status if r0.status == "completed"
                                      else r0.failure.message)
            rows.append(row)
        # the spatial yardstick: N/2 against N at Cr 0.4
        half = _base(config, domain={"cells": n // 2},
                     numerics={"end_time": 0.6, "output_interval": 0.05})
        full = _base(config, domain={"cells": n},
                     numerics={"end_time": 0.6, "output_interval": 0.05})
        (sh, rh, _), (sf, rf, _) = run_scene(half), run_scene(full)
        gh, _ = phase_profiles(rh, sh.grains.volume_fraction)
        gf, _ = phase_profiles(rf, sf.grains.volume_fraction)
        out[config] = {"cells": n, "rows": rows,
                       "grains_rel_l1_half_vs_full_resolution": rel_l1(gh[-1], gf[-1])}
    return out


# --- 5. velocity differences and hyperbolicity --------------------------------------------

def state_from_fields(result, k, j, phi_g):
    """The 8-row state of cell j at output k (velocities are q/h where h ≥ h_min)."""
    f = result.fields
    hg, hf = f["grain_layer_thickness"][k, j], f["fluid_layer_thickness"][k, j]
    hm, phi = f["mixture_layer_thickness"][k, j], f["mixture_layer_solid_volume_fraction"][k, j]
    hs, hw = hm * phi, hm * (1 - phi)
    return np.array([hg, hg * f["grain_layer_velocity"][k, j], hf,
                     hf * f["fluid_layer_velocity"][k, j], hs,
                     hs * f["mixture_layer_grain_velocity"][k, j], hw,
                     hw * f["mixture_layer_fluid_velocity"][k, j]])


def two_layer_states(result, upper, phi_g):
    """Statistics of the (output, cell) states with an upper layer and a mixture both thicker
    than 1 mm: the fraction whose quasi-linear matrix (test_wave_speeds: flux Jacobian by
    central differences + the non-conservative products) has complex eigenvalues, with
    |Im λ| > 1e-4 of the speed bound (the differencing noise is 5e-6 of it on states at rest),
    the largest |Im λ| over the bound (the growth rate of a mode of wavenumber k is |Im λ| k,
    so at the grid scale it grows like 1/Δx), and the largest slip over the slip limit's
    bound c_int = √(g cosζ (1 − ρ_upper/ρ_mixture) H) (graflow.numerics.mixture_sources)
    with the fraction of states more than 1 % beyond it (the limit is applied before the basal
    friction of the same step, which can add a few per cent)."""
    f = result.fields
    up = f[f"{upper}_layer_thickness"]
    hm = f["mixture_layer_thickness"]
    gc = result.scene.numerics.gravity * np.cos(result.bed_inclination)
    rho_s, rho_f = result.scene.grains.density, result.scene.fluid.density
    rho_up = rho_f if upper == "fluid" else phi_g * rho_s
    count = complex_ = beyond = denser = 0
    worst = worst_slip = 0.0
    for k, j in zip(*np.nonzero((up > 1e-3) & (hm > 1e-3))):
        U = state_from_fields(result, k, j, phi_g)
        hi, lo = wave.bound(U)
        a = max(hi, -lo)
        eig = np.linalg.eigvals(wave.jacobian(U) + wave.nc_matrix(U))
        im = float(np.abs(eig.imag).max() / a)
        count += 1
        complex_ += int(im > 1e-4)
        worst = max(worst, im)
        phi = U[4] / (U[4] + U[6])
        rho_m = rho_s * phi + rho_f * (1 - phi)
        us, uw = U[5] / U[4], U[7] / U[6]
        lower_u = (rho_s * phi * us + rho_f * (1 - phi) * uw) / rho_m if upper == "fluid" else us
        upper_u = U[3] / U[2] if upper == "fluid" else U[1] / U[0]
        c_int = math.sqrt(gc[j] * max(1 - rho_up / rho_m, 0.0) * (U[0] + U[2] + U[4] + U[6]))
        if c_int > 0:
            ratio = abs(upper_u - lower_u) / c_int
            worst_slip = max(worst_slip, ratio)
            beyond += int(ratio > 1.01)
        else:  # upper layer at least as dense as the mixture: no internal wave at all
            denser += 1
    nan = float("nan")
    return {"two_layer_states_checked": count,
            "non_hyperbolic_fraction": complex_ / count if count else nan,
            "max_imag_over_bound": worst if count else nan,
            "max_slip_over_internal_wave_speed": worst_slip if count else nan,
            "slip_beyond_internal_wave_speed_fraction": beyond / count if count else nan,
            "upper_layer_denser_fraction": denser / count if count else nan}


def hyperbolicity(quick):
    # the quasi-linear matrix of test_wave_speeds is written for the base scene's 20° bed,
    # γ = 1000/2650, φ^g = 0.6 and h_min = 1e-4 (asserted here)
    assert abs(wave.GAMMA - WATER["density"] / GRAINS["density"]) < 1e-15
    assert wave.PHI_G == GRAINS["volume_fraction"]
    cells = (50, 100, 200, 400) if quick else LADDER
    out = {}
    for config, upper in (("over_saturated", "fluid"), ("under_saturated", "grain")):
        rows = []
        for du in ([0.0, 2.0, 8.0] if quick else [0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0]):
            for limit in (True, False):
                extra = _merge(_slip(config, du), {"mixture": {"slip_limit": limit}})
                row = {"slip_m_s": du, "slip_limit": limit,
                       **resolution_point(config, extra, cells, 0.6)}
                data = _base(config, **_merge(extra, {"domain": {"cells": cells[1]},
                                                      "numerics": {"end_time": 0.6}}))
                scene, r, _ = run_scene(data)
                row.update(two_layer_states(r, upper, scene.grains.volume_fraction))
                rows.append(row)
        out[config] = rows
    return out


# --- tables ---------------------------------------------------------------------------------

def _fmt(v, spec=".3g"):
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def print_tables(res):
    print("\n== 1. run-out against h_min (chute, N = %d) ==" % res["meta"]["hmin_cells"])
    for name, rows in res["hmin_runout"].items():
        print(f"{name:16s} " + "  ".join(
            f"{r['h_min']:.0e}: front {r['front_m']:.3f} ({r['front_change_m']:+.3f}) "
            f"L1 {r['l1_change_vs_first']:.2g}" for r in rows[::2]))
    for name, rows in res["exact_vs_hmin"].items():
        print(f"{name:16s} " + "  ".join(
            f"{r['h_min']:.0e}: L1 {r['l1_m2']:.3g} front err {r['front_error_m']:+.3f}"
            for r in rows[::2]))
    c, m, f, ff = res["meta"]["resolution_cells"]
    print(f"\n== 2./3. relative L1 of N = {c} from N = {f} (grains g, fluid f), observed order "
          f"p of the successive differences {c}…{ff}; steps of N = {f} over the CFL "
          "prediction ==")
    for axis, configs in res["resolution"].items():
        for config, points in configs.items():
            cells = []
            for label, row in points.items():
                if row["status"] != "completed":
                    cells.append(f"{label}: FAILED")
                    continue
                cells.append(f"{label}: g {row[f'grains_rel_l1_{c}_vs_{f}']:.2g} "
                             f"(p {row['grains_observed_order']:.2g}) "
                             f"f {row[f'fluid_rel_l1_{c}_vs_{f}']:.2g} "
                             f"st/cfl {row['steps_over_cfl_prediction']:.2f}")
            print(f"{axis:13s} {config:15s} " + " | ".join(cells))
    print("\n== 3b. temporal error, Cr 0.4 against 0.05 (grains, relative L1), "
          "dilatancy on/off ==")
    for axis, block in res["temporal_stiffness"].items():
        print(f"{axis:10s} " + " | ".join(
            f"{r[axis]:g}: on {r['grains_rel_l1_cr0.4_vs_cr0.05_dilatancy_True']:.3g} "
            f"off {r['grains_rel_l1_cr0.4_vs_cr0.05_dilatancy_False']:.3g} "
            f"(tau_drag {r['drag_relaxation_time_s']:.2g} s)" for r in block["rows"]))
    print("\n== 4. Courant number (relative L1 against Cr 0.05) ==")
    for config, block in res["courant"].items():
        yard = block["grains_rel_l1_half_vs_full_resolution"]
        print(f"{config:15s} yardstick N/2 vs N: {yard:.3g}; "
              + " | ".join(f"{r['courant']:g}: " + (
                  f"{r['grains_rel_l1_vs_cr0.05']:.2g}, Cr_eff {r['realised_mean_courant']:.2f}"
                  if r["status"] == "completed" else "FAILED")
                  + ("" if r["without_halving"] == "completed" else " (fails w/o halving)")
                  for r in block["rows"]))
    print("\n== 5. slip between the layers: non-hyperbolic fraction and coarse/fine ==")
    for config, rows in res["hyperbolicity"].items():
        for r in rows:
            if r["status"] != "completed":
                print(f"{config:15s} du {r['slip_m_s']:g} limit {r['slip_limit']}: FAILED")
                continue
            print(f"{config:15s} du {r['slip_m_s']:g} limit {str(r['slip_limit']):5s}: "
                  f"non-hyperbolic {r['non_hyperbolic_fraction']:.3f} "
                  f"of {r['two_layer_states_checked']} (max Im/a "
                  f"{r['max_imag_over_bound']:.3f}; slip/c_int max "
                  f"{r['max_slip_over_internal_wave_speed']:.2f}, > 1.01 in "
                  f"{r['slip_beyond_internal_wave_speed_fraction']:.3f}); grains L1 "
                  f"{r[f'grains_rel_l1_{c}_vs_{f}']:.3g} (p {r['grains_observed_order']:.2f}); "
                  f"fluid L1 {r[f'fluid_rel_l1_{c}_vs_{f}']:.3g} "
                  f"(p {r['fluid_observed_order']:.2f})")


def _clean(obj):
    """NaN → None, so that the file is strict JSON."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer points, coarser grids")
    parser.add_argument("--out", type=Path, default=ROOT / "workflows" / "results"
                        / "extremes.json")
    args = parser.parse_args()
    t0 = time.perf_counter()
    h_mins = ([1e-6, 1e-4, 1e-2] if args.quick
              else [1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2])
    hmin_cells = 200 if args.quick else 400
    res = {"meta": {"graflow": __version__, "numba": numba.__version__,
                    "numpy": np.__version__, "python": platform.python_version(),
                    "machine": platform.machine(), "cpu_count": os.cpu_count(),
                    "quick": args.quick, "hmin_cells": hmin_cells}}
    res["hmin_runout"] = hmin_runout(h_mins, hmin_cells)
    res["exact_vs_hmin"] = exact_vs_hmin(h_mins, hmin_cells)
    res["resolution"], cells = resolution(args.quick)
    res["meta"]["resolution_cells"] = list(cells)
    res["temporal_stiffness"] = temporal_stiffness(args.quick)
    res["courant"] = courant(args.quick)
    res["hyperbolicity"] = hyperbolicity(args.quick)
    res["meta"]["wall_time_s"] = time.perf_counter() - t0
    print_tables(res)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_name(args.out.name + ".tmp")
    tmp.write_text(json.dumps(_clean(res), indent=1, allow_nan=False))
    os.replace(tmp, args.out)
    print(f"\nwrote {args.out} ({res['meta']['wall_time_s']:.0f} s)")


if __name__ == "__main__":
    main()
