"""Solver behaviour: path selection, blow-up diagnostics, gauges, reproducibility."""

import numpy as np
import pytest

import graflow
from graflow.schemas import parse_scene
from graflow.solver import UnsupportedSceneError, run, select_path

DAM = {"shapes": [{"kind": "box", "start": -1.0, "end": 0.0, "value": 1.0}]}


def _fluid(numerics=None, gauges=None, cells=200):
    data = {"domain": {"origin": -1.0, "length": 2.0, "cells": cells, "left": "outflow",
                       "right": "outflow"},
            "fluid": {}, "initial": {"fluid_layer": {"thickness": DAM}},
            "numerics": {"end_time": 0.15, "output_interval": 0.01, **(numerics or {})}}
    if gauges:
        data["gauges"] = gauges
    return parse_scene(data)


def test_single_medium_scenes_take_their_own_path():
    assert select_path(_fluid()).name == "pure_fluid"
    grains = parse_scene({"domain": {"length": 1.0, "cells": 10},
                          "grains": {"diameter": 1e-3,
                                     "rheology": {"kind": "coulomb", "friction_angle": 30}},
                          "initial": {"grain_layer": {"thickness": {"background": 0.1}}},
                          "numerics": {"end_time": 1.0}})
    assert select_path(grains).name == "pure_grains"
    r = run(grains)
    assert r.paths == ("pure_grains",)


def test_two_media_scene_takes_the_two_phase_path():
    scene = parse_scene({"domain": {"length": 1.0, "cells": 10}, "fluid": {},
                         "grains": {"diameter": 1e-3,
                                    "rheology": {"kind": "coulomb", "friction_angle": 30}},
                         "initial": {"grain_layer": {"thickness": {"background": 0.1}},
                                     "fluid_layer": {"thickness": {"background": 0.1}}},
                         "numerics": {"end_time": 0.1}})
    with pytest.raises(UnsupportedSceneError, match="two-phase"):
        select_path(scene)
    r = run(scene)
    assert r.paths == ("two_phase",)
    # the water fills the pores of the grains: 0.04 m of it saturates the 0.1 m grain layer,
    # 0.06 m stays on top (pore filling rule)
    assert np.allclose(r.fields["mixture_layer_thickness"][-1], 0.1, rtol=1e-12)
    assert np.allclose(r.fields["fluid_layer_thickness"][-1], 0.06, rtol=1e-12)
    assert np.all(r.fields["flow_regime"][-1] == 5)


def test_blow_up_stops_with_diagnostic_and_keeps_last_good_state():
    # Courant 1 with the least diffusive limiter on a layer torn apart by opposite velocities (±8 m/s)
    # (a dry zone opens at x = 0) violates the positivity condition of a forward-Euler stage
    # (Cr <= 1/2): with the step-halving retry switched off (max_step_halvings = 0) a
    # negative thickness appears after a few steps and the run must stop
    scene = parse_scene({
        "domain": {"origin": -1.0, "length": 2.0, "cells": 200, "left": "outflow",
                   "right": "outflow"},
        "fluid": {},
        "initial": {"fluid_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": -0.2, "end": 0.2,
                                      "value": 0.05}]},
            "velocity": {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": -8.0},
                                    {"kind": "box", "start": 0, "end": 1, "value": 8.0}]}}},
        "numerics": {"end_time": 0.15, "output_interval": 0.002, "courant": 1.0,
                     "limiter_theta": 2.0, "max_step_halvings": 0}})
    r = run(scene)
    assert r.status == "failed"
    f = r.failure
    assert f.variable == "fluid_layer_thickness" and f.value < 0
    assert 0 <= f.cell < 200 and f.x == pytest.approx(r.x[f.cell])
    assert f"t = {f.time:.6g} s" in f.message and f"cell {f.cell}" in f.message
    # every output time before the failure, then the last good state at f.time
    expected = [t for t in scene.numerics.output_time_array() if t < f.time]
    assert list(r.times[:-1]) == expected and r.times[-1] == f.time
    h = r.fields["fluid_layer_thickness"]
    assert np.isfinite(h).all() and h.min() >= 0
    with pytest.raises(graflow.SimulationFailed) as err:
        graflow.simulate(scene)
    assert err.value.dataset.attrs["graflow_status"] == "failed"


def test_gauges_do_not_change_the_solution_and_interpolate():
    plain = run(_fluid())
    gauged = run(_fluid(gauges={"interval": 0.001,
                                "stations": [{"name": "a", "x": 0.3},
                                             {"name": "dam", "x": 0.0}]}))
    for name, value in plain.fields.items():
        np.testing.assert_array_equal(value, gauged.fields[name])
    assert plain.steps == gauged.steps
    series = gauged.gauge_fields["fluid_layer_thickness"]
    assert series.shape == (2, 151)
    # at the output times the gauge equals the field interpolated linearly in x
    k = 10  # t = 0.01 s is output 1 and gauge sample 10
    h1 = gauged.fields["fluid_layer_thickness"][1]
    np.testing.assert_allclose(series[1, k], np.interp(0.0, gauged.x, h1), rtol=1e-12)
    # at the dam the Ritter solution is h = 4 h0 / 9 for all t > 0 (0.444 m); at N = 200 the
    # smeared fan gives 0.015 too much at t = 0.05 s, shrinking as the fan widens
    err = np.abs(series[1, 50:] - 4.0 / 9.0)
    assert err.max() < 0.02 and err[-1] < 0.5 * err[0]


