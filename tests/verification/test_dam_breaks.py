"""Ritter (dry) and Stoker (wet) dam breaks against their exact solutions.

Both contain a discontinuity (the Stoker shock; the Ritter front where h ~ (x_f − x)² and
the velocity is discontinuous), so a second-order shock-capturing scheme converges at
first order in L1 (LeVeque 2002, §8.7 and §12.9): the asserted band is 0.8–1.3.
"""

import numpy as np
import pytest

from graflow.solver import run

from .conftest import fluid_scene
from .exact import observed_orders, ritter, stoker, stoker_state

RESOLUTIONS = (200, 400, 800, 1600)
T_END = 0.15


def test_stoker_constants_match_issue():
    # the issue's 5-digit values against the Rankine-Hugoniot root (tolerance: 5 digits)
    hm, um, s = stoker_state()
    assert abs(hm - 0.39617) < 5e-6 and abs(um - 2.32135) < 5e-6 and abs(s - 3.10513) < 5e-6


def _l1(n, initial, exact_fn, flux):
    # the default scheme ('auto': Cr 0.5, θ 2, SSP-RK2 on one medium), what a user runs
    result = run(fluid_scene(n, initial, T_END, numerics={"flux": flux}))
    h = result.fields["fluid_layer_thickness"][-1]
    dx = 2.0 / n
    return np.sum(np.abs(h - exact_fn(result.x, T_END))) * dx


@pytest.mark.slow
@pytest.mark.parametrize("case", ["stoker", "ritter"])
def test_dam_break_l1_order(case, flux, report):
    if case == "stoker":
        initial = {"background": 0.1, "shapes": [{"kind": "box", "start": -1, "end": 0,
                                                  "value": 0.9}]}
        exact_fn = stoker
    else:
        initial = {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": 1.0}]}
        exact_fn = ritter
    errors = [_l1(n, initial, exact_fn, flux) for n in RESOLUTIONS]
    pairwise, fit = observed_orders(RESOLUTIONS, errors)
    report(f"{case}_{flux}_L1_errors", [float(f"{e:.4g}") for e in errors])
    report(f"{case}_{flux}_observed_order", float(f"{fit:.3f}"))
    assert all(e1 < e0 for e0, e1 in zip(errors, errors[1:])), errors
    assert 0.8 <= fit <= 1.3, (errors, pairwise)
    assert errors[-1] < 2e-3  # about 1.5 cells of front/shock smearing at N = 1600


def test_ritter_front_stays_dry_and_positive(flux):
    # at the default scheme ('auto': Cr 0.5, θ 2, SSP-RK2 on one medium)
    initial = {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": 1.0}]}
    scene = fluid_scene(400, initial, T_END, numerics={"flux": flux})
    assert scene.numerics.courant == "auto" and scene.numerics.limiter_theta == "auto"
    result = run(scene)
    h = result.fields["fluid_layer_thickness"]
    assert result.status == "completed"
    assert h.min() >= 0.0
    # the exact front is at 2 c0 t = 0.9396 m: no layer (h > h_min) 6 cells (0.03 m, the smearing of a
    # first-order front at N = 400) beyond it.
    # Films thinner than h_min run ahead of the front (they count as no layer, as in the
    # paper's regime logic, Section 3.1); they stay below h_min.
    c0 = np.sqrt(9.81)
    front = 2.0 * c0 * T_END
    h_min = 1e-4
    assert np.all(h[-1][result.x > front + 6 * 2.0 / 400] <= h_min)
    # the exact h = h_min contour, h = (2 c0 − x/t)²/(9 g), is at 0.9255 m; the computed one
    # trails it by the front's smearing: measured at N = 400 0.8875 m (7.6 cells) with the
    # central-upwind flux, 0.8975 m (5.6 cells) with the low-dissipation one (at Cr 0.4,
    # θ 1.3, the default before: 0.8675 m, 11.6 cells, and 0.8725 m, 10.6 cells)
    contour = front - np.sqrt(9.0 * 9.81 * h_min) * T_END
    wet_end = result.x[h[-1] > h_min].max()
    assert contour - 14 * 2.0 / 400 < wet_end < contour + 6 * 2.0 / 400, wet_end


@pytest.mark.parametrize("theta", [1.0, 1.3, 1.5, 2.0])
def test_ritter_dry_front_keeps_its_speed_at_every_theta(theta, flux):
    # the edge velocity is kept within its neighbours' (single_layer.reconstruct): without it
    # θ = 2 sent films at 570 m/s ahead of the 2 c0 = 6.26 m/s front and took 92 916 steps
    # instead of about 930 at N = 1000 (PyClaw's Roe solver gives NaN on this problem)
    initial = {"shapes": [{"kind": "box", "start": -1, "end": 0, "value": 1.0}]}
    scene = fluid_scene(1000, initial, T_END, numerics={"limiter_theta": theta,
                                                         "courant": 0.5, "flux": flux})
    result = run(scene)
    u = result.fields["fluid_layer_velocity"]
    assert result.status == "completed" and np.isfinite(u).all()
    assert np.abs(u).max() <= 1.1 * 2.0 * np.sqrt(9.81)
    # steps: the front speed 2 c0 sets Δt (Cr 0.5, Δx = 2 mm): 0.15 / (0.5 · 0.002 / 6.26)
    assert result.steps < 1.1 * T_END * 2.0 * np.sqrt(9.81) / (0.5 * 2.0 / 1000)
