"""Where a two-phase run leaves the hyperbolic range of its equations (issue 11).

Runs a scene and, at every output time, evaluates the quasi-linear matrix
A(U) = ∂F/∂U + B(U) of each cell holding a mixture thicker than ``--min-mixture``
(graflow.numerics.quasi_linear): the flux Jacobian of the kernel plus the non-conservative
products (layered and phased interplay, Eqs. 48–50, 57–59). Where A has complex eigenvalues
the equations are not hyperbolic there, and a disturbance of wavelength 2Δx grows at
σ = π max|Im λ|/Δx [s-1]: faster on a finer grid, so that refining neither Δx nor Δt makes
such a run converge (docs/two-phase.md, Section 6, "Why Taylor-Noonan's order falls with
refinement"). For each time the tool reports the cells examined, the share of them that is
not hyperbolic, the largest |Im λ| with its cell and state, σ at the grid scale, and which
group of terms the loss needs (``phased`` or ``layered`` alone off at that cell).

    python workflows/hyperbolicity_map.py [--case taylor-noonan-2022-saturated]
        [--column dense,2.5e-3[,viscosity]] [--courant 0.4] [--cells N] [--out FILE.json]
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
from graflow.grid import Grid1D
from graflow.numerics.quasi_linear import quasi_linear_eigenvalues, state_from_fields
from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.two_phase import parameters

ROOT = Path(__file__).resolve().parents[1]
#: |Im λ| below this share of max|λ| counts as round-off of the finite-difference Jacobian
#: (relative step 1e-6: eigenvalue errors ≈ 1e-6 relative, √ of that for a double root)
IMAG_TOL = 1e-3

_spec = importlib.util.spec_from_file_location("round_off_trace",
                                               ROOT / "workflows" / "round_off_trace.py")
_rot = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_rot)


def hyperbolicity(result, scene, min_mixture: float) -> list[dict]:
    """Per output time of ``result`` (graflow.solver.run of ``scene``): what the module
    docstring lists."""
    p = parameters(scene)
    grid = Grid1D.from_scene(scene)
    gc = np.asarray(grid.gc_c)[grid.ng:grid.ng + grid.n]
    dx = float(grid.dx)
    x = np.asarray(result.x)
    fields = result.fields
    rows = []
    for k, t in enumerate(np.asarray(result.times)):
        hm = np.nan_to_num(np.asarray(fields["mixture_layer_thickness"][k]))
        cells = np.nonzero(hm > min_mixture)[0]
        lost, worst, at = 0, 0.0, None
        for j in cells:
            U = state_from_fields(fields, k, j)
            ev = quasi_linear_eigenvalues(U, gc[j], p.gamma, p.phi_g, p.h_min)
            im = float(np.abs(ev.imag).max())
            if im > IMAG_TOL * float(np.abs(ev).max()):
                lost += 1
                if im > worst:
                    worst, at = im, (int(j), U)
        row = {"t": float(t), "cells": int(len(cells)), "not_hyperbolic": lost,
               "share": lost / len(cells) if len(cells) else 0.0, "max_imag_speed": worst,
               "grid_scale_growth_rate": math.pi * worst / dx}
        if at is not None:
            j, U = at
            row.update({"x": float(x[j]), "state": U.tolist(), "needs": {
                name: bool(float(np.abs(quasi_linear_eigenvalues(
                    U, gc[j], p.gamma, p.phi_g, p.h_min, **{name: False}).imag).max())
                    <= IMAG_TOL * float(np.abs(ev).max()))
                for name in ("phased", "layered")}})
        rows.append(row)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="taylor-noonan-2022-saturated")
    ap.add_argument("--column", default=None, help="packing,diameter[,viscosity]")
    ap.add_argument("--courant", type=float, default=0.4)
    ap.add_argument("--cells", type=int, default=None, help="default: the scene's")
    ap.add_argument("--min-mixture", type=float, default=1e-3,
                    help="mixture thickness [m] above which a cell is examined")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    data = copy.deepcopy(_rot.scene_data(args.case, args.column))
    data = _rot._dtc.with_numerics(data, args.courant, args.cells)
    scene = parse_scene(data)
    t0 = time.perf_counter()
    rows = hyperbolicity(run(scene), scene, args.min_mixture)
    for r in rows:
        where = (f" at x = {r['x']:.2f} m, needs {r['needs']}" if "x" in r else "")
        print(f"t = {r['t']:.2f} s: {r['not_hyperbolic']} of {r['cells']} cells not hyperbolic,"
              f" max|Im λ| {r['max_imag_speed']:.3g} m/s, grid-scale growth"
              f" {r['grid_scale_growth_rate']:.3g} s-1{where}", flush=True)
    out = {"command": "hyperbolicity_map.py", **{k: (str(v) if isinstance(v, Path) else v)
                                                 for k, v in vars(args).items()},
           "dx": float(Grid1D.from_scene(scene).dx), "times": rows,
           "wall_s": time.perf_counter() - t0}
    if args.out:
        write_json(args.out, out)


if __name__ == "__main__":
    main()