def test_same_scene_same_numbers():
    a, b = run(_fluid()), run(_fluid())
    for name in a.fields:
        np.testing.assert_array_equal(a.fields[name], b.fields[name])


def test_max_steps_reached_is_an_error():
    with pytest.raises(RuntimeError, match="max_steps"):
        run(_fluid({"max_steps": 5}))


def test_two_phase_gauges_follow_the_fields():
    # a regression test: the station series of the two-phase path (8 sampled rows turned
    # into output fields) equal the fields interpolated linearly in x at the output times
    scene = parse_scene({
        "domain": {"length": 0.7, "cells": 140, "left": "wall", "right": "wall"},
        "fluid": {}, "grains": {"diameter": 1e-3, "rheology": {"kind": "mu_i", "mu1": 0.4,
                                                               "mu2": 0.6}},
        "initial": {"mixture_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": 0, "end": 0.1, "value": 0.06}]},
            "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.2, "output_interval": 0.05},
        "gauges": {"interval": 0.01, "stations": [{"name": "g", "x": 0.123}]}})
    r = run(scene)
    series = r.gauge_fields["mixture_layer_thickness"]
    assert series.shape == (1, len(r.gauge_times)) == (1, 21)
    for k, t in enumerate(r.times):
        j = int(round(t / 0.01))
        expected = np.interp(0.123, r.x, r.fields["mixture_layer_thickness"][k])
        np.testing.assert_allclose(series[0, j], expected, rtol=1e-12, atol=1e-15)


def test_step_halving_carries_courant_one_through_a_torn_layer():
    # the scene above with the default retry (a step with a negative stage is redone with
    # half the step, up to 4 times): it completes, stays non-negative and, between walls,
    # conserves mass to round-off, with each of the three integrators
    data = {
        "domain": {"origin": -1.0, "length": 2.0, "cells": 200, "left": "wall",
                   "right": "wall"},
        "fluid": {},
        "initial": {"fluid_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": -0.2, "end": 0.2,
                                      "value": 0.05}]},
            "velocity": {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": -4.0},
                                    {"kind": "box", "start": 0, "end": 1, "value": 4.0}]}}},
        "numerics": {"end_time": 0.1, "output_interval": 0.05, "courant": 1.0,
                     "limiter_theta": 2.0}}
    for integrator in ("forward_euler", "ssp_rk2", "ssp_rk3"):
        data["numerics"]["time_integrator"] = integrator
        r = run(parse_scene(data))
        assert r.status == "completed", integrator
        h = r.fields["fluid_layer_thickness"]
        assert np.isfinite(h).all() and h.min() >= 0.0
        mass = h.sum(axis=1) * (2.0 / 200)
        np.testing.assert_allclose(mass, mass[0], rtol=1e-12)


def test_two_phase_failure_reports_the_negative_value_that_stopped_it():
    # a saturated mixture torn apart by opposite velocities (±8 m/s, both phases) at Cr 0.9
    # with the least diffusive limiter and without the step-halving retry: a first stage
    # empties a cell beyond what it holds; the diagnostic names that (negative) Euler-stage
    # value, not what the later source steps made of it. (The previous trigger, a mixture
    # box at rest at Cr 0.9, no longer fails since drag and basal friction are solved
    # together, issue 4.)
    vel = {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": -8.0},
                      {"kind": "box", "start": 0, "end": 1, "value": 8.0}]}
    scene = parse_scene({
        "domain": {"origin": -1.0, "length": 2.0, "cells": 200, "left": "outflow",
                   "right": "outflow"},
        "bed": {"kind": "constant", "inclination": 0.0},
        "fluid": {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.01},
        "grains": {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64}},
        "initial": {"mixture_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": -0.2, "end": 0.2, "value": 0.05}]},
            "solid_volume_fraction": {"background": 0.585}, "grain_velocity": vel,
            "fluid_velocity": vel}},
        "numerics": {"end_time": 0.15, "output_interval": 0.002, "courant": 0.9,
                     "limiter_theta": 2.0, "max_step_halvings": 0}})
    r = run(scene)
    assert r.status == "failed"
    assert r.failure.variable.endswith("thickness") or "volume" in r.failure.variable
    assert r.failure.value < 0.0
    data = scene.model_dump(mode="json")
    data["numerics"]["max_step_halvings"] = 4
    assert run(type(scene).model_validate(data)).status == "completed"


