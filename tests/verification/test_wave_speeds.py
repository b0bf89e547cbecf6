"""The face speed bound of the two-phase kernels is at least the spectral radius of the
flux Jacobian, on 10^4 random states of every regime.

The flux and the bound are those of the kernel (graflow.numerics.multilayer.fluxes_stack on a
face with the same state on both sides, where the numerical flux is the physical one; 8 rows:
pure grains, pure fluid, mixture grains, mixture fluid); the flux Jacobian is computed by central differences
(relative step 1e-6, so the eigenvalues carry an error ≈ 1e-6 relative: the bound is
asserted with that margin). The quasi-linear matrix that adds the non-conservative products
of Eqs. 48–49, 57–59 is checked too, on states where it is hyperbolic (real eigenvalues);
the fraction of random states where it is not (large velocity differences between layers
or phases, Section 3.2 of the paper) is reported.
"""

import numpy as np
import pytest

from graflow.numerics.quasi_linear import edge_flux, flux_jacobian, interplay_matrix

GC = 9.81 * np.cos(np.radians(20.0))
GAMMA = 1000.0 / 2650.0
PHI_G = 0.6
H_MIN = 1e-4  # below every thickness of the random states: all terms on
REGIMES = {  # pairs present: 0 grains, 1 fluid, 2+3 mixture
    "pure_grains": (0,), "pure_fluid": (1,), "saturated_mixture": (2, 3),
    "under_saturated": (0, 2, 3), "over_saturated": (1, 2, 3),
}


def jacobian(U):
    return flux_jacobian(U, GC, H_MIN)


def nc_matrix(U):
    """B(U) with N(U, U_x) = −B(U) U_x for the layered and phased interplay terms."""
    return interplay_matrix(U, GC, GAMMA, PHI_G, H_MIN)


def bound(U):
    _, hi, lo = edge_flux(U, GC, H_MIN)
    return max(hi, 0.0), min(lo, 0.0)


def random_state(rng, pairs):
    U = np.zeros(8)
    for p in pairs:
        if p in (0, 1):
            U[2 * p] = rng.uniform(1e-3, 1.0)
    if 2 in pairs:
        hm = rng.uniform(1e-3, 1.0)
        phi = rng.uniform(0.05, 0.675)
        U[4], U[6] = hm * phi, hm * (1 - phi)
    for p in pairs:
        U[2 * p + 1] = U[2 * p] * rng.uniform(-5.0, 5.0)
    return U


@pytest.mark.parametrize("regime", list(REGIMES))
def test_speed_bound_covers_flux_jacobian(regime, report):
    rng = np.random.default_rng(20261214)
    worst = 0.0
    hyperbolic, worst_ql = 0, 0.0
    for _ in range(10_000):
        U = random_state(rng, REGIMES[regime])
        ap, am = bound(U)
        a = max(ap, -am)
        eig = np.linalg.eigvals(jacobian(U))
        rho = np.abs(eig).max()
        worst = max(worst, rho / a)
        assert eig.real.max() <= ap * (1 + 1e-5) + 1e-9 and eig.real.min() >= am * (1 + 1e-5) - 1e-9
        ql = np.linalg.eigvals(jacobian(U) + nc_matrix(U))
        if np.all(np.abs(ql.imag) < 1e-9 * a):
            hyperbolic += 1
            worst_ql = max(worst_ql, np.abs(ql.real).max() / a)
    report(f"{regime}_max_spectral_radius_over_bound", round(worst, 6))
    report(f"{regime}_quasilinear_hyperbolic_fraction", hyperbolic / 10_000)
    report(f"{regime}_quasilinear_max_ratio", round(worst_ql, 6))
    assert worst <= 1 + 1e-5
    # where the quasi-linear system is hyperbolic the bound covers its eigenvalues too
    assert worst_ql <= 1 + 1e-5
