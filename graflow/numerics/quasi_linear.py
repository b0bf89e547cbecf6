"""The quasi-linear form of the two-phase, two-layer system, for diagnostics (not used by the
solver): ∂t U + A(U) ∂x U = S with A = ∂F/∂U + B(U) on the 8-row state of
:mod:`graflow.numerics.multilayer` (pure grains, pure fluid, mixture grains, mixture fluid;
each thickness then momentum).

∂F/∂U is taken by central differences of the kernel's own flux
(:func:`graflow.numerics.multilayer.fluxes_stack` at a face with the same state on both edges,
where the central-upwind flux is the physical one); B(U) holds the non-conservative products
of Eqs. 48–49, 57–59 (layered interplay) and 49–50, 58–59 (phased interplay) with the solver's
switches (`mixture_stepper._layered_interplay`, `_phased_interplay`: a mixture and an upper
layer thicker than h_min). Where A has complex eigenvalues the system is not hyperbolic there:
a disturbance of wavenumber k grows like exp(k |Im λ| t), without bound as k grows (ill posed
as an initial-value problem; Langham et al. 2025, J. Fluid Mech., "Ill posedness in shallow
multi-phase debris-flow models"), and on a grid the fastest growth, π |Im λ|/Δx, increases
with refinement (docs/two-phase.md, Section 6).
"""

from __future__ import annotations

import numpy as np

from graflow.numerics.boundary import NG, OUTFLOW
from graflow.numerics.multilayer import AM, AP, N_FX, fluxes_stack

_N_TOT = 1 + 2 * NG  # one interior cell; face NG − 1 lies between cells NG − 1 and NG
_FACE = NG - 1


def edge_flux(U, gc, h_min):
    """``(F, a⁺, a⁻)``: the kernel's flux and one-sided speeds at a face with the edge state
    ``U`` (8 rows) on both sides, on a bed with g cosζ = ``gc``."""
    UL, UR = np.zeros((8, _N_TOT)), np.zeros((8, _N_TOT))
    UR[:, _FACE] = U
    UL[:, _FACE + 1] = U
    H, fx = np.zeros((8, _N_TOT)), np.zeros((N_FX, _N_TOT))
    present = sum(1 << p for p in range(4) if U[2 * p] > 0.0)
    fluxes_stack(UL, UR, np.full(_N_TOT + 1, gc), h_min, OUTFLOW, OUTFLOW, H,
                 np.zeros(_N_TOT), np.zeros(_N_TOT), present, fx, 0, _FACE, _FACE + 1)
    return H[:, _FACE].copy(), fx[AP, _FACE], fx[AM, _FACE]


def flux_jacobian(U, gc, h_min, rel=1e-6):
    """∂F/∂U by central differences (relative step ``rel``, at least ``rel`` × 1e-3)."""
    J = np.zeros((8, 8))
    for k in range(8):
        step = rel * max(abs(U[k]), 1e-3)
        up, dn = U.copy(), U.copy()
        up[k] += step
        dn[k] -= step
        J[:, k] = (edge_flux(up, gc, h_min)[0] - edge_flux(dn, gc, h_min)[0]) / (2 * step)
    return J


def interplay_matrix(U, gc, gamma, phi_g, h_min, phased=True, layered=True):
    """B(U) with the non-conservative products N = −B(U) ∂x U (γ = ρ^f*/ρ^s*): the phased
    interplay ½ γ (h^m)² gc ∂x φ^s on the mixture grains and −½ (h^m)² gc ∂x φ^s on its
    fluid where h^m > h_min; the layered interplay of a grain layer (−h^g gc ∂x h^m on it,
    −h^m φ^g gc ∂x h^g on the mixture grains) and of a fluid layer (−h^pf gc ∂x h^m on it,
    −h^m φ^f gc ∂x h^pf on the mixture fluid, −γ h^m φ^s gc ∂x h^pf on its grains) where that
    layer is thicker than h_min over such a mixture. ``phased``/``layered`` switch the two
    groups off (which terms make A lose real eigenvalues)."""
    hg, hf, hs, hw = U[0], U[2], U[4], U[6]
    hm = hs + hw
    B = np.zeros((8, 8))
    if not hm > h_min:
        return B
    dphi = np.array([hw / hm**2, -hs / hm**2])  # ∂φ^s/∂(hs, hw)
    if phased:
        B[5, [4, 6]] -= 0.5 * gamma * hm**2 * gc * dphi
        B[7, [4, 6]] += 0.5 * hm**2 * gc * dphi
    if layered and hg > h_min:
        B[1, [4, 6]] += hg * gc
        B[5, 0] += hm * phi_g * gc
    if layered and hf > h_min:
        B[3, [4, 6]] += hf * gc
        B[7, 2] += hw * gc
        B[5, 2] += gamma * hs * gc
    return B


def quasi_linear_eigenvalues(U, gc, gamma, phi_g, h_min, phased=True, layered=True):
    """The eigenvalues of A(U) = ∂F/∂U + B(U) [m s-1] (complex where A is not hyperbolic)."""
    return np.linalg.eigvals(flux_jacobian(U, gc, h_min)
                             + interplay_matrix(U, gc, gamma, phi_g, h_min, phased, layered))


def state_from_fields(fields, k, j):
    """The 8-row state of cell ``j`` at output ``k`` from a run's fields (graflow.solver
    RunResult.fields: thicknesses and velocities; missing volume fractions of films as 0)."""
    def f(name):
        return float(np.nan_to_num(np.asarray(fields[name][k])[j]))
    hm, phi = f("mixture_layer_thickness"), f("mixture_layer_solid_volume_fraction")
    U = np.zeros(8)
    U[0] = f("grain_layer_thickness")
    U[1] = U[0] * f("grain_layer_velocity")
    U[2] = f("fluid_layer_thickness")
    U[3] = U[2] * f("fluid_layer_velocity")
    U[4], U[6] = hm * phi, hm * (1.0 - phi)
    U[5] = U[4] * f("mixture_layer_grain_velocity")
    U[7] = U[6] * f("mixture_layer_fluid_velocity")
    return U