def _two_phase(numerics=None):
    return parse_scene({"domain": {"length": 1.0, "cells": 10}, "fluid": {},
                        "grains": {"diameter": 1e-3,
                                   "rheology": {"kind": "coulomb", "friction_angle": 30}},
                        "initial": {"grain_layer": {"thickness": {"background": 0.1}},
                                    "fluid_layer": {"thickness": {"background": 0.1}}},
                        "numerics": {"end_time": 0.05, **(numerics or {})}})


def test_auto_scheme_is_cr_05_theta_2_on_one_medium_and_cr_04_theta_13_on_two_phases():
    from graflow.binding import auto_settings, scheme

    grains = parse_scene({"domain": {"length": 1.0, "cells": 10},
                          "grains": {"diameter": 1e-3,
                                     "rheology": {"kind": "coulomb", "friction_angle": 30}},
                          "initial": {"grain_layer": {"thickness": {"background": 0.1}}},
                          "numerics": {"end_time": 0.05}})
    for one in (_fluid(), grains):
        assert (one.numerics.courant, one.numerics.limiter_theta) == ("auto", "auto")
        assert scheme(one) == {"courant": 0.5, "limiter_theta": 2.0,
                               "time_integrator": "ssp_rk2"}
    two = _two_phase()
    assert scheme(two) == {"courant": 0.4, "limiter_theta": 1.3, "time_integrator": "ssp_rk3"}
    assert auto_settings(two) == ("courant", "limiter_theta", "time_integrator")
    # a number given in the scene is used as it is, on either path, each field on its own
    for scene in (_fluid({"courant": 0.3}), _two_phase({"courant": 0.3})):
        assert scheme(scene)["courant"] == 0.3 and auto_settings(scene) == (
            "limiter_theta", "time_integrator")
    assert scheme(_two_phase({"limiter_theta": 2.0}))["limiter_theta"] == 2.0
    assert scheme(_fluid({"limiter_theta": 1, "courant": 1}))["limiter_theta"] == 1.0


def test_auto_scheme_runs_as_the_numbers_it_resolves_to_and_the_file_records_them():
    from graflow.io import to_dataset

    auto = run(_fluid())
    explicit = run(_fluid({"courant": 0.5, "limiter_theta": 2.0, "time_integrator": "ssp_rk2"}))
    before = run(_fluid({"courant": 0.4, "limiter_theta": 1.3}))
    assert auto.steps == explicit.steps != before.steps
    for name in auto.fields:
        np.testing.assert_array_equal(auto.fields[name], explicit.fields[name])
    attrs = to_dataset(auto).attrs
    assert (attrs["graflow_courant"], attrs["graflow_limiter_theta"],
            attrs["graflow_time_integrator"]) == (0.5, 2.0, "ssp_rk2")
    assert attrs["graflow_auto_settings"] == "courant, limiter_theta, time_integrator"
    attrs = to_dataset(before).attrs
    assert (attrs["graflow_courant"], attrs["graflow_limiter_theta"]) == (0.4, 1.3)
    assert attrs["graflow_auto_settings"] == "time_integrator"
    assert to_dataset(explicit).attrs["graflow_auto_settings"] == ""
    # the two-phase path: 'auto' is Cr 0.4, θ 1.3 (bit for bit the same run)
    a = run(_two_phase())
    b = run(_two_phase({"courant": 0.4, "limiter_theta": 1.3, "time_integrator": "ssp_rk3"}))
    assert a.steps == b.steps
    for name in a.fields:
        np.testing.assert_array_equal(a.fields[name], b.fields[name])
    attrs = to_dataset(a).attrs
    assert (attrs["graflow_courant"], attrs["graflow_limiter_theta"],
            attrs["graflow_time_integrator"]) == (0.4, 1.3, "ssp_rk3")


def test_auto_integrator_is_rk3_on_the_two_phase_path_and_rk2_on_one_medium():
    from graflow.io import to_dataset
    from graflow.solver import integrator

    one = _fluid()
    assert one.numerics.time_integrator == "auto" and integrator(one) == "ssp_rk2"
    two = parse_scene({"domain": {"length": 1.0, "cells": 10}, "fluid": {},
                       "grains": {"diameter": 1e-3,
                                  "rheology": {"kind": "coulomb", "friction_angle": 30}},
                       "initial": {"grain_layer": {"thickness": {"background": 0.1}},
                                   "fluid_layer": {"thickness": {"background": 0.1}}},
                       "numerics": {"end_time": 0.05}})
    assert integrator(two) == "ssp_rk3"
    explicit = two.model_copy(update={"numerics": two.numerics.model_copy(
        update={"time_integrator": "ssp_rk2"})})
    assert integrator(explicit) == "ssp_rk2"
    # the file records the integrator used; 'auto' runs exactly as the one it resolves to
    rk3 = two.model_copy(update={"numerics": two.numerics.model_copy(
        update={"time_integrator": "ssp_rk3"})})
    a, b = run(two), run(rk3)
    assert to_dataset(a).attrs["graflow_time_integrator"] == "ssp_rk3"
    for name in a.fields:
        np.testing.assert_array_equal(a.fields[name], b.fields[name])
