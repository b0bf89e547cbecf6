"""Dilatancy of the saturated mixture as graflow integrates it (paper Eqs. 17–18, 72–80, 85):
the closures on physical thicknesses and pressures, and the exact relaxation of φ^s.

The printed closures (:func:`graflow.physics.mixture.basal_particle_pressure`) are kept as the
reference form; the solver uses these, which differ in four documented ways
(docs/two-phase.md, Section 3.2–3.3 and 4):

1. **Shear thickness.** γ̇ = 3|ū^s − u_b|/h_γ with h_γ = max(h^m + h^g, d)
   (:func:`shear_thickness`): the grains of an upper pure-grain layer rest on the mixture's
   skeleton and shear with it, and no granular layer is sheared over less than one grain.
2. **One contact pressure.** Iv = η γ̇/p_c in Eq. 18 (hence Eq. 73) and in Eq. 86, with
   p_c = p_b + p_extra the whole normal stress the grain contacts at the bed carry: the
   mixture's own buoyant weight and excess pore pressure (Eq. 80) plus ``p_extra``, the
   weight of an upper grain layer and the curvature loads (model-notes 7).
3. **Bounded equilibrium packing.** φ^eq = φ^c − K2 Iv is clamped to [φ_lo, φ^c]: the linear
   law of Pailha & Pouliquen (2009) is a small-Iv expansion and falls below zero at Iv > φ^c/K2.
4. **Effective stress ≥ 0.** p_c ≥ 0: the excess pore pressure at most liquefies the bed
   contacts (p_e ≤ the buoyant overburden P0 + p_extra).
5. **Dilatancy fades in with the thickness.** A mixture not thicker than h_on = max(h_min, d)
   does not dilate (a sub-grain film has no skeleton); above it the pore-pressure coefficient
   E and the relaxation rate carry the weight :func:`dilatancy_weight`, which rises linearly
   from 0 at h_on to 1 at 2 h_on, so that the sources are continuous in h^m (a hard switch at
   h_on made the answer jump where a thinning tail crossed it, docs/two-phase.md Section 6).

The dilatancy transfer M^s, M^f (Eqs. 75, 78) changes φ^s at the rate
dφ^s/dt = −γ̇ φ^s tanψ whichever phase moves (fluid in or out, grains up or back down), with
tanψ = K3 (φ^s − φ^eq). :func:`relaxed_volume_fraction` integrates it exactly for a frozen
γ̇, equilibrium φ* and slope, so that it never overshoots φ* and the time step is not
limited by it.
"""

import math

from numba import njit

from graflow.physics.mixture import KOZENY_CARMAN


@njit(cache=True, inline="always", error_model="numpy")
def pore_pressure_per_speed(h, phi_s, eta, d, k4):
    """E/|ū^s| = K4 150 η (φ^s)² h/((1 − φ^s)³ d²) [Pa s m-1], the coefficient of the excess
    pore pressure in Eq. 80 (the Kozeny–Carman drag of Eq. 7 over the layer)."""
    phi_f = 1.0 - phi_s
    return k4 * KOZENY_CARMAN * eta * phi_s * phi_s / (phi_f * phi_f * phi_f * d * d) * h


@njit(cache=True, inline="always", error_model="numpy")
def _clamped_equilibrium(load, visc, phi_c, phi_lo):
    """φ^c − K2 η γ̇/p_c clamped to [φ_lo, φ^c] at p_c = ``load`` (``visc`` = K2 η γ̇);
    φ_lo where there is no contact load under shear, φ^c without shear."""
    if load <= 0.0:
        return phi_lo if visc > 0.0 else phi_c
    return min(max(phi_c - visc / load, phi_lo), phi_c)


@njit(cache=True, inline="always", error_model="numpy")
def dilatancy_weight(hm, h_on):
    """w = min(max(h^m/h_on − 1, 0), 1) [-]: the share of the dilatancy (the pore-pressure
    coefficient E of Eq. 80 and the relaxation rate of Eqs. 73–78) that a mixture of
    thickness ``hm`` has, with h_on = max(h_min, d) the thickness up to which it has none;
    continuous in h^m, 1 from 2 h_on on."""
    return min(max(hm / h_on - 1.0, 0.0), 1.0)


