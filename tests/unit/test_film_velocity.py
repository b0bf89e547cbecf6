"""The velocity the basal friction step acts on, in films (stepper._friction_velocity).

A film thinner than h_min can receive momentum with next to no mass: the pressure flux of a
neighbour's edge feeds a cell holding 2.2e-232 m of grains, whose q/h became 1.8e212 m s-1
(he-2022-dry, 300 cells, the low-dissipation flux at Cr 0.5, θ 1, forward Euler); the μ(I)
solve squared it, overflowed, and the run stopped on an infinite velocity. Above FILM_SPEED
such a film moves at the desingularised velocity of the face fluxes; every other cell keeps
q/h.
"""

import math

import numpy as np
import pytest

from graflow.experiments import REGISTRY
from graflow.numerics import stepper as ST
from graflow.numerics.boundary import NG
from graflow.numerics.reconstruction import desingularised_velocity
from graflow.solver import run
from test_update_failures import DT, DX, H_MIN, LAWS, N, _call

K = NG + N // 2  # the film's cell


def _state(h_film, q_gain):
    """Uniform 0.1 m at rest; cell K holds h_film and gains the momentum q_gain [m² s-1] in
    the stage from the flux difference alone (no mass flux, no gravity)."""
    n_tot = N + 2 * NG
    h = np.full(n_tot, 0.1)
    h[K] = h_film
    q = np.zeros(n_tot)
    Hh = np.zeros(n_tot)
    Hq = np.zeros(n_tot)
    Hq[K - 1] = q_gain * DX / DT  # into cell K through its left face
    geo = dict(gs_c=np.zeros(n_tot), gc_c=np.full(n_tot, 9.81), kappa_c=np.zeros(n_tot),
               r_e=np.ones(n_tot + 1), inv_r_c=np.ones(n_tot), hoop=np.zeros(n_tot),
               u_wall=np.zeros(n_tot))
    return h, q, Hh, Hq, geo


@pytest.mark.parametrize("law", ["coulomb", "mu_i"])
def test_a_film_fed_momentum_without_mass_moves_at_the_desingularised_speed(law):
    h, q, Hh, Hq, geo = _state(2.2e-232, 4e-20)
    assert abs(4e-20 / 2.2e-232) > 1e200  # what q/h would be
    code, cell, h_out, q_out = _call(law, h, q, Hh, Hq, geo, 0.0, 1.0)
    assert code == ST.OK and cell == -1
    assert math.isfinite(q_out[K])
    # the friction step started from the desingularised velocity (≈ 2hq/h_min², 1.8e-243
    # m s-1 here) and friction only slows it
    u0 = desingularised_velocity(h_out[K], 4e-20, H_MIN)
    assert 0.0 <= q_out[K] / h_out[K] <= u0 < 1e-200


@pytest.mark.parametrize("law", ["coulomb", "mu_i"])
@pytest.mark.parametrize("h_cell, q_gain", [(0.1, 200.0),  # thick and fast: q/h = 2000 m/s
                                            (1e-6, 1e-4)])  # a film at 100 m/s
def test_other_cells_keep_q_over_h(law, h_cell, q_gain):
    h, q, Hh, Hq, geo = _state(h_cell, q_gain)
    code, _, h_out, q_out = _call(law, h, q, Hh, Hq, geo, 0.0, 1.0)
    assert code == ST.OK
    u_star = q_gain / h_cell
    assert (u_star > ST.FILM_SPEED) == (h_cell >= H_MIN)  # the two sides of the rule
    fr = LAWS[law]
    expected = ST._friction(fr, u_star, h_cell, DT, 9.81, H_MIN)
    # to round-off: the stage's q_gain comes back through Hq·Δt/Δx
    assert q_out[K] == pytest.approx(h_out[K] * expected, rel=1e-12)


def test_the_failing_dry_collapse_runs_through():
    # the run that found it (see the module docstring); before the rule it stopped at
    # t = 0.1436 s with grain_layer_velocity = inf in cell 100
    scene = REGISTRY["he-2022-dry"](cells=300).runs()["dry"]
    data = scene.model_dump(mode="json")
    data["numerics"].update(courant=0.5, limiter_theta=1.0, time_integrator="forward_euler",
                            flux="low_dissipation_central_upwind")
    result = run(type(scene).model_validate(data))
    assert result.status == "completed", result.failure
    assert np.isfinite(result.fields["grain_layer_velocity"]).all()
