"""Δt and grid convergence of two-phase runs, on what a user reads (issue 11).

For every scene: the Courant numbers 0.4, 0.2, 0.1, 0.05 against a Courant-0.0125 reference
at N cells, and N at Courant 0.4 against 2N (the discretisation-error yardstick); optionally
(--grid) N, 2N, 4N, 8N against 16N at Courant 0.4. Distances are those of
:func:`graflow.tradeoff.convergence.distance`: relative L1 of each phase's equivalent
thickness, the grain and fluid fronts, the regime fractions; observed orders between
successive levels. Writes ``workflows/results/dt_convergence.json``.

Scenes: the dense and loose saturated columns (experiments/scenes/saturated_column_*.yaml)
with grain diameters 0.1, 0.5, 2.5 and 8 mm, and the two-phase runs of the cases
(``--cases``: experiment names, default the Taylor-Noonan saturated, He et al. fine and
coarse, Ceccato and the drum).

With ``--floor`` each scene also gets the sensitivity floor of its reference
(:func:`sensitivity_floor`): the distances of runs at Courant 0.0125 × (1 − r), r = 2, 4, 6,
8 %, from the reference. Where the solution depends smoothly on Δt these are about r times
the reference's own Δt error, far below every level's error; where it does not (a
disturbance that grows from the grid scale, docs/two-phase.md Section 6, "Taylor-Noonan's
error floor is a sensitivity floor") they are as large as the errors, and an order measured
against that reference says nothing. ``dt_orders_above_floor`` keeps the orders between
levels whose errors both exceed ``FLOOR_FACTOR`` times the median floor (None elsewhere).

Every scene also gets ``richardson`` (:func:`graflow.tradeoff.convergence.richardson_errors`):
the first-order Richardson extrapolations of successive Courant pairs and how much they
change from one pair to the next, beside the runs' own successive changes. Neither needs
the reference: where the Δt error is a smooth A·Δt + B·Δt² the extrapolations change at
order 2, well below the runs' changes; where they change as much as the runs do, the answer
is not a smooth function of Δt at those steps, whatever the orders against the reference say.

    python workflows/dt_convergence.py [--columns-only] [--cases NAME ...] [--grid]
                                       [--floor] [--cells N] [--end-time T]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from graflow.campaign.files import write_json
from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.tradeoff.convergence import distance, observed_orders, richardson_errors

ROOT = Path(__file__).resolve().parents[1]
COURANTS = (0.4, 0.2, 0.1, 0.05)
REFERENCE_COURANT = 0.0125
DIAMETERS = (1e-4, 5e-4, 2.5e-3, 8e-3)
#: relative Courant changes of the sensitivity floor's runs (:func:`sensitivity_floor`)
FLOOR_RATIOS = (0.02, 0.04, 0.06, 0.08)
#: an error counts as above the floor at this multiple of the floor's median: the reference
#: is then off the converged answer by at most a quarter of the error, so that an order from
#: two such errors is uncertain by at most log2(5/3) = 0.74 and typically far less
FLOOR_FACTOR = 4.0


def column(packing: str, diameter: float, cells: int = 140, end_time: float = 0.5,
           viscosity: float | None = None) -> dict:
    """The saturated column of experiments/scenes (dense φ^s0 = 0.6 or loose 0.55) with grains
    of ``diameter`` [m], ``cells`` cells, output every 0.05 s to ``end_time``; ``viscosity``
    [Pa s] replaces the scene's 0.02 (1e-3: water)."""
    data = yaml.safe_load((ROOT / "experiments" / "scenes"
                           / f"saturated_column_{packing}.yaml").read_text())
    data["grains"]["diameter"] = diameter
    if viscosity is not None:
        data["fluid"]["viscosity"] = viscosity
    data["domain"]["cells"] = cells
    data["numerics"].update(end_time=end_time, output_interval=0.05)
    data.pop("gauges", None)
    return data


