"""How far a run's Δt error is from what Δt can resolve (issue 11): a finer reference, and the
run's sensitivity to a perturbation of its own Courant number.

For every scene (``--cases``: experiment names; default the Taylor-Noonan saturated run):

* **fine reference**: relative L1 of the grain and fluid profiles at Courant 0.4, 0.2, 0.1,
  0.05, 0.025 and 0.0125 against a run at ``--reference`` (default 0.003125, four times finer
  than the reference of ``workflows/dt_convergence.py``) and the observed orders between
  successive levels, so that an order below 1 is not an artefact of a reference that is
  itself too coarse;
* **sensitivity**: the same distance between a run at ``--courant`` (default 0.1) and runs
  at Courant × (1 + ε), ε = 1e-12, 1e-9, 1e-6, 1e-3. A first-order scheme on a well-posed
  problem answers with about ε × Courant × (the error per unit Courant); a run whose answer
  moves by much more at ε = 1e-12 amplifies round-off (a discrete switch flipped by it, or an
  instability), and no Δt resolves it below that floor.

Writes ``workflows/results/dt_sensitivity.json``.

    python workflows/dt_sensitivity.py [--cases NAME ...] [--reference C] [--courant C]
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

from graflow.campaign.files import write_json
from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.tradeoff.convergence import distance, observed_orders

ROOT = Path(__file__).resolve().parents[1]
COURANTS = (0.4, 0.2, 0.1, 0.05, 0.025, 0.0125)
EPSILONS = (1e-12, 1e-9, 1e-6, 1e-3)
KEYS = ("grains_l1", "fluid_l1")

_spec = importlib.util.spec_from_file_location("dt_convergence",
                                               ROOT / "workflows" / "dt_convergence.py")
_dtc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_dtc)


def _picked(d: dict) -> dict:
    return {k: d[k] for k in KEYS}


def sensitivity(data: dict, reference: float, courant: float) -> dict:
    t0 = time.perf_counter()
    ref = run(parse_scene(_dtc.with_numerics(data, reference)))
    fine = {c: _picked(distance(run(parse_scene(_dtc.with_numerics(data, c))), ref))
            for c in COURANTS}
    base = run(parse_scene(_dtc.with_numerics(data, courant)))
    perturbed = {f"{eps:g}": _picked(distance(
        run(parse_scene(_dtc.with_numerics(data, courant * (1.0 + eps)))), base))
        for eps in EPSILONS}
    return {"reference_courant": reference, "courants": list(COURANTS),
            "against_fine_reference": {str(c): v for c, v in fine.items()},
            "orders": {k: observed_orders([fine[c][k] for c in COURANTS]) for k in KEYS},
            "perturbed_courant": courant, "perturbation": perturbed,
            "wall_s": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=["taylor-noonan-2022-saturated"])
    ap.add_argument("--reference", type=float, default=0.003125)
    ap.add_argument("--courant", type=float, default=0.1)
    ap.add_argument("--out", default=str(ROOT / "workflows" / "results" / "dt_sensitivity.json"))
    args = ap.parse_args()
    out = {}
    for name, data in _dtc.case_scenes(args.cases).items():
        out[name] = r = sensitivity(data, args.reference, args.courant)
        print(f"{name}: grains L1 against Courant {args.reference:g}: "
              + ", ".join(f"{c:g}: {r['against_fine_reference'][str(c)]['grains_l1']:.2e}"
                          for c in COURANTS)
              + f"; Courant {args.courant:g} x (1 + eps): "
              + ", ".join(f"{e}: {v['grains_l1']:.1e}" for e, v in r["perturbation"].items())
              + f" ({r['wall_s']:.0f} s)", flush=True)
    write_json(Path(args.out), out)


if __name__ == "__main__":
    main()
