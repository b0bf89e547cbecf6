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

from graflow.numerics.boundary import NG, OUTFLOW
from graflow.numerics.multilayer import AM, AP, N_FX, fluxes_stack

GC = 9.81 * np.cos(np.radians(20.0))
GAMMA = 1000.0 / 2650.0
PHI_G = 0.6
REGIMES = {  # pairs present: 0 grains, 1 fluid, 2+3 mixture
    "pure_grains": (0,), "pure_fluid": (1,), "saturated_mixture": (2, 3),
    "under_saturated": (0, 2, 3), "over_saturated": (1, 2, 3),
}
N_TOT = 1 + 2 * NG  # one interior cell; face NG - 1 lies between cells NG - 1 and NG
FACE = NG - 1


def _kernel_edge(U):
    """The kernel's own flux and one-sided speeds (graflow.numerics.multilayer.fluxes_stack)
    at a face with the edge state U on both sides: there the central-upwind flux is the
    physical flux F(U), up to round-off."""
    UL, UR = np.zeros((8, N_TOT)), np.zeros((8, N_TOT))
    UR[:, FACE] = U
    UL[:, FACE + 1] = U
    H, fx = np.zeros((8, N_TOT)), np.zeros((N_FX, N_TOT))
    present = sum(1 << p for p in range(4) if U[2 * p] > 0.0)
    fluxes_stack(UL, UR, np.full(N_TOT + 1, GC), 1e-4, OUTFLOW, OUTFLOW, H, np.zeros(N_TOT),
                 np.zeros(N_TOT), present, fx, 0, FACE, FACE + 1)
    return H[:, FACE].copy(), fx[AP, FACE], fx[AM, FACE]


def flux(U):
    return _kernel_edge(U)[0]


def nc_matrix(U):
    """B(U) with N(U, U_x) = −B(U) U_x for the layered and phased interplay terms."""
    hg, hf, hs, hw = U[0], U[2], U[4], U[6]
    hm = hs + hw
    B = np.zeros((8, 8))
    if hm <= 0:
        return B  # no mixture: the terms are off
    dphis = np.array([hw / hm**2, -hs / hm**2])  # ∂φ^s/∂(hs, hw)
    # phased interplay: +½ γ hm² gc ∂x φ^s (grains), −½ hm² gc ∂x φ^s (fluid)
    B[5, [4, 6]] -= 0.5 * GAMMA * hm**2 * GC * dphis
    B[7, [4, 6]] += 0.5 * hm**2 * GC * dphis
    if hg > 0:
        B[1, [4, 6]] += hg * GC  # −hg gc ∂x hm
        B[5, 0] += hm * PHI_G * GC  # −hm g ∂x(hg φg cosζ)
    if hf > 0:
        B[3, [4, 6]] += hf * GC
        B[7, 2] += hw * GC  # −hm φ^f g ∂x(hpf cosζ)
        B[5, 2] += GAMMA * hs * GC
    return B


def jacobian(U, rel=1e-6):
    J = np.zeros((8, 8))
    for k in range(8):
        step = rel * max(abs(U[k]), 1e-3)
        up, dn = U.copy(), U.copy()
        up[k] += step
        dn[k] -= step
        J[:, k] = (flux(up) - flux(dn)) / (2 * step)
    return J


def bound(U):
    _, hi, lo = _kernel_edge(U)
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
