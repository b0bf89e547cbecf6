"""workflows/disturbance_growth.py: a small disturbance of the Taylor-Noonan run-out state on a
flat bed neither grows nor decays much once resolved, with a rate that converges with Δx; an
under-resolved one is damped by the scheme; a long wave on the chute grows only as the
accelerating base state parts two thicknesses (docs/two-phase.md, Section 6)."""

import importlib
import math

import numpy as np
import pytest

_tool = importlib.import_module("disturbance_growth")  # workflows/disturbance_growth.py (tests/conftest.py)


def test_the_window_starts_beyond_the_reach_of_the_inflow_end():
    s = _tool.STATE
    speed = s["velocity"] + (9.81 * (s["grain_thickness"] + s["mixture_thickness"])) ** 0.5
    assert _tool.window_start(s, 0.2) == pytest.approx(1.2 * speed * 0.2, rel=1e-12)


def test_a_resolved_disturbance_has_a_rate_that_converges_and_an_unresolved_one_is_damped():
    # λ = 0.2 m at 40 and 80 cells per wavelength; the study (workflows/results/
    # disturbance_growth_flat.json) measured −1.01 / −0.98 / −0.97 s-1 at 80 / 160 / 320
    sigma_40, _ = _tool.growth_rate(400, 0.2, 0.0, 0.2, 10)
    sigma_80, _ = _tool.growth_rate(800, 0.2, 0.0, 0.2, 10)
    assert -2.0 < sigma_80 < 0.0, sigma_80
    assert abs(sigma_40 - sigma_80) < 0.3, (sigma_40, sigma_80)
    # λ = 2.5 cm at 10 cells per wavelength: the scheme's damping (measured −64 s-1, against
    # −3.2 s-1 at 40 cells per wavelength)
    sigma_10, _ = _tool.growth_rate(800, 0.025, 0.0, 0.2, 10)
    assert sigma_10 < -20.0, sigma_10


def test_long_waves_on_the_chute_grow_only_as_the_base_state_parts_two_thicknesses():
    # the Taylor-Noonan body on the chute (t = 2 s) accelerates, so two uniform flows of
    # slightly different thickness part by themselves; a 1.6 m wave (32 cells) grows at the
    # same rate as a uniform disturbance: no roll-wave instability at that wavelength
    # (workflows/results/disturbance_growth_chute.json: 3.96 / 3.96 s-1 at 64 and 128 cells
    # per wavelength and uniform, dx = 2.5 and 1.25 cm)
    state = _tool.STATES["chute"]
    wave, _ = _tool.growth_rate(160, 1.6, 30.0, 0.3, 10, state, 8.0)
    uniform, E = _tool.growth_rate(160, math.inf, 30.0, 0.3, 10, state, 8.0)
    assert uniform > 1.0, uniform
    assert abs(wave - uniform) < 0.1 * uniform, (wave, uniform)
    # the uniform disturbance's norm grows, but slower than an exponential: ½ ln E gains
    # less in each later interval (the states part algebraically)
    steps = np.diff(0.5 * np.log(E))
    assert steps[0] > 0.0 and steps[-1] < 0.8 * steps[1], steps
