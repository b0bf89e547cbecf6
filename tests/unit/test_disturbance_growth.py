"""workflows/disturbance_growth.py: a small disturbance of the Taylor-Noonan run-out state on a
flat bed neither grows nor decays much once resolved, with a rate that converges with Δx; an
under-resolved one is damped by the scheme (docs/two-phase.md, Section 6)."""

import importlib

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
