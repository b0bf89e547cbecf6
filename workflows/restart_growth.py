"""Does a two-phase run amplify a difference of its state? (issue 11)

Runs a case's two-phase scene to ``--time`` at two Courant numbers (``--courant``, ``--other``),
turns each end state into the initial tables of the same scene (:func:`state_tables`) and
runs both on, at one Courant number (``--courant``), for ``--span`` seconds. With no Δt
difference left to drive it, the distance between the two continuations (Σ|h − h'| of the
grain-equivalent profile [m], at 7 output times) shows what the flow and the scheme do to a
difference: it decays where the answer depends smoothly on Δt, it grows where runs at nearby
Courant numbers scatter (docs/two-phase.md Section 6, "Taylor-Noonan's error floor is a
sensitivity floor": 17 times over 0.6 s from t = 1.4 s). ``--set KEY=JSON`` changes a
scene setting for the continuations only (e.g. ``numerics.limiter_theta=1.0``), so that
settings are compared from the same two states.

    python workflows/restart_growth.py [--case taylor-noonan-2022-saturated] [--time 1.4]
        [--span 0.6] [--courant 0.0125] [--other 0.011875] [--set KEY=JSON ...] [--out FILE]
"""

from __future__ import annotations

import argparse
import copy
import json
from pathlib import Path

import numpy as np

from graflow.campaign.files import write_json
from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.sweep.spec import _set_path  # the sweeps' dotted-path setter, with its errors
from graflow.tradeoff.convergence import phase_profiles

from dt_convergence import case_scenes, with_numerics

ROOT = Path(__file__).resolve().parents[1]
#: φ^s written into the table where a cell holds no mixture (its thickness is 0 there)
ABSENT_PHI = 0.6


def state_tables(result, k: int = -1) -> dict:
    """The ``initial`` mapping of a scene that starts from output ``k`` of ``result``: every
    layer's thickness and velocity as a table at the cell centres (missing values of absent
    layers as 0, an absent mixture's φ^s as :data:`ABSENT_PHI`). The state is the output's:
    in a layer thinner than h_min that is the desingularised velocity the output writes, so
    such films restart with a slightly different momentum (the thicker layers exactly)."""
    x = [float(v) for v in np.asarray(result.x)]

    def field(name):
        return [float(v) for v in np.nan_to_num(np.asarray(result.fields[name][k], float))]

    def table(values):
        return {"table": {"x": x, "values": values}}

    phi = [v if v > 0.0 else ABSENT_PHI for v in field("mixture_layer_solid_volume_fraction")]
    return {
        "grain_layer": {"thickness": table(field("grain_layer_thickness")),
                        "velocity": table(field("grain_layer_velocity"))},
        "fluid_layer": {"thickness": table(field("fluid_layer_thickness")),
                        "velocity": table(field("fluid_layer_velocity"))},
        "mixture_layer": {"thickness": table(field("mixture_layer_thickness")),
                          "solid_volume_fraction": table(phi),
                          "grain_velocity": table(field("mixture_layer_grain_velocity")),
                          "fluid_velocity": table(field("mixture_layer_fluid_velocity"))},
    }


def growth(data: dict, time: float, span: float, courant: float, other: float,
           overrides: dict | None = None) -> dict:
    """Run the scene mapping ``data`` to ``time`` at ``courant`` and at ``other``, continue
    both from their end states at ``courant`` for ``span`` with ``overrides`` (setting →
    value) applied, and return the distance of the continuations at each output time and
    its growth (last / first)."""
    states = []
    for c in (courant, other):
        first = copy.deepcopy(data)
        first["numerics"].update(end_time=time, output_interval=time)
        states.append(state_tables(run(parse_scene(with_numerics(first, c)))))
    runs = []
    for initial in states:
        cont = copy.deepcopy(data)
        cont["initial"] = initial
        cont.pop("gauges", None)
        cont["numerics"].update(end_time=span, output_interval=span / 6)
        for key, value in (overrides or {}).items():
            _set_path(cont, key, value)
        runs.append(run(parse_scene(with_numerics(cont, courant))))
    a, b = (phase_profiles(r)["grains"] for r in runs)
    dist = [float(np.abs(a[k] - b[k]).sum()) for k in range(len(runs[0].times))]
    return {"time": time, "span": span, "courant": courant, "other": other,
            "overrides": overrides or {}, "times": [float(t) for t in runs[0].times],
            "distance_m": dist, "growth": dist[-1] / dist[0] if dist[0] > 0 else float("nan"),
            "status": [r.status for r in runs]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="taylor-noonan-2022-saturated")
    ap.add_argument("--time", type=float, default=1.4)
    ap.add_argument("--span", type=float, default=0.6)
    ap.add_argument("--courant", type=float, default=0.0125)
    ap.add_argument("--other", type=float, default=0.011875)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=JSON",
                    help="a scene setting of the continuations, e.g. numerics.limiter_theta=1.0")
    ap.add_argument("--out", default=str(ROOT / "workflows" / "results" / "restart_growth.json"))
    args = ap.parse_args()
    overrides = {}
    for item in args.set:
        key, value = item.split("=", 1)
        overrides[key] = json.loads(value)
    data = next(iter(case_scenes([args.case]).values()))
    out = growth(data, args.time, args.span, args.courant, args.other, overrides)
    print(" ".join(f"t+{t:.2f}: {d:.3g} m" for t, d in zip(out["times"], out["distance_m"]))
          + f"; growth {out['growth']:.3g}", flush=True)
    write_json(Path(args.out), {"case": args.case, **out})


if __name__ == "__main__":
    main()
