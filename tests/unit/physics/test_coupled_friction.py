"""graflow.physics.coupled_friction: the batch solve gives the scalar solve's numbers bit for
bit (hypothesis-drawn cells, including ones at rest and ones that need more Newton steps than
the batch takes), so that batching the cells of a stage changes no result."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from graflow.physics.coupled_friction import (COUPLED_BATCH_STEPS, _coupled_solve,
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
                         MU1, MU2, I0, rate_terms, PHI_MAX, relax_dt, *scratch, out, out_phi, n)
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
