"""A sub-grain mixture film under pure grains fills with them (graflow's closure 5e,
docs/two-phase.md; graflow.numerics.mixture_sources.fill_film_pores).

Without it the divergence part of the transfer diluted the film at the tip of a coarse
immersed collapse (φ^s 0.07–0.5 under grains packed at 0.6) by an amount that grew with Δt,
and nothing brought it back (a film thinner than a grain does not dilate): the grain front
of he-2022-immersed-coarse at t = 1 s was 0.757 / 0.763 / 0.777 m at Courant 0.4 / 0.1 /
0.0125 (10 cells). With the rule it is 0.779 / 0.781 / 0.781 m (the regression test at the
end of this file)."""

import copy
import importlib

import numpy as np
import pytest

from graflow.numerics.mixture_sources import (dilatancy_active, fill_film_pores,
                                              film_fill_fraction)
from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.tradeoff.convergence import fronts
from graflow.two_phase import parameters

D = 6e-3  # grain diameter [m]
PHI_G = 0.6
BOUND = (1.0 - PHI_G) * D  # the pore fluid of a filled film one grain thick [m]


def _params():
    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 4},
        "fluid": {"viscosity": 1e-3},
        "grains": {"diameter": D, "volume_fraction": PHI_G,
                   "rheology": {"kind": "coulomb", "friction_angle": 25.0}},
        "initial": {"mixture_layer": {"thickness": {"background": 0.01},
                                      "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.1}})
    return parameters(scene)


def _state(hg, hm, phi, ug=0.8, us=0.1, uw=0.3, hf=0.0, uf=0.0):
    hs, hw = hm * phi, hm * (1.0 - phi)
    return np.array([hg, hg * ug, hf, hf * uf, hs, hs * us, hw, hw * uw])


def _grains_fluid_momentum(e):
    return PHI_G * e[0] + e[4], e[2] + e[6], PHI_G * e[1] + e[5], e[3] + e[7]


def test_a_loose_film_under_grains_fills_to_their_packing():
    p = _params()
    e = _state(hg=5e-3, hm=1.2e-3, phi=0.2)  # pore fluid 0.96 mm: at most half a grain
    before = _grains_fluid_momentum(e)
    fill_film_pores(e, p)
    assert e[4] / (e[4] + e[6]) == pytest.approx(PHI_G, rel=1e-14)
    # the film's fluid stays; grains came down from the layer at its speed, 0.8 m/s
    assert e[6] == pytest.approx(1.2e-3 * 0.8, rel=1e-14)
    added = e[4] - 1.2e-3 * 0.2
    assert e[5] == pytest.approx(1.2e-3 * 0.2 * 0.1 + added * 0.8, rel=1e-13)
    # both phases and the momentum of each (grains, fluid) to round-off
    for a, b in zip(before, _grains_fluid_momentum(e)):
        assert abs(a - b) <= 1e-15 * max(abs(a), 1e-3)
    # the filled film is thinner than a grain: no dilatancy takes over in the next stage
    assert e[4] + e[6] <= D and not dilatancy_active(e, p)


@pytest.mark.parametrize("hg", [1e-4, 1e-9, 1e-15])
def test_too_few_grains_above_all_come_down_and_the_film_keeps_its_fluid(hg):
    # a vanishing grain layer changes the film by a vanishing amount (issue 11, continuity):
    # no fluid is expelled to make up for the grains that are not there
    p = _params()
    e = _state(hg=hg, hm=1.2e-3, phi=0.1)
    e0 = e.copy()
    before = _grains_fluid_momentum(e)
    fill_film_pores(e, p)
    assert e[0] == 0.0  # every grain of the layer came down
    assert e[2] == 0.0 and e[6] == e0[6]  # the fluid stays in the film
    assert e[4] == pytest.approx(e0[4] + PHI_G * hg, rel=1e-14)
    for a, b in zip(before, _grains_fluid_momentum(e)):
        assert abs(a - b) <= 1e-15 * max(abs(a), 1e-3)


@pytest.mark.parametrize("case", [
    {"hg": 5e-3, "hm": 2e-3, "phi": 0.65},  # a film at least as dense as the grains above
    {"hg": 0.0, "hm": 2e-3, "phi": 0.2},  # no grains above
    {"hg": 5e-3, "hm": 4e-3, "phi": 0.2},  # filled, its fluid would be thicker than a grain
    {"hg": 5e-3, "hm": 0.02, "phi": 0.4},  # a dilating mixture (dilatancy governs it)
])
def test_other_states_are_left_as_they_are(case):
    e = _state(**case)
    e0 = e.copy()
    fill_film_pores(e, _params())
    np.testing.assert_array_equal(e, e0)


def test_the_fraction_filled_to_falls_continuously_to_zero_at_one_grain():
    # all-or-nothing at one grain, the late Taylor-Noonan chute flow (films of 1.4-1.6 mm of
    # pore fluid against a bound of 1.42 mm) switched the rule by Δt (docs/two-phase.md,
    # Sections 5e and 6): the fraction is continuous in the film's fluid
    hw = np.linspace(0.0, 1.5 * BOUND, 3001)[1:]
    f = np.array([film_fill_fraction(v, PHI_G, D) for v in hw])
    assert np.all(f[hw <= 0.5 * BOUND] == PHI_G) and np.all(f[hw >= BOUND] == 0.0)
    assert film_fill_fraction(0.75 * BOUND, PHI_G, D) == pytest.approx(0.5 * PHI_G, rel=1e-12)
    assert np.all(np.diff(f) <= 0.0)
    # no step larger than the slope's (2 φ^g / BOUND) × the sample spacing
    assert np.abs(np.diff(f)).max() <= 2 * PHI_G / BOUND * (hw[1] - hw[0]) * (1 + 1e-9)
    # a film in the ramp fills to that fraction, and a second application changes nothing
    p = _params()
    e = _state(hg=5e-3, hm=0.75 * BOUND / 0.8, phi=0.2)  # pore fluid 0.75 BOUND
    fill_film_pores(e, p)
    assert e[4] / (e[4] + e[6]) == pytest.approx(0.5 * PHI_G, rel=1e-12)
    once = e.copy()
    fill_film_pores(e, p)
    np.testing.assert_array_equal(e, once)


_study = importlib.import_module("dt_convergence")  # workflows/dt_convergence.py (tests/conftest.py)


def _grain_front(courant):
    data = copy.deepcopy(
        _study.case_scenes(["he-2022-immersed-coarse"])["he-2022-immersed-coarse/immersed"])
    data["numerics"].update(end_time=1.0, output_interval=1.0, output_times=None)
    data.pop("gauges", None)
    result = run(parse_scene(_study.with_numerics(data, courant)))
    return float(fronts(result)["grains"][-1]), float(result.x[1] - result.x[0])


def test_the_coarse_immersed_front_does_not_depend_on_the_time_step():
    # the case that showed the drift (he-2022-immersed-coarse, 600 cells, t = 1 s; the grain
    # front of graflow.tradeoff.convergence.fronts, the one the Δt study reports)
    coarse, dx = _grain_front(0.4)
    fine, _ = _grain_front(0.05)
    # the issue-11 criterion: the grain front moves at most 2 cells (10 without the rule)
    assert abs(coarse - fine) <= 2 * dx + 1e-12, (coarse, fine)