@njit(cache=True, inline="always", error_model="numpy")
def shear_thickness(hm, hg, d):
    """h_γ = max(h^m + h^g, d) [m], the thickness over which γ̇ = 3|ū^s − u_b|/h_γ is taken
    (Eq. 85 on the whole granular column, at least one grain diameter d)."""
    return max(hm + hg, d)


@njit(cache=True, inline="always", error_model="numpy")
def contact_pressure(h, h_shear, phi_s, us, p_extra, rho_s, rho_f, gc, eta, d, phi_c, phi_lo,
                     k2, k3, k4, dilatancy):
    """(p_c, tanψ, p_e) [Pa, -, Pa] at the bed of a mixture of thickness ``h`` = h^m.

    p_c = P0 + p_extra + E tanψ (Eq. 80 with the load ``p_extra`` [Pa] from above and from
    curvature), tanψ = K3 (φ^s − φ^eq) (Eq. 73), φ^eq = max(φ^c − K2 η γ̇/p_c, φ_lo),
    γ̇ = 3|us|/h_shear; P0 = (ρ^s* − ρ^f*) h φ^s g cosζ (≥ 0), E = K4 150 η (φ^s)²
    h |us|/((1 − φ^s)³ d²). Unclamped, x = p_c solves x² − (P0 + p_extra + E A) x − E B = 0
    (A = K3 (φ^s − φ^c), B = K3 K2 η γ̇), one non-negative root; where that root puts φ^eq
    below φ_lo, tanψ = K3 (φ^s − φ_lo) and p_c follows from Eq. 80. p_c is floored at 0
    (liquefied). p_e = P0 + p_extra − p_c is the excess pore pressure (≤ the buoyant
    overburden). Without ``dilatancy``: (max(P0 + p_extra, 0), 0, 0)."""
    p0 = max((rho_s - rho_f) * h * phi_s * gc, 0.0)
    load = p0 + p_extra
    if not dilatancy or h <= 0.0:
        return max(load, 0.0), 0.0, 0.0
    e = pore_pressure_per_speed(h, phi_s, eta, d, k4) * abs(us)
    a = k3 * (phi_s - phi_c)
    visc = k2 * eta * 3.0 * abs(us) / h_shear  # K2 η γ̇ [Pa]
    lin = load + e * a
    c = e * k3 * visc
    root = math.sqrt(lin * lin + 4.0 * c)
    x = 0.5 * (lin + root) if lin >= 0.0 else 2.0 * c / (root - lin)
    if x > 0.0 and phi_c - visc / x >= phi_lo:
        tan_psi = a + k3 * visc / x
    else:  # φ^eq at its floor (or no contact under shear): Eq. 73 with φ^eq = φ_lo
        tan_psi = k3 * (phi_s - phi_lo)
        x = load + e * tan_psi
    x = max(x, 0.0)
    return x, tan_psi, load - x


@njit(cache=True, inline="always", error_model="numpy")
def equilibrium_volume_fraction(h, h_shear, phi_s, us, p_extra, rho_s, rho_f, gc, eta,
                                phi_c, phi_lo, k2):
    """φ* [-], the φ^s at which tanψ = 0 for the current load: there p_c = P0 + p_extra
    (no excess pore pressure, Eq. 80) and φ* = clamp(φ^c − K2 η γ̇/p_c, φ_lo, φ^c) (Eq. 18);
    φ_lo where there is no contact load under shear, φ^c without shear."""
    load = max((rho_s - rho_f) * h * phi_s * gc, 0.0) + p_extra
    return _clamped_equilibrium(load, k2 * eta * 3.0 * abs(us) / h_shear, phi_c, phi_lo)


@njit(cache=True, inline="always", error_model="numpy")
def relaxed_volume_fraction(phi0, phi_star, rate, dt):
    """φ^s after dt of dφ/dt = −rate φ (φ − φ*) (the dilatancy transfer with tanψ ≈ K (φ − φ*),
    rate = γ̇ K [s-1]), exactly: φ = φ* φ0/(φ0 + (φ* − φ0) e^{−rate φ* dt}). Monotone between φ0
    and φ*, never past φ*, φ* a fixed point; rate·dt of any size."""
    if rate <= 0.0 or dt <= 0.0 or phi0 == phi_star:
        return phi0
    decay = math.exp(-rate * phi_star * dt)
    # as φ0 + δ, δ = φ0 (φ* − φ0)(1 − e)/(φ0 + (φ* − φ0) e): δ has the sign of φ* − φ0
    # exactly, so round-off never moves the mixture the wrong way
    gap = phi_star - phi0
    phi = phi0 + phi0 * gap * (1.0 - decay) / (phi0 + gap * decay)
    # where the decay is complete the sum can round one ulp past φ*
    return min(phi, phi_star) if gap > 0.0 else max(phi, phi_star)


