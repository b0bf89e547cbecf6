"""Thacker (1981): water sloshing in a parabolic bowl, with two moving wet/dry shorelines.

The planar solution (`exact.thacker_planar`): over z = x²/(2R) the free surface stays a plane
and the water body oscillates as a whole with ω = √(g/R), so both shorelines move up and down
the curved bed for the whole run; it tests the shoreline reconstruction, the draining time
step and the rest-profile correction of `numerics.well_balance` away from rest.

Set-up: R = 100 m, h_c = 5 mm at the centre, amplitude A = 0.5 m (the wet span is
X ± 1 m, X = A cos ωt), period T = 2π√(R/g) = 20.06 s; domain [−2.1, 2.1] m between walls
(dry at both ends throughout). The bowl is a table bed whose inclination falls linearly with
the arc length, ζ = −x/R: a circle of radius R.

Tolerances and where they come from:
* graflow solves the equations in bed-following coordinates (h normal to the bed,
  g sinζ and g cosζ); Thacker's solution is for the Cartesian shallow-water equations.
  They differ by relative terms of order ζ²/2 ≤ 1.1e-4 over the wet span (|ζ| ≤ 0.015);
  measured, the errors keep falling below that down to 2e-5 (N = 1600), so the model
  difference is not what the resolutions tested here see.
* ``h_min`` = 1e-8 m: cells thinner than h_min are dry for the scheme. The default 1e-4 m is
  2 % of this bowl's depth, and with it the error stops at 4.5e-3 (relative L1 at T/4) and
  the body's swing decays by 3 % per period at every N from 200 to 1600 (measured): the
  thin margins of the shorelines then stay behind. h_min must be small against the depth.
* Orders: the solution's h has a kink at each shoreline (h grows linearly with the distance
  from it), where the limiter is first order; elsewhere it is smooth and the scheme second
  order. Measured (least-squares fit over N = 100 … 800, relative L1 of h against exact
  cell averages at T/4, T/2, 3T/4, T): 1.38–1.74 (central-upwind; errors 1.7e-3 … 2.5e-3
  at N = 100, 4.7e-5 … 8.8e-5 at 800), 1.36–1.69 (low dissipation), 1.43–1.89 on the
  two-phase path (N = 200 … 800). The test asks for 1.2.
* Shorelines (the edges of h > 10⁻³ h_c): measured at most 2 cells from the exact ones at
  N = 100, 0 (one medium) and 1 (two phases) at N = 800; the test allows 2 cells at every N
  and 1 at N = 800.
* Volume: walls, a conservative flux: round-off, 1e-12 (measured ≤ 2.2e-16 on one medium,
  ≤ 1.8e-13 on the two-phase path, whose stacked update sums more terms).
"""

import math

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

from .exact import G, cell_averages, observed_orders, thacker_planar

RADIUS, H_CENTRE, AMPLITUDE = 100.0, 0.005, 0.5
HALF_WIDTH = math.sqrt(2.0 * RADIUS * H_CENTRE)  # 1 m
HALF_LENGTH = 1.6 * HALF_WIDTH + AMPLITUDE  # the domain [−2.1, 2.1] m stays dry at both ends
OMEGA = math.sqrt(G / RADIUS)
PERIOD = 2.0 * math.pi / OMEGA
TIMES = (0.25 * PERIOD, 0.5 * PERIOD, 0.75 * PERIOD, PERIOD)
H_MIN = 1e-8  # see the module notes: h_min must be small against the 5 mm depth
MIN_ORDER = 1.2
VOLUME_TOL = 1e-12


def _exact_h(x, t):
    return thacker_planar(x, t, RADIUS, H_CENTRE, AMPLITUDE, g=G)[0]


def _scene(cells, flux=None, two_phase=False, h_min=H_MIN):
    x = np.linspace(-HALF_LENGTH, HALF_LENGTH, 4001)
    slope_deg = math.degrees(HALF_LENGTH / RADIUS)
    numerics = {"end_time": PERIOD, "output_times": [0.0, *TIMES], "h_min": h_min,
                "gravity": G}
    if flux is not None:
        numerics["flux"] = flux
    data = {"domain": {"origin": -HALF_LENGTH, "length": 2.0 * HALF_LENGTH, "cells": cells,
                       "left": "wall", "right": "wall"},
            "bed": {"kind": "table", "x": [-HALF_LENGTH, HALF_LENGTH],
                    "inclination": [slope_deg, -slope_deg]},
            "fluid": {"manning_n": 0.0},
            "initial": {"fluid_layer": {"thickness": {"table": {
                "x": x.tolist(), "values": _exact_h(x, 0.0).tolist()}}}},
            "numerics": numerics}
    if two_phase:
        # grains absent everywhere: the fluid layer goes through the two-phase stack
        data["grains"] = {"diameter": 1e-3, "rheology": {"kind": "coulomb",
                                                          "friction_angle": 30.0}}
        data["initial"]["grain_layer"] = {"thickness": {"background": 0.0}}
    return parse_scene(data)


