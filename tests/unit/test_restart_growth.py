"""The restart of workflows/restart_growth.py (issue 11): a scene started from the tables of a
run's output holds that output's state, and the growth of a difference is measured from it."""

import copy
import importlib

import numpy as np

from graflow.schemas import parse_scene
from graflow.solver import run

_study = importlib.import_module("dt_convergence")  # workflows/ on sys.path (tests/conftest.py)
_restart = importlib.import_module("restart_growth")

THICKNESSES = ("grain_layer_thickness", "fluid_layer_thickness", "mixture_layer_thickness")
#: each output velocity with the thickness of its layer
VELOCITIES = (("grain_layer_velocity", "grain_layer_thickness"),
              ("mixture_layer_grain_velocity", "mixture_layer_thickness"),
              ("mixture_layer_fluid_velocity", "mixture_layer_thickness"))
H_MIN = 1e-4  # numerics.h_min of the scene (the default)


def _column(end_time):
    data = _study.column("dense", 2.5e-3, cells=40, end_time=end_time)
    data["numerics"]["output_interval"] = end_time
    return data


def test_a_scene_started_from_the_tables_holds_the_output_state():
    first = run(parse_scene(_study.with_numerics(_column(0.05), 0.2)))
    cont = copy.deepcopy(_column(0.05))
    cont["initial"] = _restart.state_tables(first)
    again = run(parse_scene(_study.with_numerics(cont, 0.2)))
    def values(result, name, k):
        return np.nan_to_num(np.asarray(result.fields[name][k], float))

    # the tables are sampled at the cell centres they were written at: equal to round-off of
    # the interpolation weights (1e-12 of the largest value)
    for name in THICKNESSES:
        a, b = values(first, name, -1), values(again, name, 0)
        assert np.allclose(b, a, rtol=0.0, atol=1e-12 * max(np.abs(a).max(), 1e-30)), name
    # velocities where the layer is thicker than h_min: below it the output writes the
    # desingularised velocity of the film, not q/h (measured: 6.7e-13 against 2.5e-9 m/s in
    # a film cell), so a film restarts with another momentum, which the docstring says
    for name, layer in VELOCITIES:
        a, b = values(first, name, -1), values(again, name, 0)
        thick = values(first, layer, -1) > H_MIN
        assert thick.sum() >= 3, name  # something to compare (the grain layer: 4 cells)
        assert np.allclose(b[thick], a[thick], rtol=1e-12, atol=1e-15), name


def test_growth_reports_the_distance_of_the_two_continuations():
    out = _restart.growth(_column(0.1), 0.05, 0.06, 0.2, 0.19)
    assert out["status"] == ["completed", "completed"]
    assert len(out["distance_m"]) == len(out["times"]) == 7
    # the two states differ (Courant 0.2 against 0.19 up to t = 0.05 s) and the continuations
    # start from them: the first distance is theirs, finite and above 0
    assert out["distance_m"][0] > 0.0
    assert np.isfinite(out["growth"]) and out["growth"] == out["distance_m"][-1] / out["distance_m"][0]