@njit(cache=True, inline="always", error_model="numpy")
def relaxation_slope(tan_psi, phi0, phi_star, k3):
    """K [-] of tanψ ≈ K (φ^s − φ*): the secant tanψ/(φ0 − φ*) through the current state and
    the equilibrium, where both have one sign and |φ0 − φ*| > 1e-12; K3 otherwise (the slope of
    Eq. 73 without the pore-pressure feedback). The secant carries the feedback of Eq. 80,
    which slows the transfer of fine, dense mixtures (the excess pore pressure)."""
    dphi = phi0 - phi_star
    if abs(dphi) > 1e-12 and tan_psi * dphi > 0.0:
        return tan_psi / dphi
    return k3


@njit(cache=True, inline="always", error_model="numpy")
def _pressure_of_speed(v, load, e1, a, k3, k2q, phi_s, phi_c, phi_lo):
    """p_c(v), dp_c/dv and tanψ(v) of :func:`contact_pressure` as functions of the grain
    speed v (E = e1 v, K2 η γ̇ = k2q v): the branch of Eq. 73 with φ^eq above φ_lo, else
    φ_lo."""
    b = load + e1 * a * v
    c = e1 * k3 * k2q * v * v
    root = math.sqrt(b * b + 4.0 * c)
    x = 0.5 * (b + root) if b >= 0.0 else 2.0 * c / (root - b)
    if x > 0.0 and phi_c - k2q * v / x >= phi_lo:
        dx = (e1 * a * x + 2.0 * e1 * k3 * k2q * v) / root if root > 0.0 else 0.0
        tan_psi = a + k3 * k2q * v / x
    else:
        tan_psi = k3 * (phi_s - phi_lo)
        x = load + e1 * v * tan_psi
        dx = e1 * tan_psi
    if x <= 0.0:
        return 0.0, 0.0, tan_psi
    return x, dx, tan_psi


@njit(cache=True, inline="always", error_model="numpy")
def _relaxed_at_speed(v, load, e1, k3, k2q, phi0, phi_c, phi_lo, phi_max, shear_per_v, dt):
    """φ^s after the dilatancy relaxation over dt at the grain speed v
    (:func:`relaxed_volume_fraction` with φ* and the secant slope of that speed)."""
    if dt <= 0.0 or v <= 0.0:
        return phi0
    _, _, tp = _pressure_of_speed(v, load, e1, k3 * (phi0 - phi_c), k3, k2q, phi0, phi_c,
                                  phi_lo)
    phi_star = _clamped_equilibrium(load, k2q * v, phi_c, phi_lo)
    rate = shear_per_v * v * relaxation_slope(tp, phi0, phi_star, k3)
    return min(relaxed_volume_fraction(phi0, phi_star, rate, dt), phi_max)


@njit(cache=True, inline="always", error_model="numpy")
def _friction_residual(s, w, a_dt, load, e1, a, k3, k2q, q, phi, phi_c, phi_lo, mu1, dmu, i0,
                       rate_terms):
    """g(s) = v + a_dt F(v) − w at v = s² for a fixed φ^s, and dg/ds (closed form)."""
    v = s * s
    x, dx, _ = _pressure_of_speed(v, load, e1, a, k3, k2q, phi, phi_c, phi_lo)
    den = i0 * x + q * v
    t2 = x * q * v / den if den > 0.0 else 0.0
    dt2 = q * (q * dx * v * v + i0 * x * x) / (den * den) if den > 0.0 else 0.0
    qx = q * x
    t4 = s * math.sqrt(qx)
    dt4 = (qx + q * dx * v) / math.sqrt(qx) if qx > 0.0 else 0.0
    g = v + a_dt * (mu1 * x + dmu * t2 + rate_terms * (q * v + 2.5 * phi_c * t4)) - w
    dg = 2.0 * s + a_dt * (2.0 * s * (mu1 * dx + dmu * dt2 + rate_terms * q)
                           + rate_terms * 2.5 * phi_c * dt4)
    return g, dg