def _wet_edges(h):
    wet = np.nonzero(h > 1e-3 * H_CENTRE)[0]
    return wet[0], wet[-1]


def _measure(cells, flux=None, two_phase=False):
    """Relative L1 of h against the exact cell averages and the shoreline offsets (cells)
    at each of TIMES, the largest relative volume change and the smallest thickness."""
    r = run(_scene(cells, flux, two_phase))
    assert r.status == "completed"
    assert r.paths == (("two_phase",) if two_phase else ("pure_fluid",))
    h = r.fields["fluid_layer_thickness"]
    dx = 2.0 * HALF_LENGTH / cells
    edges = -HALF_LENGTH + dx * np.arange(cells + 1)
    errors, shores = [], []
    for k, t in enumerate(TIMES, start=1):
        assert r.times[k] == pytest.approx(t, rel=1e-12)
        exact = cell_averages(lambda x, t=t: _exact_h(x, t), edges)
        errors.append(float(np.abs(h[k] - exact).sum() / exact.sum()))
        shores.append(np.abs(np.subtract(_wet_edges(h[k]), _wet_edges(exact))).max())
    volume = h.sum(axis=1)
    return errors, shores, float(np.abs(volume / volume[0] - 1.0).max()), float(h.min())


def _check_ladder(resolutions, measured, label, report):
    errors = np.array([m[0] for m in measured])  # [N, time]
    fits = []
    for k in range(len(TIMES)):
        _, fit = observed_orders(resolutions, errors[:, k])
        fits.append(fit)
    report(f"thacker_{label}_L1_errors", [[float(f"{e:.3g}") for e in row] for row in errors])
    report(f"thacker_{label}_observed_orders", [round(float(f), 2) for f in fits])
    report(f"thacker_{label}_shoreline_offsets_cells", [int(max(m[1])) for m in measured])
    for k, t in enumerate(TIMES):
        column = errors[:, k]
        assert np.all(np.diff(column) < 0.0), (t, column)
        assert fits[k] >= MIN_ORDER, (t, column, fits)
    for cells, (_, shores, volume, h_low) in zip(resolutions, measured, strict=True):
        assert max(shores) <= 2, (cells, shores)
        assert volume < VOLUME_TOL, (cells, volume)
        assert h_low >= 0.0, (cells, h_low)
    assert max(measured[-1][1]) <= 1, measured[-1][1]


def test_thacker_bowl_converges_with_moving_shorelines(flux, report):
    resolutions = (100, 200, 400, 800)
    measured = [_measure(n, flux=flux) for n in resolutions]
    _check_ladder(resolutions, measured, flux, report)


def test_thacker_bowl_through_the_two_phase_path(report):
    resolutions = (200, 400, 800)
    measured = [_measure(n, two_phase=True) for n in resolutions]
    _check_ladder(resolutions, measured, "two_phase", report)


def test_default_h_min_is_what_stops_convergence_in_a_shallow_bowl():
    # the module notes' claim, measured: with h_min = 1e-4 m (2 % of the 5 mm depth) the
    # error at T/4 does not fall from N = 200 to 800 (4.5e-3 at both), while with 1e-8 m
    # it is 6.3e-5 at N = 800 (70 times less; asked: 8); so the bound is the dry threshold,
    # not the scheme
    def error_at_quarter(cells, h_min):
        r = run(_scene(cells, h_min=h_min))
        dx = 2.0 * HALF_LENGTH / cells
        edges = -HALF_LENGTH + dx * np.arange(cells + 1)
        exact = cell_averages(lambda x: _exact_h(x, TIMES[0]), edges)
        h = r.fields["fluid_layer_thickness"][1]
        return np.abs(h - exact).sum() / exact.sum()

    coarse, fine = error_at_quarter(200, 1e-4), error_at_quarter(800, 1e-4)
    assert fine > 0.8 * coarse, (coarse, fine)
    assert error_at_quarter(800, H_MIN) < fine / 8.0
