"""Savage & Hutter (1989): a parabolic cap of Coulomb grains spreading down an incline.

`exact.parabolic_cap`: on a 35° slope with δ = 25°, a cap of height h0 = 0.1 m and
half-width ℓ0 = 0.5 m released at u0 = 1 m/s stays a parabola; its centre accelerates at
m = g (sinθ − cosθ tanδ) = 1.88 m s-2 and its half-width grows by ℓ'' = K/ℓ² (0.5 → 0.83 m
by t = 0.5 s). Every grain moves downslope throughout (the back's speed u0 + m t − ℓ' is
0.74 m/s at its lowest), so the friction is the same constant force everywhere: unlike
Mangeney's dam break (`test_granular_dam_break.py`, where h behind the fan does not change)
the thickness under that force changes everywhere, which is what tests how the friction step
is weighted within the Runge–Kutta stages (`stepper.friction_time`).

Tolerances and where they come from:
* Δt: at N = 800 the profiles at Courant 0.4, 0.2, 0.1, 0.05 against Courant 0.025 fall at
  orders 1.95, 2.11, 2.35 from 4.1e-5 (SSP-RK2, measured), the integrator's order; the test
  asks for 1.8 at each halving. With the friction impulse weighted by the stage's combined
  thickness (before 2026-12-25) they fell at 1.11, 1.23, 1.59 from 2.7e-3 (Courant 0.4),
  and that Δt error was 4 times the N = 800 grid error at the default Courant 0.5.
* dx: relative L1 of h against exact cell averages at t = 0.25 and 0.5 s, N = 100 … 1600 at
  the default scheme: 1.4e-2 … 1.1e-4 at t = 0.5 s, least-squares orders 1.59 and 1.76
  (measured, both fluxes; 0.95 with the earlier weighting). The profile is smooth inside and has a kink
  at both edges (h falls linearly to 0), where the limiter is first order; the test asks for
  1.3 and for errors that fall at every refinement.
* Edges (h > 10⁻³ h0): measured within 1 cell of the exact ones at every N; allowed 2, and 1
  from N = 400.
* Volume: outflow boundaries that the cap does not reach: round-off, 1e-12.
* The cap's half-width: closed form against an ODE integration of ℓ'' = K/ℓ² (scipy
  `solve_ivp`, rtol 1e-12): 1e-9 m.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from graflow.schemas import parse_scene
from graflow.solver import run

from .exact import G, cell_averages, observed_orders, parabolic_cap, spreading_cap_half_width

H0, HALF_WIDTH, U0, SLOPE, DELTA = 0.1, 0.5, 1.0, 35.0, 25.0
ORIGIN, LENGTH = -1.0, 4.0
TIMES = (0.25, 0.5)
H_MIN = 1e-8  # the edges thin to 0; a dry threshold of 1e-4 (0.1 % of h0) is not what is tested
COURANTS = (0.4, 0.2, 0.1, 0.05)
REFERENCE_COURANT = 0.025


def _exact_h(x, t):
    return parabolic_cap(x, t, H0, HALF_WIDTH, U0, SLOPE, DELTA, g=G)[0]


def _scene(cells, flux=None, courant=None):
    x = np.linspace(ORIGIN, ORIGIN + LENGTH, 20001)
    numerics = {"end_time": TIMES[-1], "output_times": [0.0, *TIMES], "h_min": H_MIN,
                "gravity": G}
    if flux is not None:
        numerics["flux"] = flux
    if courant is not None:
        numerics["courant"] = courant
    return parse_scene({
        "domain": {"origin": ORIGIN, "length": LENGTH, "cells": cells, "left": "outflow",
                   "right": "outflow"},
        "bed": {"kind": "constant", "inclination": SLOPE},
        "grains": {"diameter": 1e-3, "density": 2500.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "coulomb", "friction_angle": DELTA}},
        "initial": {"grain_layer": {
            "thickness": {"table": {"x": x.tolist(), "values": _exact_h(x, 0.0).tolist()}},
            "velocity": {"background": U0}}},
        "numerics": numerics})


def test_every_grain_moves_downslope_so_the_solution_is_exact():
    # the similarity solution needs u > 0 everywhere (one sign of the friction)
    for t in np.linspace(0.0, TIMES[-1], 51):
        _, rate = spreading_cap_half_width(t, H0, HALF_WIDTH, SLOPE, g=G)
        m = G * (math.sin(math.radians(SLOPE)) - math.cos(math.radians(SLOPE))
                 * math.tan(math.radians(DELTA)))
        assert U0 + m * t - rate > 0.7


def test_half_width_against_an_ode_integration():
    area = 4.0 / 3.0 * H0 * HALF_WIDTH
    k = 1.5 * G * math.cos(math.radians(SLOPE)) * area
    sol = solve_ivp(lambda t, y: [y[1], k / y[0] ** 2], (0.0, TIMES[-1]), [HALF_WIDTH, 0.0],
                    t_eval=np.linspace(0.0, TIMES[-1], 11), rtol=1e-12, atol=1e-14)
    for t, ell, rate in zip(sol.t, sol.y[0], sol.y[1], strict=True):
        exact_ell, exact_rate = spreading_cap_half_width(t, H0, HALF_WIDTH, SLOPE, g=G)
        assert exact_ell == pytest.approx(ell, abs=1e-9)
        assert exact_rate == pytest.approx(rate, abs=1e-8)


def _profiles(cells, flux=None, courant=None):
    r = run(_scene(cells, flux, courant))
    assert r.status == "completed" and r.paths == ("pure_grains",)
    h = r.fields["grain_layer_thickness"]
    volume = h.sum(axis=1)
    assert np.abs(volume / volume[0] - 1.0).max() < 1e-12
    assert h.min() >= 0.0
    return r, h


def _edges(h):
    wet = np.nonzero(h > 1e-3 * H0)[0]
    return np.array([wet[0], wet[-1]])


@pytest.mark.slow
def test_cap_converges_in_dx(flux, report):
    resolutions = (100, 200, 400, 800, 1600)
    errors = []
    for cells in resolutions:
        r, h = _profiles(cells, flux)
        dx = LENGTH / cells
        cell_edges = ORIGIN + dx * np.arange(cells + 1)
        row = []
        for k, t in enumerate(TIMES, start=1):
            assert r.times[k] == pytest.approx(t, rel=1e-12)
            exact = cell_averages(lambda x, t=t: _exact_h(x, t), cell_edges)
            row.append(np.abs(h[k] - exact).sum() / exact.sum())
            offset = np.abs(_edges(h[k]) - _edges(exact)).max()
            assert offset <= (1 if cells >= 400 else 2), (cells, t, offset)
        errors.append(row)
    errors = np.array(errors)
    fits = [observed_orders(resolutions, errors[:, k])[1] for k in range(len(TIMES))]
    report(f"spreading_cap_{flux}_L1_errors", [[float(f"{e:.3g}") for e in r] for r in errors])
    report(f"spreading_cap_{flux}_observed_orders", [round(float(f), 2) for f in fits])
    for k in range(len(TIMES)):
        assert np.all(np.diff(errors[:, k]) < 0.0), errors[:, k]
        assert fits[k] >= 1.3, (fits, errors)


def test_cap_converges_in_dt_at_the_integrators_order(report):
    cells = 800
    reference = _profiles(cells, courant=REFERENCE_COURANT)[1][-1]
    errors = [np.abs(_profiles(cells, courant=c)[1][-1] - reference).sum() / reference.sum()
              for c in COURANTS]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    report("spreading_cap_dt_L1_errors", [float(f"{e:.3g}") for e in errors])
    report("spreading_cap_dt_orders", [round(o, 2) for o in orders])
    assert min(orders) >= 1.8, (errors, orders)
