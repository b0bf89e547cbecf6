"""Work–precision benchmark: graflow's pure-fluid path against PyClaw on Stoker's dam break.

Problem: shallow water on x in [-1, 1] m, h = 1 m for x < 0 and 0.1 m for x >= 0, at rest,
outflow boundaries, g = 9.81 m s-2, frictionless, t_end = 0.15 s. Error metric (both codes,
one function): L1(h) = mean over cells of |h - h_exact| at t_end, in m, with h_exact the exact
Stoker solution (tests/verification/exact.py, constants solved to machine precision) sampled
at the cell centres. NB: this is half the integral ∫|h - h_exact| dx over the 2 m domain that
tests/verification/test_dam_breaks.py uses.

Cost: wall time of the solve only, best of ``--repeat`` runs after an untimed warm-up (numba
compilation, module loading): graflow ``RunResult.wall_time`` (the whole ``run()``, outputs at
0 and t_end only), PyClaw ``Controller.run()`` without output (building the grid, state and
solver objects excluded; its internal solver setup on the first step included). The repeats
are interleaved (each size: repeat × every code/setting) so that load drifts on a shared
machine hit all curves alike; process CPU time is recorded too. PyClaw: ``ClawSolver1D``
(classic wave propagation, 2nd order, Fortran kernel), ``shallow_roe_with_efix_1D``, MC and
minmod wave limiters (PyClaw's default is minmod), cfl_desired 0.9 and cfl_max 1.0 (its
defaults). graflow: central-upwind / generalised minmod θ / SSP-RK2 with the settings of
``GRAFLOW`` (only ``numerics.courant`` and ``limiter_theta`` vary).
Cost at equal accuracy: log(wall) is interpolated linearly in log(L1) along each curve and
wall_graflow / wall_pyclaw is given at PyClaw's L1 values that both curves cover (and 6.1e-5).
Ritter's dry-bed dam break (h = 0 for x >= 0) is run once per code/setting at N = 1000.

PyClaw lives in its own virtualenv, /work/pyclaw-venv (``python -m venv``; ``pip install numpy
meson-python meson ninja``; ``PATH=/work/pyclaw-venv/bin:$PATH pip install
--no-build-isolation clawpack``, which builds the Fortran with gfortran); it runs here as a
``--worker`` subprocess in a temporary directory (PyClaw writes pyclaw.log to its cwd).

    /work/venv/bin/python workflows/pyclaw_stoker.py [--sizes 250 500 ... 20000] [--repeat 3]
        [--pyclaw-python /work/pyclaw-venv/bin/python] [--out workflows/results/pyclaw_stoker.json]

Writes the JSON (every run, settings, versions, ratios) and a PNG next to it (same stem).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
T_END, G, TARGET_L1 = 0.15, 9.81, 6.1e-5
SIZES = (250, 500, 1000, 2000, 4000, 7000, 10000, 20000)
# label -> (courant, limiter_theta); "plain" is the Cr 0.5, θ 1.3 scheme. Cr 0.499 sits
# just below the 1/2 above which a second stage faster than the first redoes the step; θ = 2 is
# the cheapest on Stoker but loses the dry front (Ritter runs), θ = 1.5 keeps it.
GRAFLOW = {"graflow_default_cr0.4_th1.3": (0.4, 1.3), "graflow_plain_cr0.5_th1.3": (0.5, 1.3),
           "graflow_cr0.5_th2.0": (0.5, 2.0), "graflow_cr0.499_th2.0": (0.499, 2.0),
           "graflow_cr0.499_th1.5": (0.499, 1.5), "graflow_cr0.7_th2.0": (0.7, 2.0)}
PYCLAW = {"pyclaw_roe_mc": "MC", "pyclaw_roe_minmod": "minmod"}


def pyclaw_worker() -> None:
    """In PyClaw's venv: one JSON request per stdin line -> one JSON result per stdout line."""
    import clawpack
    from clawpack import pyclaw, riemann

    def run_once(n, hr, limiter):
        solver = pyclaw.ClawSolver1D(riemann.shallow_roe_with_efix_1D)
        solver.kernel_language, solver.order = "Fortran", 2
        solver.limiters = getattr(pyclaw.limiters.tvd, limiter)
        solver.cfl_desired, solver.cfl_max, solver.max_steps = 0.9, 1.0, 10**7
        solver.bc_lower[0] = solver.bc_upper[0] = pyclaw.BC.extrap
        domain = pyclaw.Domain(pyclaw.Dimension(-1.0, 1.0, n, name="x"))
        state = pyclaw.State(domain, 2)
        state.problem_data["grav"] = G
        x = state.grid.x.centers
        state.q[0, :], state.q[1, :] = np.where(x < 0.0, 1.0, hr), 0.0
        claw = pyclaw.Controller()
        claw.solution, claw.solver, claw.tfinal = pyclaw.Solution(state, domain), solver, T_END
        claw.output_format, claw.keep_copy, claw.num_output_times = None, False, 1
        claw.verbosity = 0
        t0, c0, error = time.perf_counter(), time.process_time(), None
        try:
            claw.run()
        except Exception as exc:  # noqa: BLE001 - the dry-bed outcome is recorded, not raised
            error = f"{type(exc).__name__}: {exc}"
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return {"x": x.tolist(), "h": claw.solution.state.q[0].tolist(), "wall": wall, "cpu": cpu,
                "error": error, "steps": int(solver.status["numsteps"]),
                "t": float(claw.solution.t),
                "cflmax": float(solver.status["cflmax"]), "cells": n,
                "clawpack": clawpack.__version__, "numpy": np.__version__}

    run_once(100, 0.1, "MC")  # warm-up
    for line in sys.stdin:
        print(json.dumps(run_once(**json.loads(line))), flush=True)


