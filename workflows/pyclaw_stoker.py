"""Work–precision benchmark: graflow's pure-fluid path against PyClaw on Stoker's dam break.

Problem: shallow water on x in [-1, 1] m, h = 1 m for x < 0 and 0.1 m for x >= 0, at rest,
outflow boundaries, g = 9.81 m s-2, frictionless, t_end = 0.15 s. Error metric (both codes,
one function): L1(h) = mean over cells of |h - <h_exact>| at t_end, in m, with <h_exact> the
exact Stoker solution's average over each cell (tests/verification/exact.py, constants solved
to machine precision; each cell split at the fan's head and tail and at the shock, each piece,
constant or quadratic in x, integrated by 3-point Gauss: exact to round-off). The cell-centre
sample of earlier versions is kept as ``l1_centres_m``: it compares a cell average with a point
value, which differs from the cell's exact average by up to the jump in the cell holding the
shock and by O(dx²) in the fan. NB: L1 is half the integral
∫|h - h_exact| dx over the 2 m domain that tests/verification/test_dam_breaks.py uses.

Cost: wall time of the solve only, best of ``--repeat`` clean runs: a run during which other
processes used more than 5 % of a core (/proc/stat busy time minus the benchmark's own and
the PyClaw worker's process time) is dropped and another round is made, at most
``--max-rounds``; each row records how many runs were clean. After an untimed warm-up (numba
compilation, module loading): graflow ``RunResult.wall_time`` (the whole ``run()``, outputs at
0 and t_end only), PyClaw ``Controller.run()`` without output (building the grid, state and
solver objects excluded; its internal solver setup on the first step included). The repeats
are interleaved (each size: repeat × every code/setting) so that load drifts on a shared
machine hit all curves alike; process CPU time is recorded too. PyClaw: ``ClawSolver1D``
(classic wave propagation, 2nd order, Fortran kernel), ``shallow_roe_with_efix_1D``, MC and
minmod wave limiters (PyClaw's default is minmod), cfl_desired 0.9 and cfl_max 1.0 (its
defaults). graflow: central-upwind or low-dissipation central-upwind (``numerics.flux``) /
generalised minmod θ / SSP-RK2 with the settings of ``GRAFLOW`` (only ``numerics.courant``,
``limiter_theta`` and ``flux`` vary).
Cost at equal accuracy: log(wall) is interpolated linearly in log(L1) along each curve and
wall_graflow / wall_pyclaw is given at PyClaw's L1 values that both curves cover (and 6.1e-5,
1e-4 and 1e-5, the issue's two targets).
Ritter's dry-bed dam break (h = 0 for x >= 0) is run once per code/setting at N = 1000.
Start-up apart from the solves (``startup``): graflow's first run in a fresh process with an
empty numba cache (compilation) and with the cache written, and PyClaw's worker start (import
and first run).

PyClaw lives in its own virtualenv, /work/pyclaw-venv (``python -m venv``; ``pip install numpy
meson-python meson ninja``; ``PATH=/work/pyclaw-venv/bin:$PATH pip install
--no-build-isolation clawpack``, which builds the Fortran with gfortran); it runs here as a
``--worker`` subprocess in a temporary directory (PyClaw writes pyclaw.log to its cwd).

    python workflows/pyclaw_stoker.py [--sizes 250 500 ... 20000] [--repeat 3] [--max-rounds 12]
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
from cpu_monitor import busy_s, clean as clean_run

ROOT = Path(__file__).resolve().parents[1]
T_END, G, TARGET_L1 = 0.15, 9.81, 6.1e-5
SIZES = (250, 500, 1000, 2000, 4000, 7000, 10000, 20000)
# label -> (courant, limiter_theta, flux); "plain" is the Cr 0.5, θ 1.3 scheme. Cr 0.499
# sits just below the 1/2 above which a second stage faster than the first redoes the step;
# θ = 2 is the cheapest on Stoker but loses the dry front (Ritter runs), θ = 1.5 keeps it.
# "ldcu": numerics.flux = low_dissipation_central_upwind (Kurganov & Lin 2007).
CU, LDCU = "central_upwind", "low_dissipation_central_upwind"
# graflow_cr0.5_th2.0 is the single-medium default since numerics.courant / limiter_theta became
# 'auto' (2026-12-24); graflow_default_cr0.4_th1.3 keeps the name of the default before it, as
# the commands and results of 2026-12-21 and 2026-12-24 (docs/numerics.md) use it
GRAFLOW = {"graflow_default_cr0.4_th1.3": (0.4, 1.3, CU),
           "graflow_plain_cr0.5_th1.3": (0.5, 1.3, CU),
           "graflow_cr0.5_th2.0": (0.5, 2.0, CU), "graflow_cr0.499_th2.0": (0.499, 2.0, CU),
           "graflow_cr0.499_th1.5": (0.499, 1.5, CU), "graflow_cr0.7_th2.0": (0.7, 2.0, CU),
           "graflow_ldcu_cr0.4_th1.3": (0.4, 1.3, LDCU),
           "graflow_ldcu_cr0.5_th1.3": (0.5, 1.3, LDCU),
           "graflow_ldcu_cr0.499_th1.5": (0.499, 1.5, LDCU),
           "graflow_ldcu_cr0.499_th2.0": (0.499, 2.0, LDCU),
           "graflow_ldcu_cr0.7_th2.0": (0.7, 2.0, LDCU)}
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
                "worker_cpu": cpu,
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


def run_graflow(n: int, hr: float, courant: float, theta: float,
                flux: str = "central_upwind") -> dict:
    from graflow.schemas import parse_scene
    from graflow.solver import run

    thickness = {"background": hr, "shapes": [{"kind": "box", "start": -1.0, "end": 0.0,
                                               "value": 1.0 - hr}]}
    scene = parse_scene({
        "domain": {"origin": -1.0, "length": 2.0, "cells": n, "left": "outflow",
                   "right": "outflow"},
        "fluid": {"manning_n": 0.0}, "bed": {"kind": "constant", "inclination": 0.0},
        "initial": {"fluid_layer": {"thickness": thickness, "velocity": {"background": 0.0}}},
        "numerics": {"end_time": T_END, "courant": courant, "limiter_theta": theta, "gravity": G,
                     "flux": flux}})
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


def breakpoints(hr: float) -> list[float]:
    """Where the exact solution at T_END changes form: the head and tail of the rarefaction
    fan and the shock (Stoker) or the dry front (Ritter). Between them h is constant or
    quadratic in x."""
    sys.path.insert(0, str(ROOT))
    from tests.verification.exact import stoker_state

    c0 = np.sqrt(G * 1.0)
    if hr == 0.0:
        return [-c0 * T_END, 2.0 * c0 * T_END]
    hm, um, shock = stoker_state(1.0, hr, G)
    return [-c0 * T_END, (um - np.sqrt(G * hm)) * T_END, shock * T_END]


# 3-point Gauss-Legendre on [0, 1]: exact for polynomials of degree 5
_GL_X = 0.5 + 0.5 * np.array([-np.sqrt(0.6), 0.0, np.sqrt(0.6)])
_GL_W = np.array([5.0, 8.0, 5.0]) / 18.0


def exact_cell_averages(centres, hr: float) -> np.ndarray:
    """The exact solution's mean over each cell (uniform cells around ``centres``), exact to
    round-off: each cell is split at the breakpoints it contains and each piece (constant
    or quadratic in x) integrated by 3-point Gauss-Legendre."""
    x = np.asarray(centres, dtype=float)
    dx = (x[-1] - x[0]) / (len(x) - 1)
    lo, hi = x - 0.5 * dx, x + 0.5 * dx
    out = (exact_h(lo[:, None] + dx * _GL_X, hr) * _GL_W).sum(axis=1)
    for b in breakpoints(hr):
        for j in np.nonzero((lo < b) & (b < hi))[0]:
            cuts = sorted({lo[j], hi[j], *(c for c in breakpoints(hr) if lo[j] < c < hi[j])})
            total = 0.0
            for a, c in zip(cuts[:-1], cuts[1:]):
                total += (c - a) * float((exact_h(a + (c - a) * _GL_X, hr) * _GL_W).sum())
            out[j] = total / dx
    return out


def finish(row: dict, hr: float, stages: int) -> dict:
    """L1(h) (the same function for both codes) and per-cell costs; drops the arrays."""
    h = np.asarray(row.pop("h"), dtype=float)
    x = row.pop("x")
    # the metric the issue asks for: against the exact cell averages; the cell-centre
    # sample too (the metric of earlier versions of this benchmark)
    row["l1_m"] = float(np.mean(np.abs(h - exact_cell_averages(x, hr))))
    row["l1_centres_m"] = float(np.mean(np.abs(h - exact_h(x, hr))))
    row["nan_cells"] = int(np.count_nonzero(~np.isfinite(h)))
    steps = max(row["steps"], 1)
    row["ns_per_cell_step"] = row["wall"] / (steps * row["cells"]) * 1e9
    row["cell_stage_updates_per_s"] = stages * steps * row["cells"] / row["wall"]
    return row


def timed(job, n: int) -> dict:
    """One run of ``job(n)`` with the CPU time other processes used meanwhile: the machine's
    busy time minus this process's and the PyClaw worker's own (the row's ``cpu``)."""
    b0, c0 = busy_s(), time.process_time()
    row = job(n)
    own = time.process_time() - c0
    if "worker_cpu" in row:  # the PyClaw worker's process time, measured inside it
        own += row.pop("worker_cpu")
    row["foreign_cpu_s"] = max(0.0, busy_s() - b0 - own)
    return row


def is_clean(row: dict) -> bool:
    """Other processes used less than 5 % of a core during the run (+ 2 jiffies of
    /proc/stat resolution)."""
    return clean_run(row["foreign_cpu_s"], row["wall"])


def measure(pyclaw: PyClaw, hr: float, sizes, repeat: int, max_rounds: int) -> dict:
    """Best (by wall time) of ``repeat`` clean runs per code/setting and size, the rounds
    interleaved over the codes; a run during which other processes used the CPU is dropped
    and another round is made, up to ``max_rounds``; where fewer than ``repeat`` clean runs
    were had, the best clean one counts (``clean_runs`` says how many) or, with none, the
    best of all (``contaminated`` true)."""
    jobs = {k: (lambda n, lim=lim: pyclaw.run(n, hr, lim), 1) for k, lim in PYCLAW.items()}
    jobs.update({k: (lambda n, s=s: run_graflow(n, hr, *s), 2) for k, s in GRAFLOW.items()})
    curves = {k: [] for k in jobs}
    for n in sizes:
        runs = {k: [] for k in jobs}
        for _ in range(max_rounds):
            todo = [k for k in jobs if sum(map(is_clean, runs[k])) < repeat]
            if not todo:
                break
            for k in todo:
                runs[k].append(timed(jobs[k][0], n))
        for k, rs in runs.items():
            good = [r for r in rs if is_clean(r)]
            pool = good or rs
            best = dict(min(pool, key=lambda r: r["wall"]), walls=[r["wall"] for r in rs],
                        foreign_cpu=[r["foreign_cpu_s"] for r in rs], clean_runs=len(good),
                        contaminated=not good, cpu=min(r["cpu"] for r in pool))
            curves[k].append(r := finish(best, hr, jobs[k][1]))
            print(f"hr={hr} {k:28s} N={n:6d} L1={r['l1_m']:.3e} m wall={r['wall']:.4f} s "
                  f"clean {len(good)}/{len(rs)} steps={r['steps']:6d} "
                  f"{r['ns_per_cell_step']:5.1f} ns/cell-step NaN={r['nan_cells']} "
                  f"status={r.get('status', 'n/a')} error={r['error']}", flush=True)
    return curves


def startup_times(pyclaw_python: str) -> dict:
    """First-run costs apart from the solves: graflow's numba compilation (a fresh process
    with an empty numba cache, then one that loads the cache) and PyClaw's import and first
    run (a fresh worker), each the wall time of a 100-cell Stoker run in a new process."""
    code = ("import sys, time; sys.path.insert(0, sys.argv[1]); t0 = time.perf_counter(); "
            "import pyclaw_stoker as p; p.run_graflow(100, 0.1, 0.4, 1.3); "
            "print(time.perf_counter() - t0)")
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("graflow_cold_cache_s", "graflow_warm_cache_s"):
            t0 = time.perf_counter()
            res = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent)],
                                 env=env, capture_output=True, text=True)
            out[label] = time.perf_counter() - t0 if res.returncode == 0 else None
            out[label.replace("_s", "_in_process_s")] = (
                float(res.stdout.split()[-1]) if res.returncode == 0 else None)
    t0 = time.perf_counter()
    worker = PyClaw(pyclaw_python)
    worker.run(100, 0.1, "MC")
    out["pyclaw_worker_start_and_first_run_s"] = time.perf_counter() - t0
    worker.close()
    return out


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
        style = "s--" if pc else ("^-." if "ldcu" in label else "o-")
        ax.loglog([r["wall"] for r in rows], [r["l1_m"] for r in rows], style,
                  label=label, lw=2.2 if pc else 1.2, ms=4)
    ax.axhline(TARGET_L1, color="grey", ls=":", lw=1, label=f"L1 = {TARGET_L1:g} m")
    cells = [r["cells"] for rows in curves.values() for r in rows]
    ax.set(xlabel="wall time of the solve, best of repeats [s]",
           ylabel="L1(h) = mean |h − h_exact| at t = 0.15 s [m]",
           title=f"Stoker dam break (1 m | 0.1 m), N = {min(cells)}…{max(cells)} cells")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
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
    parser.add_argument("--repeat", type=int, default=3,
                        help="clean runs per code, setting and size (best counts)")
    parser.add_argument("--max-rounds", type=int, default=12,
                        help="rounds of runs at most per size, to get --repeat clean ones")
    parser.add_argument("--pyclaw-python", default=os.environ.get(
        "PYCLAW_PYTHON", "/work/pyclaw-venv/bin/python"))
    parser.add_argument("--out", type=Path,
                        default=ROOT / "workflows" / "results" / "pyclaw_stoker.json")
    parser.add_argument("--graflow-settings", nargs="+", choices=list(GRAFLOW),
                        help="time only these graflow settings (default: all)")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return pyclaw_worker()
    for name in set(GRAFLOW) - set(args.graflow_settings or GRAFLOW):
        del GRAFLOW[name]
    prov, load0, t0 = provenance(), os.getloadavg(), time.time()
    for cr, th, flux in GRAFLOW.values():
        run_graflow(100, 0.1, cr, th, flux)  # numba compilation
    pyclaw = PyClaw(args.pyclaw_python)
    curves = measure(pyclaw, 0.1, args.sizes, args.repeat, args.max_rounds)
    ritter = {k: rows[0] for k, rows in measure(pyclaw, 0.0, [1000], 1, 3).items()}
    pyclaw.close()
    startup = startup_times(args.pyclaw_python)
    print("start-up:", {k: round(v, 2) for k, v in startup.items() if v is not None})
    levels = {ref: sorted({TARGET_L1, 1e-4, 1e-5, *(r["l1_m"] for r in curves[ref])})
              for ref in PYCLAW}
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
           "metric": "L1(h) = mean over cells of |h - <h_exact>| at t_end, m, against the exact "
                     "cell averages (exact_cell_averages: each cell split at the fan and shock, "
                     "3-point Gauss on each piece); l1_centres_m: against the exact solution at "
                     "the cell centres",
           "timing": f"best of {args.repeat} clean interleaved runs after a warm-up (a run is "
                     "clean when other processes used < 5 % of a core meanwhile, /proc/stat; "
                     f"at most {args.max_rounds} rounds); solve only (graflow RunResult."
                     "wall_time, PyClaw Controller.run()); cpu = process time",
           "startup": startup,
           "settings": {"pyclaw": {k: "ClawSolver1D classic, order 2, Fortran kernel, shallow_roe_"
                                      f"with_efix_1D, limiter {v}, cfl_desired 0.9, cfl_max 1.0"
                                   for k, v in PYCLAW.items()},
                        "graflow": {k: {"courant": c, "limiter_theta": t, "flux": f,
                                        "integrator": "ssp_rk2"}
                                    for k, (c, t, f) in GRAFLOW.items()}},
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
