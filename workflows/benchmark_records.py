"""Benchmark: the kernels with typed records at their boundary against the code before them.

Runs ``workflows/benchmark_paths.py`` on two source trees (``--old``, ``--new``: each a
checkout of graflow, run with PYTHONPATH set to it) interleaved, ``--rounds`` times
old-new-old-new…, so that a shared, noisy machine disturbs both alike; then the cold-cache
compile time (an empty ``NUMBA_CACHE_DIR``, wall and user seconds of ``graflow run -q``) of
the two scenes of one medium and two phases, also interleaved. Writes
``workflows/results/benchmark_records.json``: per path and size the best, median and spread
(min … max over rounds of each round's best of ``--repeat``) of cell-updates/s of both trees,
and every compile time.

    python workflows/benchmark_records.py --old /tmp/rec_old --new . [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
CASES = ["pure_fluid", "pure_fluid_frictionless", "pure_grains_coulomb", "pure_grains_mu_i",
         "two_phase_saturated"]
SCENES = ["dam_break_wet.yaml", "saturated_column_dense.yaml"]


def _env(tree: Path, **extra) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), **extra)
    return env


def bench(tree: Path, out: Path, sizes, repeat: int, cases) -> list[dict]:
    cmd = [sys.executable, str(tree / "workflows" / "benchmark_paths.py"), "--sizes",
           *map(str, sizes), "--cases", *cases, "--no-forced", "--repeat", str(repeat),
           "--out", str(out)]
    subprocess.run(cmd, env=_env(tree), cwd=tempfile.gettempdir(), check=True,
                   stdout=subprocess.DEVNULL)
    return json.loads(out.read_text())["results"]


def compile_time(tree: Path, scene: str) -> dict:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as work:
        t0 = time.perf_counter()
        r0 = os.times()
        subprocess.run([sys.executable, "-m", "graflow.cli", "run",
                        str(tree / "experiments" / "scenes" / scene), "-o",
                        str(Path(work) / "x.nc"), "--overwrite", "-q"],
                       env=_env(tree, NUMBA_CACHE_DIR=cache), cwd=work, check=True)
        r1 = os.times()
        return {"wall_s": time.perf_counter() - t0,
                "user_s": r1.children_user - r0.children_user}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", type=Path, required=True)
    parser.add_argument("--new", type=Path, default=HERE.parent)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10000, 100000])
    parser.add_argument("--compile-rounds", type=int, default=2)
    parser.add_argument("--out", type=Path, default=HERE / "results" / "benchmark_records.json")
    parser.add_argument("--skip-bench", action="store_true")
    parser.add_argument("--cases", nargs="+", default=CASES)
    parser.add_argument("--scenes", nargs="+", default=SCENES)
    args = parser.parse_args()
    trees = {"old": args.old.resolve(), "new": args.new.resolve()}
    runs: dict[str, list[list[dict]]] = {"old": [], "new": []}
    scratch = Path(tempfile.mkdtemp(prefix="bench_records_"))
    if not args.skip_bench:
        for r in range(args.rounds):
            for name, tree in trees.items():
                rows = bench(tree, scratch / f"{name}_{r}.json", args.sizes, args.repeat,
                             args.cases)
                runs[name].append(rows)
                print(f"round {r} {name}: " + ", ".join(
                    f"{x['case']}@{x['cells']}={x['cell_updates_per_s'] / 1e6:.1f}M"
                    for x in rows), flush=True)
    table = []
    for case in args.cases:
        for n in args.sizes:
            row = {"case": case, "cells": n}
            for name in trees:
                v = [x["cell_updates_per_s"] for rows in runs[name] for x in rows
                     if x["case"] == case and x["cells"] == n]
                if v:
                    row[name] = {"best_M": max(v) / 1e6, "median_M": statistics.median(v) / 1e6,
                                 "min_M": min(v) / 1e6, "max_M": max(v) / 1e6,
                                 "rounds": [x / 1e6 for x in v]}
            if "old" in row and "new" in row:
                row["new_over_old_median"] = row["new"]["median_M"] / row["old"]["median_M"]
                row["new_over_old_best"] = row["new"]["best_M"] / row["old"]["best_M"]
            table.append(row)
    compiles = []
    for r in range(args.compile_rounds):
        for scene in args.scenes:
            for name, tree in trees.items():
                c = compile_time(tree, scene)
                compiles.append({"tree": name, "scene": scene, "round": r, **c})
                print(f"compile {name} {scene}: {c['wall_s']:.1f} s wall, {c['user_s']:.1f} s "
                      "user", flush=True)
    with open("/proc/loadavg") as fh:
        load = fh.read().split()[:3]
    out = {"description": __doc__.splitlines()[0], "date": time.strftime("%Y-%m-%d %H:%M UTC",
                                                                          time.gmtime()),
           "trees": {k: str(v) for k, v in trees.items()}, "rounds": args.rounds,
           "repeat": args.repeat, "platform": platform.platform(), "cpus": os.cpu_count(),
           "python": sys.version.split()[0], "load_average_at_end": load,
           "throughput": table, "compile": compiles}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
