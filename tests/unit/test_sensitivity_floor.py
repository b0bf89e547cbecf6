"""The sensitivity floor of a Δt-convergence reference (workflows/dt_convergence.py, issue 11).

Runs at Courant c × (1 − r) lie about r times the Δt error at c from the run at c where the
solution depends smoothly on Δt; where disturbances grow from the grid scale they do not
(Taylor-Noonan at 1650 cells: 0.0017–0.0027 for r = 2–8 % at Courant 0.0125, He et al.
coarse 3e-6–8e-6; docs/two-phase.md Section 6, "Taylor-Noonan's error floor is a sensitivity
floor"). An order is only read from errors above the floor.
"""

import importlib
import math

import pytest

from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.tradeoff.convergence import distance

_study = importlib.import_module("dt_convergence")  # workflows/dt_convergence.py (tests/conftest.py)


def test_orders_are_read_only_from_errors_above_the_floor():
    errors = [0.08, 0.04, 0.02, 0.011]
    # 0.011 is below 4 × 0.003: the last order is not read
    orders = _study.orders_above_floor(errors, 0.003)
    assert orders[:2] == [1.0, 1.0] and orders[2] is None
    # without a floor every order is read: log2(0.02 / 0.011)
    assert math.isclose(_study.orders_above_floor(errors, 0.0)[2], math.log2(0.02 / 0.011))
    # the factor is the module's: an error of exactly FLOOR_FACTOR × floor is not above it
    assert _study.orders_above_floor([0.04, 0.02], 0.005) == [None]


def test_the_floor_of_a_smooth_run_scales_with_the_courant_change():
    # a dense 2.5 mm column (it converges in Δt at first order, test_dt_convergence), coarse
    # and short so that the five runs take seconds
    data = _study.column("dense", 2.5e-3, cells=40, end_time=0.1)
    courant = 0.05
    ref = run(parse_scene(_study.with_numerics(data, courant)))
    floor = _study.sensitivity_floor(data, courant, ref, ratios=(0.02, 0.08))
    d2, d8 = floor["grains_l1"]
    assert floor["ratios"] == [0.02, 0.08] and floor["courant"] == courant
    assert 0.0 < d2 < d8
    # smooth in Δt: the distance is about linear in r (ratio 4 for r = 0.08 against 0.02);
    # [2, 8] admits a second-order term of the same size as the first-order one either way
    assert 2.0 < d8 / d2 < 8.0
    # and far below the Δt error of a coarse level. Courant 0.4 against 0.05 would be
    # (0.4 − 0.05)/(0.08 × 0.05) = 88 times the r = 8 % distance at first order; measured 20
    # (0.00035 against 0.0068: the order is below 1 between these levels at 40 cells). 0.25
    # still separates it from a sensitivity floor, which is as large as the errors
    # (Taylor-Noonan: 0.0021 against 0.0048 at Courant 0.05)
    coarse = distance(run(parse_scene(_study.with_numerics(data, 0.4))), ref)["grains_l1"]
    assert d8 < 0.25 * coarse
    assert floor["median"]["grains_l1"] == (d2 + d8) / 2


def test_a_run_that_does_not_complete_stops_the_study(monkeypatch):
    # a blown-up run keeps its last good state: its distances would be figures of that
    # state, so the study refuses it (a first build of a viscosity term failed at t = 0.015 s
    # in every run of a scratch study and gave numbers that looked like errors)
    from types import SimpleNamespace

    failed = SimpleNamespace(status="failed", failure=SimpleNamespace(
        message="non-finite grain momentum at t = 0.015 s, cell 3"))
    monkeypatch.setattr(_study, "run", lambda scene: failed)
    data = _study.column("dense", 2.5e-3, cells=40, end_time=0.1)
    with pytest.raises(RuntimeError, match="did not complete: non-finite grain momentum at "
                       "t = 0.015 s"):
        _study.completed_run(data)
    monkeypatch.setattr(_study, "run", run)
    assert _study.completed_run(data).status == "completed"
