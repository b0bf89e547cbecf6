"""Benchmark: the first run of graflow with an empty numba cache, then the same run warm.

Runs ``graflow run -q`` of a pure-fluid, a pure-grain and a two-phase scene (the example
scenes ``dam_break_wet``, ``granular_dam_break``, ``saturated_column_dense``) in fresh
processes, each first with an empty ``NUMBA_CACHE_DIR`` (a new temporary directory: numba
compiles every kernel the run calls and writes its cache there; the caches beside the
sources are never read or touched) and then again with that cache filled (warm); and
``graflow experiment taylor-noonan`` with an empty cache (both Taylor-Noonan cases: dry
grains and the saturated flume; ``--experiment-option=--no-resolution-check`` leaves out the
runs at twice the resolution). Each figure is the wall time and
the user + system CPU time of the child process (``resource.getrusage(RUSAGE_CHILDREN)``),
with the load average (``/proc/loadavg``) before and after it: on a shared machine the CPU
time is the figure to compare, the wall time the one a user waits.

Several source trees (``--tree NAME=PATH``, e.g. the code before and after a change) are run
interleaved, ``--rounds`` times scene by scene, so that a noisy machine disturbs them alike.
Writes ``workflows/results/first_run.json``.

``--profile`` adds, for each scene of the first tree, where its compile time goes: one more
cold run in a fresh process (``python first_run.py --profile-one TREE SCENE``) that records
every compilation numba starts and ends (``numba.core.event``, kind ``numba:compile``: the
dispatcher, its argument types, the process CPU time in it), with the CPU time of each
dispatcher's own compile (without the callees compiled while it was typed) and the
signatures each dispatcher compiled (more than one: a specialisation, each a full compile).

    python workflows/first_run.py [--tree old=/path/to/old --tree new=.] [--rounds 2]
                                  [--scenes ...] [--no-experiment] [--profile] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENES = {"pure_fluid": "dam_break_wet.yaml", "pure_grains": "granular_dam_break.yaml",
          "two_phase": "saturated_column_dense.yaml"}


def _load() -> list[float]:
    with open("/proc/loadavg") as fh:
        return [float(v) for v in fh.read().split()[:3]]


def timed(cmd: list[str], env: dict, cwd: str) -> dict:
    """Wall and user + system CPU seconds of one child process (it must succeed)."""
    load0 = _load()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr[-2000:]}")
    user, sys_ = r1.ru_utime - r0.ru_utime, r1.ru_stime - r0.ru_stime
    return {"wall_s": round(wall, 2), "user_s": round(user, 2), "sys_s": round(sys_, 2),
            "cpu_s": round(user + sys_, 2), "load_before": load0, "load_after": _load()}


def _env(tree: Path, cache: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=cache)
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


def run_scene(tree: Path, scene: str) -> dict:
    """Cold (empty cache) then warm run of ``scene`` from ``tree``'s example scenes."""
    cache = tempfile.mkdtemp(prefix="numba_cold_")
    work = tempfile.mkdtemp(prefix="first_run_")
    try:
        cmd = [sys.executable, "-m", "graflow.cli", "run",
               str(tree / "experiments" / "scenes" / scene), "-o", str(Path(work) / "x.nc"),
               "--overwrite", "-q"]
        cold = timed(cmd, _env(tree, cache), work)
        warm = timed(cmd, _env(tree, cache), work)
        return {"cold": cold, "warm": warm}
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)


def run_experiment(tree: Path, name: str, options: list[str]) -> dict:
    """``graflow experiment NAME [OPTIONS]`` with an empty cache."""
    cache = tempfile.mkdtemp(prefix="numba_cold_")
    work = tempfile.mkdtemp(prefix="first_run_")
    try:
        cmd = [sys.executable, "-m", "graflow.cli", "experiment", name, "--out",
               str(Path(work) / "campaign"), "-q", *options]
        return {"cold": timed(cmd, _env(tree, cache), work)}
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)


PROFILE_CHILD = r"""
import json, sys, tempfile, time
from pathlib import Path
from numba.core import event

records = []


class Listener(event.Listener):
    def on_start(self, ev):
        records.append((True, time.process_time(), ev))

    def on_end(self, ev):
        records.append((False, time.process_time(), ev))


event.register("numba:compile", Listener())
from graflow.cli import app  # noqa: E402

c0 = time.process_time()
status = 0
with tempfile.TemporaryDirectory() as work:
    try:
        status = app(["run", sys.argv[1], "-o", str(Path(work) / "x.nc"), "-q"],
                     standalone_mode=False) or 0
    except SystemExit as stop:
        status = stop.code or 0
total = time.process_time() - c0
if status:  # a run that failed compiled less than a run does: no profile of it
    sys.exit(f"graflow run {sys.argv[1]} failed (exit {status})")
stack, rows = [], []
for start, cpu, ev in records:
    if start:
        stack.append([cpu, 0.0])
        continue
    c_start, nested = stack.pop()
    own = cpu - c_start
    disp = ev.data["dispatcher"]
    rows.append({"function": f"{disp.py_func.__module__}.{disp.py_func.__qualname__}",
                 "args": str(ev.data["args"]), "cpu_s": own,
                 "own_cpu_s": own - nested, "depth": len(stack)})
    if stack:
        stack[-1][1] += own
print(json.dumps({"process_cpu_s": total, "compiles": rows}))
"""


