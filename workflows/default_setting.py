"""Which fixed numerics setting reaches the default's accuracy soonest, over several
`graflow tradeoff` studies (issue 17 item 1: the default is the setting with the lowest time
to a given error on the verification problems and the cases).

For every study (a directory written by ``graflow tradeoff``): the targets are the errors
(``--metric``, default profile_rms) of the baseline setting ``DEFAULT`` at each grid of the
study (Cr 0.4, θ 1.3, the path's integrator: SSP-RK2 for one medium, SSP-RK3 for two phases;
central-upwind flux): the default of both paths when the two result files below were made.
Since then ``'auto'`` is Cr 0.5, θ 2 on the single-medium paths (the setting these studies
ranked first there; graflow.schemas.numerics.AUTO_SCHEME) and still Cr 0.4, θ 1.3 on the
two-phase path; ``DEFAULT`` stays the old setting so that the files can be reproduced. For every candidate setting (Courant number, θ, integrator,
flux) and target, the cost is the smallest wall time of the candidate's runs, over the
study's grids, whose error meets the target, divided by the default's wall time at that grid
(infinite where none meets it). A candidate's score is the geometric mean of its finite
ratios over the studies of one path, with the number of targets it misses; the default's own
score is below 1 where a coarser grid of it already meets a finer grid's error.

    python workflows/default_setting.py --study stoker=DIR --study he-2022-dry=DIR ...
        [--two-phase NAME ...] [--metric profile_rms] [--out FILE]

The studies of workflows/results/default_setting.json (2026-12-21, commit 35535cb):

    graflow tradeoff experiments/scenes/dam_break_wet.yaml -o T/stoker \\
        --flux central_upwind,low_dissipation_central_upwind --courant 0.2,0.4,0.5,0.8
    graflow tradeoff he-2022-dry -o T/hed (the same --flux and --courant)
    graflow tradeoff taylor-noonan-2022-dry -o T/tnd (the same)
    graflow tradeoff he-2022-immersed-fine --target-error 1e-3 -o T/hef
    graflow tradeoff taylor-noonan-2022-saturated --run saturated --target-error 5e-3 -o T/tns

The studies of workflows/results/default_setting_fine.json (2026-12-24, at c220b03; finer
targets, ranked with ``--courant 0.2,0.4,0.5,0.8``): the first three above with ``--cells
400,800,1600``, ``--cells 600,1200,2400`` and ``--cells 1650,3300,6600``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

# the baseline: the default of both paths at 35535cb and c220b03 (see the module docstring)
DEFAULT = {"courant": 0.4, "limiter_theta": 1.3, "flux": "central_upwind"}
AUTO = {False: "ssp_rk2", True: "ssp_rk3"}  # numerics.time_integrator 'auto', by path


def _setting(run: dict) -> tuple:
    return (run["courant"], run["limiter_theta"], run["time_integrator"], run["flux"])


def ratios(study: Path, two_phase: bool, metric: str, courants: set[float]) -> dict:
    """{setting: [cost ratio per target]} of one study (see the module docstring)."""
    data = json.loads((study / "tradeoff.json").read_text())
    runs = [r for r in data["runs"] if r["run_status"] == 1 and r["courant"] in courants]
    key = f"error_{metric}"
    default = (DEFAULT["courant"], DEFAULT["limiter_theta"], AUTO[two_phase], DEFAULT["flux"])
    base = sorted((r for r in runs if _setting(r) == default), key=lambda r: r["cells"])
    out: dict[tuple, list[float]] = {}
    for setting in {_setting(r) for r in runs}:
        own = [r for r in runs if _setting(r) == setting]
        row = []
        for target in base:
            met = [r["wall_time"] for r in own if r[key] <= target[key]]
            row.append(min(met) / target["wall_time"] if met else math.inf)
        out[setting] = row
    return out


def score(per_study: list[dict]) -> list[dict]:
    common = set.intersection(*(set(s) for s in per_study))
    rows = []
    for setting in common:
        values = [x for s in per_study for x in s[setting]]
        finite = [x for x in values if math.isfinite(x)]
        rows.append({"courant": setting[0], "limiter_theta": setting[1],
                     "time_integrator": setting[2], "flux": setting[3],
                     "missed": len(values) - len(finite),
                     "geometric_mean_time_ratio": (math.exp(sum(map(math.log, finite))
                                                            / len(finite))
                                                   if finite else math.inf),
                     "ratios": values})
    rows.sort(key=lambda r: (r["missed"], r["geometric_mean_time_ratio"]))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", action="append", required=True, metavar="NAME=DIR")
    parser.add_argument("--two-phase", nargs="*", default=["he-2022-immersed-fine",
                                                           "taylor-noonan-2022-saturated"])
    parser.add_argument("--metric", default="profile_rms")
    parser.add_argument("--courant", default="0.2,0.4,0.8",
                        help="Courant numbers every study ran (the common grid)")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).parent / "results" / "default_setting.json")
    args = parser.parse_args()
    courants = {float(c) for c in args.courant.split(",")}
    studies = dict(s.split("=", 1) for s in args.study)
    result = {"metric": args.metric, "courants": sorted(courants), "studies": studies,
              "default": DEFAULT | {"time_integrator": "auto (ssp_rk2 / ssp_rk3)"}, "paths": {}}
    for path, two_phase in (("single_medium", False), ("two_phase", True)):
        names = [n for n in studies if (n in args.two_phase) == two_phase]
        if not names:
            continue
        per = [ratios(Path(studies[n]), two_phase, args.metric, courants) for n in names]
        rows = score(per)
        result["paths"][path] = {"studies": names, "ranking": rows}
        print(f"{path} ({', '.join(names)}): missed targets, geometric-mean time ratio")
        for r in rows[:8]:
            print(f"  {r['missed']:2d}  {r['geometric_mean_time_ratio']:.3f}  Cr {r['courant']}"
                  f" θ {r['limiter_theta']} {r['time_integrator']} {r['flux']}")
        default = next(r for r in rows if (r["courant"], r["limiter_theta"], r["flux"],
                                           r["time_integrator"])
                       == (DEFAULT["courant"], DEFAULT["limiter_theta"], DEFAULT["flux"],
                           AUTO[two_phase]))
        print(f"  default: rank {rows.index(default) + 1} of {len(rows)}, "
              f"{default['geometric_mean_time_ratio']:.3f}")
    args.out.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