class PyClaw:
    """The worker process, kept alive over the whole benchmark."""

    def __init__(self, python: str):
        self.tmp = tempfile.TemporaryDirectory()
        self.proc = subprocess.Popen([python, str(Path(__file__).resolve()), "--worker"],
                                     cwd=self.tmp.name, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def run(self, n: int, hr: float, limiter: str) -> dict:
        self.proc.stdin.write(json.dumps({"n": n, "hr": hr, "limiter": limiter}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        while line and not line.startswith("{"):  # anything else PyClaw prints
            line = self.proc.stdout.readline()
        if not line:  # a Fortran STOP or a crash
            raise RuntimeError(f"PyClaw worker died (exit code {self.proc.wait()})")
        return json.loads(line)

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()
        self.tmp.cleanup()


def run_graflow(n: int, hr: float, courant: float, theta: float) -> dict:
    from graflow.schemas import parse_scene
    from graflow.solver import run

    thickness = {"background": hr, "shapes": [{"kind": "box", "start": -1.0, "end": 0.0,
                                               "value": 1.0 - hr}]}
    scene = parse_scene({
        "domain": {"origin": -1.0, "length": 2.0, "cells": n, "left": "outflow",
                   "right": "outflow"},
        "fluid": {"manning_n": 0.0}, "bed": {"kind": "constant", "inclination": 0.0},
        "initial": {"fluid_layer": {"thickness": thickness, "velocity": {"background": 0.0}}},
        "numerics": {"end_time": T_END, "courant": courant, "limiter_theta": theta, "gravity": G}})
    c0 = time.process_time()
    r = run(scene)
    return {"x": r.x, "h": r.fields["fluid_layer_thickness"][-1], "wall": r.wall_time,
            "cpu": time.process_time() - c0, "steps": r.steps, "status": r.status, "cells": n,
            "t": float(r.times[-1]), "error": None if r.failure is None else str(r.failure)}


def exact_h(x, hr: float):
    sys.path.insert(0, str(ROOT))
    from tests.verification.exact import ritter, stoker, stoker_state

    if hr == 0.0:
        return ritter(np.asarray(x), T_END, g=G)
    return stoker(np.asarray(x), T_END, 1.0, hr, G, *stoker_state(1.0, hr, G))


def finish(row: dict, hr: float, stages: int) -> dict:
    """L1(h) (the same function for both codes) and per-cell costs; drops the arrays."""
    h = np.asarray(row.pop("h"), dtype=float)
    row["l1_m"] = float(np.mean(np.abs(h - exact_h(row.pop("x"), hr))))
    row["nan_cells"] = int(np.count_nonzero(~np.isfinite(h)))
    steps = max(row["steps"], 1)
    row["ns_per_cell_step"] = row["wall"] / (steps * row["cells"]) * 1e9
    row["cell_stage_updates_per_s"] = stages * steps * row["cells"] / row["wall"]
    return row


def measure(pyclaw: PyClaw, hr: float, sizes, repeat: int) -> dict:
    """Best-of-``repeat`` (by wall time) rows per code/setting, the repeats interleaved."""
    jobs = {k: (lambda n, lim=lim: pyclaw.run(n, hr, lim), 1) for k, lim in PYCLAW.items()}
    jobs.update({k: (lambda n, s=s: run_graflow(n, hr, *s), 2) for k, s in GRAFLOW.items()})
    curves = {k: [] for k in jobs}
    for n in sizes:
        runs = {k: [] for k in jobs}
        for _ in range(repeat):
            for k, (job, _stages) in jobs.items():
                runs[k].append(job(n))
        for k, rs in runs.items():
            best = dict(min(rs, key=lambda r: r["wall"]), walls=[r["wall"] for r in rs],
                        cpu=min(r["cpu"] for r in rs))
            curves[k].append(r := finish(best, hr, jobs[k][1]))
            print(f"hr={hr} {k:28s} N={n:6d} L1={r['l1_m']:.3e} m wall={r['wall']:.4f} s steps="
                  f"{r['steps']:6d} {r['ns_per_cell_step']:5.1f} ns/cell-step NaN={r['nan_cells']}"
                  f" status={r.get('status', 'n/a')} error={r['error']}", flush=True)
    return curves


def cost_ratio(code: list[dict], ref: list[dict], l1: float, key: str = "wall") -> float | None:
    """time_code / time_ref at accuracy l1, log-log interpolation along each curve."""
    def time_at(rows):
        pts = sorted((np.log(r["l1_m"]), np.log(r[key])) for r in rows if r["l1_m"] > 0)
        xs, ys = zip(*pts)
        inside = xs[0] <= np.log(l1) <= xs[-1]
        return float(np.exp(np.interp(np.log(l1), xs, ys))) if inside else None
    a, b = time_at(code), time_at(ref)
    return None if a is None or b is None else a / b


def clean(o):
    """JSON-safe copy: NaN/inf -> null, numpy scalars -> Python."""
    if isinstance(o, dict):
        return {k: clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [clean(v) for v in o]
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    return int(o) if isinstance(o, np.integer) else o


def plot(curves: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for label, rows in curves.items():
        pc = "pyclaw" in label
        ax.loglog([r["wall"] for r in rows], [r["l1_m"] for r in rows], "s--" if pc else "o-",
                  label=label, lw=2.2 if pc else 1.2, ms=4)
    ax.axhline(TARGET_L1, color="grey", ls=":", lw=1, label=f"L1 = {TARGET_L1:g} m")
    cells = [r["cells"] for rows in curves.values() for r in rows]
    ax.set(xlabel="wall time of the solve, best of repeats [s]",
           ylabel="L1(h) = mean |h − h_exact| at t = 0.15 s [m]",
           title=f"Stoker dam break (1 m | 0.1 m), N = {min(cells)}…{max(cells)} cells")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def provenance() -> dict:
    import numba

    from graflow._version import __version__

    digest = hashlib.sha256()
    for f in sorted((ROOT / "graflow").rglob("*.py")):
        digest.update(f.read_bytes())
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                          text=True).stdout.strip()
    cpu = next((ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                if ln.startswith("model name")), platform.processor())
    return {"graflow": __version__, "git_head": head, "graflow_sources_sha256": digest.hexdigest(),
            "numba": numba.__version__, "numpy": np.__version__,
            "python": platform.python_version(),
            "platform": platform.platform(), "cpu": cpu, "cpu_count": os.cpu_count()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", type=int, default=list(SIZES))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--pyclaw-python", default=os.environ.get(
        "PYCLAW_PYTHON", "/work/pyclaw-venv/bin/python"))
    parser.add_argument("--out", type=Path,
                        default=ROOT / "workflows" / "results" / "pyclaw_stoker.json")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return pyclaw_worker()
    prov, load0, t0 = provenance(), os.getloadavg(), time.time()
    for cr, th in GRAFLOW.values():
        run_graflow(100, 0.1, cr, th)  # numba compilation
    pyclaw = PyClaw(args.pyclaw_python)
    curves = measure(pyclaw, 0.1, args.sizes, args.repeat)
    ritter = {k: rows[0] for k, rows in measure(pyclaw, 0.0, [1000], 1).items()}
    pyclaw.close()
    levels = {ref: sorted({TARGET_L1, *(r["l1_m"] for r in curves[ref])}) for ref in PYCLAW}
    ratios = {f"{key}/{ref}": {label: {f"{l1:.4g}": cost_ratio(curves[label], curves[ref], l1, key)
                                       for l1 in levels[ref]} for label in GRAFLOW}
              for key in ("wall", "cpu") for ref in PYCLAW}
    for name, by_label in ratios.items():
        for label, at in by_label.items():
            print(f"{name}: {label} at equal L1 {({k: round(v, 2) for k, v in at.items() if v})}")
    prov.update(clawpack=curves["pyclaw_roe_mc"][0]["clawpack"],
                pyclaw_numpy=curves["pyclaw_roe_mc"][0]["numpy"])
    out = {"problem": "Stoker dam break, h = 1 m (x < 0) | 0.1 m, at rest, x in [-1, 1] m, "
                      f"outflow, g = {G} m s-2, frictionless, t_end = {T_END} s",
           "metric": "L1(h) = mean over cells of |h - h_exact| at t_end, m (exact at cell centres)",
           "timing": f"best of {args.repeat} interleaved runs after a warm-up; solve only "
                     "(graflow RunResult.wall_time, PyClaw Controller.run()); cpu = process time",
           "settings": {"pyclaw": {k: "ClawSolver1D classic, order 2, Fortran kernel, shallow_roe_"
                                      f"with_efix_1D, limiter {v}, cfl_desired 0.9, cfl_max 1.0"
                                   for k, v in PYCLAW.items()},
                        "graflow": {k: {"courant": c, "limiter_theta": t, "integrator": "ssp_rk2"}
                                    for k, (c, t) in GRAFLOW.items()}},
           "runs": curves, "ritter_dry_bed_n1000": ritter,
           "cost_ratio_graflow_over_pyclaw_at_equal_l1": ratios, "provenance": prov,
           "machine_load": {"loadavg_start": load0, "loadavg_end": os.getloadavg(), "elapsed_s":
                            time.time() - t0, "note": "shared machine (other jobs) while measured"}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(clean(out), indent=1))
    os.replace(tmp, args.out)
    png, tmp_png = args.out.with_suffix(".png"), args.out.with_suffix(".tmp.png")
    plot(curves, tmp_png)
    os.replace(tmp_png, png)
    print(f"wrote {args.out} and {png}")


if __name__ == "__main__":
    main()
