"""Wall time of each experiment at the resolution its report uses, for one source tree.

Runs ``graflow experiment NAME`` in a fresh process per case (numba's cache warmed first by
one untimed campaign) with the graflow package of ``--source`` (a checkout, e.g. a git
worktree of an older commit, for a before/after comparison) and records the process wall
time (the whole campaign: runs, 2× resolution check, sensitivity variants, plots, report) and
the solver wall time of the case's own runs (from provenance.json). Merges the figures under
``--label`` into ``workflows/results/experiment_wall_times.json``.

    python workflows/experiment_wall_times.py --label after
    git worktree add /tmp/before 8978d90
    python workflows/experiment_wall_times.py --label before --source /tmp/before
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from graflow.campaign.files import write_json

CASES = ("ceccato-2020", "he-2022-dry", "he-2022-immersed-fine", "he-2022-immersed-coarse",
         "taylor-noonan-2022-dry", "taylor-noonan-2022-saturated", "leonardi-2015-drum",
         "webb-2024")
ROOT = Path(__file__).resolve().parents[1]


def campaign(source: Path, names: list[str], out: Path) -> float:
    env = os.environ | {"PYTHONPATH": str(source)}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "graflow.cli", "experiment", *names, "--out",
                    str(out), "-q"], cwd=source, env=env, check=False,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def commit(source: Path) -> str | None:
    res = subprocess.run(["git", "rev-parse", "HEAD"], cwd=source, capture_output=True,
                         text=True)
    return res.stdout.strip() or None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", required=True)
    parser.add_argument("--source", type=Path, default=ROOT)
    parser.add_argument("--cases", nargs="+", default=list(CASES))
    parser.add_argument("--out", type=Path,
                        default=ROOT / "workflows" / "results" / "experiment_wall_times.json")
    args = parser.parse_args()
    source = args.source.resolve()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        # compile (or load numba's cache for) both solver paths outside the timed campaigns
        campaign(source, ["he-2022-dry", "ceccato-2020"], Path(tmp) / "warm")
        for name in args.cases:
            out = Path(tmp) / name
            wall = campaign(source, [name], out)
            prov = json.loads((out / "provenance.json").read_text())
            runs = prov["runs"][name]
            rows[name] = {"campaign_wall_time_s": wall,
                          "solver_wall_time_s": sum(r["wall_time_s"] for r in runs.values()),
                          "steps": {k: r["steps"] for k, r in runs.items()},
                          "statuses": {k: r["status"] for k, r in runs.items()}}
            print(f"{args.label} {name}: campaign {wall:.1f} s, its runs "
                  f"{rows[name]['solver_wall_time_s']:.1f} s")
    data = json.loads(args.out.read_text()) if args.out.is_file() else {}
    entry = data.get(args.label, {"cases": {}})
    entry["cases"].update(rows)  # a rerun of some cases keeps the others
    data[args.label] = entry | {"source_commit": commit(source), "cpu_count": os.cpu_count()}
    write_json(args.out, data)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
