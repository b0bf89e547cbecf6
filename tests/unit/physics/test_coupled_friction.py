"""graflow.physics.coupled_friction: the batch solve gives the scalar solve's numbers bit for
bit (hypothesis-drawn cells, including ones at rest and ones that need more Newton steps than
the batch takes), so that batching the cells of a stage changes no result."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from graflow.physics.coupled_friction import (COUPLED_BATCH_STEPS, _coupled_solve, _residual,
                                              coupled_mu_iv_speed, coupled_mu_iv_speeds)

ETA, PHI_C, PHI_LO, K2, K3 = 0.02, 0.585, 0.4, 25.0, 4.09
MU1, MU2, I0, PHI_MAX = 0.34, 0.7, 0.005, 0.675

cell = st.tuples(st.floats(1e-6, 10.0), st.floats(1e-8, 1e-1), st.floats(0.0, 5e3),
                 st.floats(0.0, 1e9), st.floats(1e-4, 1.0), st.floats(0.3, 0.67))


def _batch(cells, rate_terms, relax_dt):
    n = len(cells)
    w, a_dt, load, e1, h_shear, phi = (np.array(c, dtype=float) for c in zip(*cells))
    q = 3 * ETA / h_shear
    out, out_phi, scratch = np.empty(n), np.empty(n), [np.empty(n) for _ in range(4)]
    coupled_mu_iv_speeds(w, a_dt, load, e1, K2 * q, q, phi, 3.0 / h_shear, K3, PHI_C, PHI_LO,
                         MU1, MU2, I0, rate_terms, PHI_MAX, np.full(n, relax_dt), *scratch, out, out_phi,
                         n)
    scalar = np.array([coupled_mu_iv_speed(w[k], a_dt[k], load[k], e1[k],
                                           K3 * (phi[k] - PHI_C), K3, K2 * q[k], q[k], phi[k],
                                           PHI_C, PHI_LO, MU1, MU2, I0, rate_terms, PHI_MAX,
                                           3.0 / h_shear[k], relax_dt) for k in range(n)])
    phi1 = np.array([_coupled_solve(w[k], a_dt[k], load[k], e1[k], K3 * (phi[k] - PHI_C), K3,
                                    K2 * q[k], q[k], phi[k], PHI_C, PHI_LO, MU1, MU2, I0,
                                    rate_terms, PHI_MAX, 3.0 / h_shear[k], relax_dt)[1]
                     for k in range(n)])
    assert np.array_equal(out_phi, phi1)  # the relaxed φ^s the stepper applies, too
    return out, scalar, scratch[3]


@settings(max_examples=200)
@given(cells=st.lists(cell, min_size=1, max_size=40), rate_terms=st.sampled_from([0.0, 1.0]),
       relax_dt=st.sampled_from([0.0, 1e-4, 1e-2]))
def test_batch_is_the_scalar_solve_bit_for_bit(cells, rate_terms, relax_dt):
    out, scalar, _ = _batch(cells, rate_terms, relax_dt)
    assert np.array_equal(out, scalar)


def test_batch_covers_rest_convergence_and_the_scalar_fallback():
    # a cell held at rest, cells that converge within the batch's steps, and a stiff fine
    # dense cell (E ≫ P0/|A|, large a_dt) that needs more than COUPLED_BATCH_STEPS
    cells = [(1e-3, 1e-3, 1e3, 0.0, 0.05, 0.6),
             (1.0, 1e-5, 1e3, 1e3, 0.05, 0.6), (2.0, 1e-5, 8e2, 1e2, 0.1, 0.6),
             (5.0, 5e-2, 1e2, 1e9, 1e-3, 0.66)]
    out, scalar, state = _batch(cells, 1.0, 1e-2)
    assert np.array_equal(out, scalar)
    assert state[0] == 1.0 and out[0] == 0.0  # at rest
    assert (state[1:3] == 2.0).all()  # converged in the batch
    assert state[3] == 0.0, f"needs more than {COUPLED_BATCH_STEPS} steps: the fallback"


def _liquefied_creep(v_c, a_dt, relax_dt, e1=1e6, phi=0.5, load=200.0, h_shear=0.02):
    """A loose, contracting cell (φ^s < φ^c: the motion's excess pore pressure lowers p_c)
    creeping at v_c: w = v_c + a_dt F(v_c) makes v_c a root of the step's balance by
    construction (F at the relaxed φ^s where relax_dt > 0)."""
    q = 3 * ETA / h_shear
    args = (load, e1, K3, K2 * q, q, phi, PHI_C, PHI_LO, MU1, MU2 - MU1, I0, 1.0, PHI_MAX,
            3.0 / h_shear, relax_dt)
    w = _residual(np.sqrt(v_c), 0.0, a_dt, *args)[0]
    solve = (w, a_dt, load, e1, K3 * (phi - PHI_C), K3, K2 * q, q, phi, PHI_C, PHI_LO, MU1,
             MU2, I0, 1.0, PHI_MAX, 3.0 / h_shear, relax_dt)
    return w, args, solve


def test_a_liquefied_creep_is_not_stopped_by_a_long_step():
    # where the friction falls with the speed, a creeping cell passes the test of rest
    # (w ≤ a_dt μ1 p_c(0)) once a_dt is large, although its creep speed still balances the
    # step; the solve must keep it moving (else the stop depends on Δt: the loose 0.5 mm
    # column of tests/verification/test_dt_convergence.py stopped its back at Courant 0.4)
    v_c = 2.4e-3  # m/s, the creep of that column's back at t = 0.4 s
    for relax_dt in (0.0, 1e-3):
        for a_dt in (1e-4, 1e-3, 1e-2):
            w, args, solve = _liquefied_creep(v_c, a_dt, relax_dt)
            assert w <= a_dt * MU1 * solve[2], (a_dt, w)  # the test of rest holds
            v = coupled_mu_iv_speed(*solve)
            g = _residual(np.sqrt(v), w, a_dt, *args)[0]
            # a root of the balance (NEWTON_TOL 1e-7 in s: a relative residual of ~1e-7),
            # here the creep speed itself
            assert abs(g) <= 1e-6 * w, (relax_dt, a_dt, v, g)
            assert v == pytest.approx(v_c, rel=1e-6), (relax_dt, a_dt, v)


def test_a_cell_at_rest_without_a_moving_root_stays_at_rest():
    # a dense (dilating, friction rising with the speed) cell under the test of rest has no
    # root below: it stays exactly at rest, at any a_dt
    for a_dt in (1e-5, 1e-3):
        for w in (1e-6, 1e-3):
            v = coupled_mu_iv_speed(w, a_dt, 1e3, 1e3, K3 * (0.6 - PHI_C), K3, K2 * 3.0,
                                    3.0, 0.6, PHI_C, PHI_LO, MU1, MU2, I0, 1.0, PHI_MAX,
                                    150.0, 1e-3)
            if w <= a_dt * MU1 * 1e3:
                assert v == 0.0, (a_dt, w, v)


def test_batch_keeps_a_liquefied_creep_moving_as_the_scalar_solve():
    cells = []
    for a_dt in (1e-5, 1e-4):
        w, _, solve = _liquefied_creep(2.4e-3, a_dt, 1e-3)
        cells.append((w, a_dt, solve[2], solve[3], 0.02, solve[8]))
    out, scalar, state = _batch(cells, 1.0, 1e-3)
    assert np.array_equal(out, scalar)
    assert (out > 0.0).all() and (state != 1.0).all()
