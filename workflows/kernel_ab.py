"""Benchmark: the single-medium kernel alone, two (or more) source trees interleaved.

Times ``solver._LayerStepper.advance`` (the numba kernel, no scene binding, no output
encoding; ``two_phase.TwoPhaseStepper.advance`` for a ``two_phase_*`` case) of a benchmark case of ``workflows/benchmark_paths.py`` for ``--steps`` steps,
best of ``--repeat`` from the same start, as thread CPU time per cell-update, each
measurement in a fresh process with ``PYTHONPATH`` set to its tree (numba caches beside
each tree's sources; run once first to fill them), the trees alternating ``--rounds``
times so that a shared machine disturbs them alike. Prints each measurement and, per size,
min / median / max of every tree and the median of the paired ratios to the first tree;
``--out`` writes them as JSON. The spread between fresh processes of the same code is
10–25 % on the 2-core development machine: compare the ranges, not single figures.

    python workflows/kernel_ab.py --tree old=/path/to/old --tree new=. \\
        [--case pure_fluid_frictionless] [--sizes 1000 10000 100000] [--rounds 6]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

PROBE = """
import json, sys, time
sys.path.insert(0, sys.argv[5])
import benchmark_paths as bp
import graflow.solver as S
from graflow.grid import Grid1D
case, n, steps, reps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
scene = bp.scene_for(case, n, 10.0)
if case.startswith("two_phase"):
    from graflow.two_phase import TwoPhaseStepper
    st = TwoPhaseStepper(scene)
else:
    st = S._LayerStepper(scene, S.select_path(scene), Grid1D.from_scene(scene))
st.advance(0.0, 10.0, 5)
s0 = st.state().copy()
best = float("inf")
for _ in range(reps):
    st.load(s0)
    t0 = time.thread_time()
    t, k, code = st.advance(0.0, 10.0, steps)
    best = min(best, (time.thread_time() - t0) / (k * st.stages * n) * 1e9)
import graflow
print(json.dumps({"ns_per_cell_update": best, "load": open("/proc/loadavg").read().split()[0],
                  "graflow": graflow.__file__}))
"""


def measure(tree: Path, case: str, n: int, steps: int, repeat: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    # cwd=tree: ``python -c`` puts the working directory before PYTHONPATH on sys.path, so
    # run from another checkout it would import that checkout's graflow for every tree
    out = subprocess.run([sys.executable, "-c", PROBE, case, str(n), str(steps), str(repeat),
                          str(tree / "workflows")], env=env, cwd=tree, capture_output=True,
                         text=True, check=True)
    m = json.loads(out.stdout.strip().splitlines()[-1])
    if not Path(m["graflow"]).resolve().is_relative_to(tree):
        raise SystemExit(f"measured {m['graflow']}, not the tree {tree}")
    return m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", required=True, metavar="NAME=PATH")
    parser.add_argument("--case", default="pure_fluid_frictionless")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    parser.add_argument("--cell-steps", type=float, default=3e6,
                        help="cells × steps per measurement (steps = this / cells)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    trees = [(t.split("=", 1)[0], Path(t.split("=", 1)[1]).resolve()) for t in args.tree]
    rows: dict = {}
    for n in args.sizes:
        steps = max(int(args.cell_steps / n), 10)
        for r in range(args.rounds):
            for name, tree in trees:
                m = measure(tree, args.case, n, steps, args.repeat)
                rows.setdefault(str(n), {}).setdefault(name, []).append(m)
                print(f"N = {n} round {r} {name}: {m['ns_per_cell_update']:.2f} ns per "
                      f"cell-update (load {m['load']})", flush=True)
    summary = {}
    first = trees[0][0]
    for n, by_tree in rows.items():
        summary[n] = {}
        for name, ms in by_tree.items():
            v = [m["ns_per_cell_update"] for m in ms]
            ratio = statistics.median(b / a for a, b in zip(
                [m["ns_per_cell_update"] for m in by_tree[first]], v))
            summary[n][name] = {"min": min(v), "median": statistics.median(v), "max": max(v),
                                "paired_ratio_to_" + first: ratio}
            print(f"N = {n} {name}: min {min(v):.2f} median {statistics.median(v):.2f} "
                  f"max {max(v):.2f} ns; paired ratio to {first} {ratio:.3f}")
    if args.out:
        args.out.write_text(json.dumps({"case": args.case, "trees": {k: str(v) for k, v in
                                                                     trees},
                                        "rows": rows, "summary": summary}, indent=1))


if __name__ == "__main__":
    main()
