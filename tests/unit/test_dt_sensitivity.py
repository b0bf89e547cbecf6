"""workflows/dt_sensitivity.py on a short saturated column without dilatancy (a well-posed run):
its Δt errors against the finer reference fall from Courant 0.4 to 0.0125, and a Courant
number moved by 1e-12 moves its answer by no more than round-off (the Taylor-Noonan run with
dilatancy moves by 7e-4: docs/two-phase.md, Section 6)."""

import importlib

_tool = importlib.import_module("dt_sensitivity")  # workflows/dt_sensitivity.py (tests/conftest.py)


def test_a_well_posed_column_converges_and_does_not_amplify_round_off():
    data = _tool._dtc.column("dense", 1e-3, 40, 0.05)
    data["mixture"]["dilatancy"] = False
    out = _tool.sensitivity(data, reference=0.003125, courant=0.1)
    errors = [out["against_fine_reference"][str(c)]["grains_l1"] for c in _tool.COURANTS]
    assert errors[0] > 0.0
    # first order over a factor 32 in Δt: at least a factor 10 smaller at Courant 0.0125
    assert errors[-1] < 0.1 * errors[0], errors
    assert len(out["orders"]["grains_l1"]) == len(_tool.COURANTS) - 1
    # a relative change of 1e-12 in Δt: a change of the answer at round-off (1e-14 to 1e-13
    # measured), far below the 1e-3 perturbation's
    moved = {e: v["grains_l1"] for e, v in out["perturbation"].items()}
    assert moved["1e-12"] < 1e-9, moved
    assert moved["0.001"] > 100.0 * moved["1e-12"], moved