def with_numerics(data: dict, courant: float | None = None, cells: int | None = None) -> dict:
    out = {**data, "numerics": dict(data["numerics"]), "domain": dict(data["domain"])}
    if courant is not None:
        out["numerics"]["courant"] = courant
    if cells is not None:
        out["domain"]["cells"] = cells
    return out


def completed(result, what: str):
    """``result``; a run that did not complete raises, naming ``what`` and its diagnostic
    (its figures would be those of a truncated or blown-up state)."""
    if result.status != "completed":
        message = result.failure.message if result.failure is not None else "no diagnostic"
        raise RuntimeError(f"{what} did not complete: {message}")
    return result


def completed_run(data: dict):
    """The run of the scene mapping ``data``, checked by :func:`completed`."""
    return completed(run(parse_scene(data)), data.get("title", "a run"))


def sensitivity_floor(data: dict, courant: float = REFERENCE_COURANT, reference=None,
                      ratios: tuple[float, ...] = FLOOR_RATIOS) -> dict:
    """How far runs of the scene mapping ``data`` at ``courant`` × (1 − r) lie from the run at
    ``courant`` (``reference``, run here if not given), r in ``ratios``: ``{"ratios",
    "grains_l1", "fluid_l1"}`` (lists, :func:`graflow.tradeoff.convergence.distance`) and
    ``median`` of each. A smooth dependence on Δt makes them about r × the Δt error at
    ``courant``; a sensitive one (disturbances that grow) makes them independent of r."""
    if reference is None:
        reference = completed_run(with_numerics(data, courant))
    d = [distance(completed_run(with_numerics(data, courant * (1.0 - r))), reference)
         for r in ratios]
    out = {"courant": courant, "ratios": list(ratios)}
    for key in ("grains_l1", "fluid_l1"):
        out[key] = [x[key] for x in d]
    out["median"] = {key: float(np.median(out[key])) for key in ("grains_l1", "fluid_l1")}
    return out


def orders_above_floor(errors: list[float], floor: float,
                       factor: float = FLOOR_FACTOR) -> list[float | None]:
    """The observed orders of successive ``errors`` (Δt halved) where both exceed ``factor`` ×
    ``floor``; None where one does not (it is within reach of the reference's own
    sensitivity)."""
    orders = observed_orders(errors)
    return [float(o) if min(errors[k], errors[k + 1]) > factor * floor else None
            for k, o in enumerate(orders)]


def study(data: dict, grid: bool = False, floor: bool = False) -> dict:
    """Δt (and grid) convergence of one scene (a scene mapping); with ``floor`` the
    reference's sensitivity floor (:func:`sensitivity_floor`) and the orders above it."""
    n = int(data["domain"]["cells"])
    t0 = time.perf_counter()
    ref = completed_run(with_numerics(data, REFERENCE_COURANT))
    runs = {c: completed_run(with_numerics(data, c)) for c in COURANTS}
    fine = completed_run(with_numerics(data, 0.4, 2 * n))
    dt_dist = {c: distance(runs[c], ref) for c in COURANTS}
    out = {"cells": n, "dx": float(ref.x[1] - ref.x[0]),
           "dt": {str(c): dt_dist[c] for c in COURANTS},
           "grid_n_vs_2n": distance(runs[0.4], fine),
           "steps": {str(c): runs[c].steps for c in COURANTS} | {"reference": ref.steps}}
    out["dt_orders"] = {key: observed_orders([dt_dist[c][key] for c in COURANTS])
                        for key in ("grains_l1", "fluid_l1")}
    out["richardson"] = richardson_errors([runs[c] for c in COURANTS], ref)
    if floor:
        out["floor"] = sensitivity_floor(data, REFERENCE_COURANT, ref)
        out["dt_orders_above_floor"] = {
            key: orders_above_floor([dt_dist[c][key] for c in COURANTS],
                                    out["floor"]["median"][key])
            for key in ("grains_l1", "fluid_l1")}
    if grid:
        levels = [n, 2 * n, 4 * n, 8 * n]
        finest = completed_run(with_numerics(data, 0.4, 16 * n))
        g_runs = {m: (runs[0.4] if m == n else fine if m == 2 * n
                      else completed_run(with_numerics(data, 0.4, m))) for m in levels}
        g_dist = {m: distance(g_runs[m], finest) for m in levels}
        out["grid"] = {str(m): g_dist[m] for m in levels}
        out["grid_orders"] = {key: observed_orders([g_dist[m][key] for m in levels])
                              for key in ("grains_l1", "fluid_l1")}
    out["wall_s"] = time.perf_counter() - t0
    return out


