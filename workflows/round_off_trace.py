"""Where a two-phase run amplifies round-off (issue 11): the steps at which a perturbation of
the Courant number by ε stops growing smoothly and jumps, and whether the jump comes from the
face fluxes or from the cell's sources.

Two runs of one scene, at Courant C and C (1 + ε), are stepped together one time step at a
time (``two_phase.TwoPhaseStepper``). After each step: the largest difference of a thickness
row between them (m) and its cell. A **jump** is a step whose difference is more than
``--ratio`` times the largest of the five steps before it: a discrete decision that the
perturbation flipped (a layer present or not, a switch of the model), where a smooth run
grows by a few per cent per step. The runs are compared at equal step counts, so ε must be
small (1e-12 … 1e-9): with ε = 1e-6 their times drift apart enough that a front entering a
cell one step earlier in one run reads as a jump. For each jump the tool reports the cell, the two runs'
states of it and its neighbours before the step, and the largest difference of the face
fluxes of the step's last stage (``w["H"]``): far above the state difference before the step
(``--ratio`` times), the jump is made at a face (reconstruction, speeds, fluxes); else by a
cell's sources. What it finds is in docs/two-phase.md, Section 6 ("Where round-off is
amplified").

    python workflows/round_off_trace.py [--case taylor-noonan-2022-saturated]
        [--column dense,2.5e-3[,viscosity]] [--courant 0.1] [--eps 1e-12] [--t-end 10]
        [--ratio 10] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import time
from pathlib import Path

import numpy as np

from graflow.campaign.files import write_json
from graflow.numerics.rows import HF, HG, HS, HW
from graflow.schemas import parse_scene
from graflow.two_phase import TwoPhaseStepper

ROOT = Path(__file__).resolve().parents[1]
THICKNESS_ROWS = [HG, HF, HS, HW]
#: steps before a jump its difference is compared with
WINDOW = 5

_spec = importlib.util.spec_from_file_location("dt_convergence",
                                               ROOT / "workflows" / "dt_convergence.py")
_dtc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_dtc)


def scene_data(case: str | None, column: str | None) -> dict:
    """The scene: the first run of an experiment case, or a saturated column of
    workflows/dt_convergence.py ("packing,diameter[,viscosity]", N = 140, 0.5 s)."""
    if column:
        parts = column.split(",")
        visc = float(parts[2]) if len(parts) > 2 and parts[2] else None
        return _dtc.column(parts[0], float(parts[1]), 140, 0.5, visc)
    scenes = _dtc.case_scenes([case])
    return next(iter(scenes.values()))


def trace(data: dict, courant: float, eps: float, t_end: float, ratio: float) -> dict:
    """Step the two runs to ``t_end`` (the scene's end time if sooner); the jumps found."""
    data = copy.deepcopy(data)
    t_end = min(t_end, float(data["numerics"]["end_time"]))
    runs = [TwoPhaseStepper(parse_scene(_dtc.with_numerics(data, c)))
            for c in (courant, courant * (1.0 + eps))]
    x = runs[0].grid.x
    ng = (runs[0].U.shape[1] - len(x)) // 2
    t = [0.0, 0.0]
    history: list[float] = []
    jumps = []
    t0 = time.perf_counter()
    while t[0] < t_end and t[1] < t_end:
        before = [r.state() for r in runs]
        for i, r in enumerate(runs):
            t[i], _, code = r.advance(t[i], t_end, 1)
            if code != 0:
                raise SystemExit(f"run {i} failed at t = {t[i]} (code {code})")
        diff = np.abs(runs[0].U[THICKNESS_ROWS] - runs[1].U[THICKNESS_ROWS]).max(axis=0)
        j = int(np.argmax(diff))
        d = float(diff[j])
        prior = max(history[-WINDOW:], default=0.0)
        if len(history) >= WINDOW and d > ratio * max(prior, 1e-300) and d > 1e-300:
            flux = np.abs(runs[0].w["H"] - runs[1].w["H"])
            faces = slice(max(j - 2, 0), j + 2)  # the faces of cells j − 1 … j + 1
            d_before = float(np.abs(before[0][:, j - 1:j + 2] - before[1][:, j - 1:j + 2]).max())
            d_flux = float(flux[:, faces].max())
            jumps.append({
                "step": len(history), "t": t[0], "cell": j - ng,
                "x": float(x[j - ng]) if 0 <= j - ng < len(x) else None,
                "difference": d, "difference_before": prior, "ratio": d / max(prior, 1e-300),
                "state_difference_before_step": d_before,
                "face_flux_difference": d_flux,
                "at_a_face": d_flux > ratio * d_before,
                "states_before": [b[:, j - 1:j + 2].T.tolist() for b in before],
            })
        history.append(d)
    return {"courant": courant, "eps": eps, "t_end": t_end, "steps": len(history),
            "final_difference": history[-1] if history else 0.0, "jumps": jumps,
            "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="taylor-noonan-2022-saturated")
    ap.add_argument("--column", default=None, help="packing,diameter[,viscosity]")
    ap.add_argument("--courant", type=float, default=0.1)
    ap.add_argument("--eps", type=float, default=1e-12)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--ratio", type=float, default=10.0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    out = trace(scene_data(args.case, args.column), args.courant, args.eps, args.t_end,
                args.ratio)
    print(f"{out['steps']} steps, final difference {out['final_difference']:.2e} m, "
          f"{len(out['jumps'])} jumps ({out['wall_s']:.0f} s)")
    for jump in out["jumps"]:
        where = "at a face" if jump["at_a_face"] else "in the sources"
        print(f"  step {jump['step']} t = {jump['t']:.5f} s, cell {jump['cell']} "
              f"(x = {jump['x']:.3f} m): {jump['difference_before']:.1e} -> "
              f"{jump['difference']:.1e} m, {where} (face fluxes differ by "
              f"{jump['face_flux_difference']:.1e})")
    if args.out:
        write_json(args.out, {"command": "round_off_trace.py", **vars(args),
                              "out": str(args.out), **out})


if __name__ == "__main__":
    main()
