"""The parts of a work–precision study: knob validation, the Pareto front, the choice of
the cheapest setting, and the error metrics against a reference."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from graflow.tradeoff import TradeoffGrid
from graflow.tradeoff.errors import errors
from graflow.tradeoff.grid import default_cells, variant
from graflow.tradeoff.pareto import cheapest_meeting, pareto_mask

SCENES = Path(__file__).resolve().parents[3] / "experiments" / "scenes"


@pytest.mark.parametrize("field, value, words", [
    ("cells", (2,), ["2 is not allowed", ">= 4"]),
    ("courant", (0.4, 1.2), ["1.2 is not allowed", "(0, 1]"]),
    ("limiter_theta", (0.5,), ["0.5", "[1, 2]"]),
    ("time_integrator", ("rk4",), ["forward_euler", "ssp_rk3"]),
    ("courant", (), ["at least one value"]),
])
def test_grid_rejects_bad_knobs_naming_field_and_value(field, value, words):
    with pytest.raises(ValidationError) as err:
        TradeoffGrid(**({"cells": (10,)} | {field: value}))
    text = str(err.value)
    assert field in text and all(w in text for w in words)


def test_grid_sorts_and_deduplicates_and_enumerates_every_combination():
    g = TradeoffGrid(cells=(40, 10, 40), courant=(0.8, 0.2), limiter_theta=(1.3,),
                     time_integrator=("ssp_rk3", "ssp_rk2", "ssp_rk3"))
    assert g.cells == (10, 40) and g.courant == (0.2, 0.8)
    assert g.time_integrator == ("ssp_rk3", "ssp_rk2")  # order kept, duplicates dropped
    combos = list(g.combinations())
    assert len(combos) == 2 * 2 * 1 * 2 == int(np.prod(g.shape()))
    assert len({c[0] for c in combos}) == len(combos)
    assert default_cells(1650) == (412, 825, 1650)


def test_variant_changes_only_the_knobs(tmp_path):
    from graflow.schemas import load_scene

    base = load_scene(SCENES / "dam_break_wet.yaml")
    v = variant(base, 77, 0.8, 2.0, "ssp_rk3")
    assert (v.domain.cells, v.numerics.courant, v.numerics.limiter_theta,
            v.numerics.time_integrator) == (77, 0.8, 2.0, "ssp_rk3")
    a, b = base.model_dump(), v.model_dump()
    for d in (a, b):
        d["domain"].pop("cells")
        for k in ("courant", "limiter_theta", "time_integrator"):
            d["numerics"].pop(k)
    assert a == b


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(1e-3, 1e3), st.floats(1e-6, 1.0)), min_size=1,
                max_size=30))
def test_pareto_front_is_exactly_the_non_dominated_points(points):
    cost, error = (np.array(v) for v in zip(*points))
    front = pareto_mask(cost, error)
    assert front.any()
    for i in range(len(cost)):
        dominated = [(cost[j] <= cost[i] and error[j] <= error[i]
                      and (cost[j] < cost[i] or error[j] < error[i])) for j in range(len(cost))]
        assert front[i] == (not any(dominated))


def test_nan_points_are_never_on_the_front_nor_recommended():
    cost = np.array([1.0, 2.0, np.nan, 0.5])
    error = np.array([0.1, 0.01, 0.001, np.nan])
    assert pareto_mask(cost, error).tolist() == [True, True, False, False]
    assert cheapest_meeting(cost, error, 0.05) == 1
    assert cheapest_meeting(cost, error, 0.2) == 0
    assert cheapest_meeting(cost, error, 1e-4) is None


def _ds(h, x, times, gauge=None):
    ds = xr.Dataset({"fluid_layer_thickness": (("time", "x"), h)},
                    coords={"x": x, "time": times})
    g = None if gauge is None else xr.Dataset(
        {"fluid_layer_thickness": (("station", "gauge_time"), gauge)})
    return ds, g


def test_errors_of_a_known_offset_and_front_shift():
    x = np.linspace(0.005, 0.995, 100)
    times = np.array([0.0, 1.0, 2.0])
    ref_h = np.array([np.where(x < 0.5, 0.1, 0.0)] * 3)
    ref = _ds(ref_h, x, times, gauge=np.full((1, 5), 0.1))
    same = errors(ref, ref)
    assert all(v == 0.0 for v in same.values())
    coarse_x = x[::2]
    shifted = np.array([np.where(coarse_x < 0.5, 0.1 + 0.01, 0.0)] * 3)  # +1 cm where wet
    run = _ds(shifted, coarse_x, times, gauge=np.full((1, 5), 0.13))
    e = errors(run, ref)
    assert e["gauge_rms"] == pytest.approx(0.03)
    # last wet cell centres 0.485 m (coarse) and 0.495 m (reference), at every output time
    assert e["front_rms"] == pytest.approx(0.01) and e["runout"] == pytest.approx(0.01)
    # at x = 0.495 the run, interpolated between 0.11 (0.485) and 0 (0.505), is 0.055
    # against the reference's 0.1; everywhere else wet it is 0.01 high
    assert e["profile_max"] == pytest.approx(0.045, rel=1e-9)
    n_wet = np.sum(x < 0.5)
    expected_rms = np.sqrt(((n_wet - 1) * 0.01 ** 2 + 0.045 ** 2) / x.size)
    assert e["profile_rms"] == pytest.approx(expected_rms, rel=1e-9)
    # a run that stopped early (fewer output times) has no defined error
    short = _ds(shifted[:2], coarse_x, times[:2])
    assert all(np.isnan(v) for v in errors(short, ref).values())