def case_scenes(names: list[str]) -> dict[str, dict]:
    from graflow.experiments import REGISTRY
    from graflow.solver import needs_two_phase

    out = {}
    for name in names:
        case = REGISTRY[name]()
        for run_name, scene in case.runs().items():
            if needs_two_phase(scene):
                out[f"{name}/{run_name}"] = scene.model_dump(mode="json")
    return out


def _fmt(values) -> str:
    return " / ".join(f"{v:.2g}" for v in values)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--columns-only", action="store_true")
    ap.add_argument("--cases", nargs="*", default=["taylor-noonan-2022-saturated",
                                                   "he-2022-immersed-fine",
                                                   "he-2022-immersed-coarse", "ceccato-2020",
                                                   "leonardi-2015-drum"])
    ap.add_argument("--grid", action="store_true", help="also N … 8N against 16N")
    ap.add_argument("--floor", action="store_true",
                    help="also the reference's sensitivity floor (4 more reference runs)")
    ap.add_argument("--cells", type=int, default=140)
    ap.add_argument("--end-time", type=float, default=0.5)
    ap.add_argument("--integrator", default=None,
                    help="numerics.time_integrator of every run (default: the scene's)")
    ap.add_argument("--out", default=str(ROOT / "workflows" / "results" / "dt_convergence.json"))
    args = ap.parse_args()
    scenes = {f"column_{packing}_d{d * 1e3:g}mm": column(packing, d, args.cells, args.end_time)
              for packing in ("dense", "loose") for d in DIAMETERS}
    scenes.update({f"column_{packing}_d{d * 1e3:g}mm_water":
                   column(packing, d, args.cells, args.end_time, viscosity=1e-3)
                   for packing in ("dense", "loose") for d in DIAMETERS})
    if not args.columns_only:
        scenes.update(case_scenes(args.cases))
    if args.integrator:
        for data in scenes.values():
            data["numerics"]["time_integrator"] = args.integrator
    results = {}
    for name, data in scenes.items():
        results[name] = study(data, grid=args.grid, floor=args.floor)
        r = results[name]
        print(f"{name}: Cr 0.4 vs {REFERENCE_COURANT}: grains L1 {r['dt']['0.4']['grains_l1']:.3g}"
              f" front {r['dt']['0.4']['grains_front']:.3g} m; N vs 2N grains L1 "
              f"{r['grid_n_vs_2n']['grains_l1']:.3g}; orders {r['dt_orders']['grains_l1']};"
              f" regimes (wet cells / cells of the flow) {r['dt']['0.4']['regimes']:.3g} /"
              f" {r['dt']['0.4']['regimes_flow']:.3g}, N vs 2N"
              f" {r['grid_n_vs_2n']['regimes']:.3g} / {r['grid_n_vs_2n']['regimes_flow']:.3g}"
              f" ({r['wall_s']:.0f} s)", flush=True)
        rich = r["richardson"]["grains"]
        print(f"  Richardson (grains): extrapolations change by {_fmt(rich['changes'])}"
              f" against the runs' {_fmt(rich['run_changes'])}", flush=True)
        if args.floor:
            print(f"  floor (median, Cr {REFERENCE_COURANT} x (1 - r)): grains L1"
                  f" {r['floor']['median']['grains_l1']:.3g}, fluid L1"
                  f" {r['floor']['median']['fluid_l1']:.3g}; orders above"
                  f" {FLOOR_FACTOR:g}x floor {r['dt_orders_above_floor']['grains_l1']}",
                  flush=True)
        write_json(Path(args.out), results)


if __name__ == "__main__":
    main()