def profile(tree: Path, scene: str) -> dict:
    """Per-dispatcher compile CPU time of one cold run of ``scene`` (see the docstring)."""
    cache = tempfile.mkdtemp(prefix="numba_cold_")
    try:
        proc = subprocess.run(
            [sys.executable, "-c", PROFILE_CHILD, str(tree / "experiments" / "scenes" / scene)],
            env=_env(tree, cache), cwd=tempfile.gettempdir(), capture_output=True, text=True,
            check=True)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    data = json.loads(proc.stdout.strip().splitlines()[-1])
    per: dict[str, dict] = {}
    for row in data["compiles"]:
        entry = per.setdefault(row["function"], {"own_cpu_s": 0.0, "signatures": []})
        entry["own_cpu_s"] += row["own_cpu_s"]
        entry["signatures"].append(row["args"])
    top = sorted(per.items(), key=lambda kv: -kv[1]["own_cpu_s"])
    graflow_rows = [r for r in data["compiles"] if r["function"].startswith("graflow.")]
    return {"process_cpu_s": round(data["process_cpu_s"], 2),
            "compile_cpu_s": round(sum(r["own_cpu_s"] for r in data["compiles"]), 2),
            "compiles": len(data["compiles"]),
            "graflow_compiles": len(graflow_rows),
            "graflow_dispatchers": len({r["function"] for r in graflow_rows}),
            "numba_library_compile_cpu_s": round(sum(
                r["own_cpu_s"] for r in data["compiles"]
                if not r["function"].startswith("graflow.")), 2),
            "load_after": _load(),
            "dispatchers": [{"function": k, "own_cpu_s": round(v["own_cpu_s"], 3),
                             "n_signatures": len(v["signatures"]),
                             **({"signatures": v["signatures"]}
                                if len(v["signatures"]) > 1 else {})}
                            for k, v in top]}


def _summary(rows: list[dict]) -> dict:
    out = {}
    for key in ("wall_s", "cpu_s"):
        values = [r[key] for r in rows]
        out[key] = {"min": min(values), "median": statistics.median(values),
                    "max": max(values)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=[],
                        help="NAME=PATH of a graflow source tree (repeatable; default: "
                             "this checkout as 'new')")
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--scenes", nargs="*", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--experiment", default="taylor-noonan",
                        help="campaign run cold once per tree and round")
    parser.add_argument("--experiment-option", action="append", default=[],
                        help="option passed to graflow experiment (repeatable)")
    parser.add_argument("--no-experiment", action="store_true")
    parser.add_argument("--profile", action="store_true",
                        help="also record where each scene's compile time goes (first tree)")
    parser.add_argument("--out", type=Path, default=HERE / "results" / "first_run.json")
    args = parser.parse_args()
    trees = dict(t.split("=", 1) for t in args.tree) or {"new": str(HERE.parent)}
    trees = {k: Path(v).resolve() for k, v in trees.items()}
    runs: list[dict] = []
    for r in range(args.rounds):
        for scene in args.scenes:
            for name, tree in trees.items():
                res = run_scene(tree, SCENES[scene])
                runs.append({"tree": name, "round": r, "case": scene, **res})
                print(f"round {r} {name} {scene}: cold {res['cold']['wall_s']:.1f} s wall "
                      f"{res['cold']['cpu_s']:.1f} s CPU, warm {res['warm']['wall_s']:.1f} s "
                      f"wall {res['warm']['cpu_s']:.1f} s CPU (load "
                      f"{res['cold']['load_before'][0]:.2f})", flush=True)
        if not args.no_experiment:
            for name, tree in trees.items():
                res = run_experiment(tree, args.experiment, args.experiment_option)
                case = " ".join(["experiment", args.experiment, *args.experiment_option])
                runs.append({"tree": name, "round": r, "case": case, **res})
                print(f"round {r} {name} experiment {args.experiment}: cold "
                      f"{res['cold']['wall_s']:.1f} s wall {res['cold']['cpu_s']:.1f} s CPU "
                      f"(load {res['cold']['load_before'][0]:.2f})", flush=True)
    summary = {}
    for name in trees:
        for case in dict.fromkeys(x["case"] for x in runs):
            rows = [x for x in runs if x["tree"] == name and x["case"] == case]
            summary.setdefault(name, {})[case] = {
                phase: _summary([x[phase] for x in rows]) for phase in ("cold", "warm")
                if phase in rows[0]}
    out = {"description": __doc__.splitlines()[0],
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
           "trees": {k: str(v) for k, v in trees.items()}, "rounds": args.rounds,
           "scenes": {k: SCENES[k] for k in args.scenes},
           "platform": platform.platform(), "cpus": os.cpu_count(),
           "python": sys.version.split()[0], "summary": summary, "runs": runs,
           "profiles": {}}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    profiles = out["profiles"]
    if args.profile:
        name, tree = next(iter(trees.items()))
        for scene in args.scenes:
            profiles[scene] = {"tree": name, **profile(tree, SCENES[scene])}
            p = profiles[scene]
            print(f"profile {name} {scene}: {p['compile_cpu_s']:.1f} s CPU compiling of "
                  f"{p['process_cpu_s']:.1f} s, {p['graflow_compiles']} compiles of "
                  f"{p['graflow_dispatchers']} graflow dispatchers", flush=True)
    if profiles:
        args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
