"""Closures of the saturated grain–fluid mixture (paper Eqs. 6–7, 14–18, 40, 72–80, 85–87).

Drag between the phases, the basal particle pressure with the excess pore pressure of
dilatancy, the μ(Iv) basal friction of the mixture grains and the Manning friction of the
mixture fluid, each as a scalar numba kernel on floats.

Symbols (SI): ``h`` mixture thickness h^m [m]; ``phi_s``, ``phi_f`` volume fractions φ^s,
φ^f = 1 − φ^s [-]; ``rho_s``, ``rho_f`` intrinsic densities ρ^s*, ρ^f* [kg m-3]; ``eta``
fluid viscosity η^f [Pa s]; ``d`` grain diameter [m]; ``gc`` = g cosζ [m s-2]; ``us``, ``uf``
depth-averaged grain and fluid velocities ū^s, ū^f [m s-1]; ``dt`` time step [s].

Deviations from the printed equations (model-notes): |ū^s| in Eq. 80 (note 5); Eqs. 73 and 80
solved together as one quadratic in p_b (note 6); Manning exponent 4/3 on k, i.e.
C^f = φ^f g n²/h^{1/3}, per unit fluid density (notes 2, 3).
"""

import math

import numpy as np
from numba import njit

from graflow.jit import borrowing_kernel

#: Viscous number returned where the particle pressure vanishes under shear [-]:
#: large enough that μ(Iv) exceeds any load a time step can balance, finite so no inf/NaN
#: reaches the kernels.
IV_MAX = 1.0e12

#: Kozeny–Carman constant of the permeability k = (φ^f)³ d²/(150 (φ^s)²) (Eq. 7); the solver's
#: drag prefactor 150 η/d² (numerics.mixture_params.DRAG_K) is built from it
KOZENY_CARMAN = 150.0


@njit(cache=True, inline="always", error_model="numpy")
def drag_coefficient(phi_s, eta, d):
    """Darcy drag coefficient C^d = η (φ^f)²/k with the permeability
    k = (φ^f)³ d²/(150 (φ^s)²) (Eq. 7, Pailha & Pouliquen 2009), i.e.
    C^d = 150 η (φ^s)²/(φ^f d²) [kg m-3 s-1]; φ^f = 1 − φ^s (saturated)."""
    phi_f = 1.0 - phi_s
    return KOZENY_CARMAN * eta * phi_s * phi_s / (phi_f * d * d)


@njit(cache=True, inline="always", error_model="numpy")
def drag_per_area(hs, hw, drag_k):
    """C^d h^m [kg m-2 s-1] from the phase thicknesses h^m φ^s = ``hs`` and h^m φ^f = ``hw``
    [m]: with ``drag_k`` = 150 η/d², C^d h^m = drag_k (φ^s)² h^m/φ^f = drag_k hs²/hw (Eq. 7,
    as :func:`drag_coefficient`, one division); inf for hw = 0 (no fluid to drag)."""
    return drag_k * hs * hs / hw


@njit(cache=True, inline="always", error_model="numpy")
def implicit_drag_share(cdh_dt, mf):
    """Backward-Euler drag (Eq. 6 over Δt, implicit in both velocities): share
    s = Δt C^d h/(m^f + Δt C^d h) ∈ [0, 1] of the slip the fluid gives up.

    Eliminating ū^f' = (m^f ū^f + Δt C^d h ū^s')/(m^f + Δt C^d h) = ū^f + s (ū^s' − ū^f) from
    the grains' equation leaves them carrying the coupled fluid mass s m^f: with no other
    force ū^s' = (m^s ū^s + s m^f ū^f)/(m^s + s m^f), and the slip decays by 1/(1 + λΔt),
    λ = C^d h (1/m^s + 1/m^f). A basal friction solved with it acts on that combined velocity
    with its load per m^s + s m^f (numerics.mixture_sources.layer_friction): drag and
    friction are then one backward-Euler step, whose fixed point under a steady forcing is
    the exact equilibrium slip at any λΔt (docs/two-phase.md, Section 9). ``cdh_dt`` = Δt C^d h
    [kg m-2], ``mf`` = ρ^f* h φ^f [kg m-2]; 0 where there is no drag, → 1 for a stiff one
    (also for cdh_dt = inf)."""
    if cdh_dt <= 0.0:
        return 0.0
    if cdh_dt == np.inf:
        return 1.0
    return cdh_dt / (mf + cdh_dt)


@njit(cache=True, inline="always", error_model="numpy")
def implicit_drag_share_of_phases(dt_drag_k, hs, hw, rho_f):
    """:func:`implicit_drag_share` (Eq. 6 over Δt, backward Euler) from the phase thicknesses
    ``hs`` = h^m φ^s, ``hw`` = h^m φ^f [m] in one division, which the solver calls: with
    Δt C^d h^m = Δt K hs²/hw (Eq. 7 as :func:`drag_per_area`, ``dt_drag_k`` = Δt K
    = Δt 150 η/d² [kg m-3]) and m^f = ρ^f* hw, s = Δt K hs²/(ρ^f* hw² + Δt K hs²) [-];
    0 without grains or drag, 1 for hw → 0 (also a subnormal hw whose square is 0)."""
    stiff = dt_drag_k * hs * hs
    if stiff <= 0.0:
        return 0.0
    return stiff / (rho_f * hw * hw + stiff)


@njit(cache=True, inline="always", error_model="numpy")
def mixture_shear_rate(us, h):
    """Basal shear rate of the mixture grains (γ̇^s)^b = 3|ū^s|/h^m [s-1] (Eq. 85, half-parabola
    profile; the magnitude as in Eq. 73); 0 where h ≤ 0."""
    if h <= 0.0:
        return 0.0
    return 3.0 * abs(us) / h


@njit(cache=True, inline="always", error_model="numpy")
def basal_particle_pressure(h, phi_s, us, rho_s, rho_f, gc, eta, d, phi_c, k2, k3, k4,
                            dilatancy):
    """Particle basal pressure p_b [Pa] (Eq. 80, Eq. 79 without dilatancy), basal dilatancy
    tanψ^b [-] (Eq. 73, from Eqs. 17–18) and excess pore pressure p_e [Pa] at the bed.

    With ``dilatancy``: p_b = P0 + E tanψ (Eq. 80 with |ū^s|, model-notes 5) and
    tanψ = A + B/p_b (Eq. 73) are solved together (model-notes 6), where
    P0 = (ρ^s* − ρ^f*) h φ^s g cosζ [Pa], E = K4 150 η (φ^s)²/((1 − φ^s)³ d²) h |ū^s| [Pa],
    A = K3 (φ^s − φ^c), B = K3 K2 η γ̇ = 3 K3 K2 η |ū^s|/h [Pa]. Eliminating tanψ gives
    p_b² − (P0 + E A) p_b − E B = 0 with E B ≥ 0: one non-negative root, taken in the
    cancellation-free form. p_e = −E tanψ (negative for dilation, tanψ > 0: the pore fluid is
    sucked in and the grains carry more than their buoyant weight).

    Degenerate cases (to be recorded in docs/model.md):
    - P0 is floored at 0 (grains lighter than the fluid, ρ^f* > ρ^s*: no contact load).
    - Full liquefaction, E B = 0 and P0 + E A < 0 (possible only with K2 = 0, loose packing):
      p_b = 0, tanψ = A and p_e = P0 (the excess pore pressure carries all the buoyant weight).
    - p_b = 0 under shear with E = 0 (K4 = 0 or φ^s = 0, and P0 = 0): Eq. 73 is singular
      (Iv = ∞); tanψ = A is returned.
    - h ≤ 0: (0, 0, 0).
    Without dilatancy: (P0, 0, 0) (Eq. 79).
    """
    # every case is computed and the result selected at the end (no early return), so that a
    # loop over cells vectorises (numerics.mixture_stepper._pressures); the unselected
    # values may be inf or NaN
    p0 = max((rho_s - rho_f) * h * phi_s * gc, 0.0)
    speed = abs(us)
    phi_f = 1.0 - phi_s
    e = k4 * 150.0 * eta * phi_s * phi_s / (phi_f * phi_f * phi_f * d * d) * h * speed
    a = k3 * (phi_s - phi_c)
    b = k3 * k2 * eta * mixture_shear_rate(us, h)
    lin = p0 + e * a  # p² − lin p − c = 0
    c = e * b  # ≥ 0
    root = math.sqrt(lin * lin + 4.0 * c)
    # root − lin > 0 where lin < 0: no cancellation
    p_b = 0.5 * (lin + root) if lin >= 0.0 else 2.0 * c / (root - lin)
    tan_psi = a + b / p_b
    if h <= 0.0:
        return 0.0, 0.0, 0.0
    if not dilatancy:
        return p0, 0.0, 0.0
    if p_b <= 0.0:
        # full liquefaction (c = 0, lin < 0), or no particle pressure under shear
        return 0.0, a, (p0 if e > 0.0 else 0.0)
    return p_b, tan_psi, -e * tan_psi


@njit(cache=True, inline="always", error_model="numpy")
def viscous_number(eta, shear_rate, p_b):
    """Viscous number Iv = η γ̇/p_b [-] (Section 2.8, Eq. 18; Boyer et al. 2011), γ̇ ≥ 0.

    0 without shear; capped at :data:`IV_MAX` (also where p_b ≤ 0 under shear)."""
    if shear_rate <= 0.0:
        return 0.0
    if p_b <= 0.0:
        return IV_MAX
    return min(eta * shear_rate / p_b, IV_MAX)


@njit(cache=True, inline="always", error_model="numpy")
def mu_of_viscous_number(iv, mu1, mu2, i0, phi_c):
    """μ(Iv) = μ1 + (μ2 − μ1)/(I0/Iv + 1) + Iv + (5/2) φ^c √Iv (Eq. 86, Boyer et al. 2011),
    evaluated as μ1 + (μ2 − μ1) Iv/(I0 + Iv) + ... so that μ(0) = μ1; Iv ≥ 0, I0 > 0."""
    return mu1 + (mu2 - mu1) * iv / (i0 + iv) + iv + 2.5 * phi_c * math.sqrt(iv)


@njit(cache=True, inline="always", error_model="numpy")
def _sqrt_root(qa, qb, r):
    """Non-negative root of qa s² + qb s − r = 0 (qa > 0, qb ≥ 0), cancellation-free; 0 if r ≤ 0."""
    if r <= 0.0:
        return 0.0
    return 2.0 * r / (qb + math.sqrt(qb * qb + 4.0 * qa * r))


@njit(cache=True, inline="always", error_model="numpy")
def mu_iv_velocity(u_star, dt, load, c_v, mu1, mu2, i0, phi_c):
    """μ(Iv) basal friction of the mixture grains with the stopping rule (Eqs. 86, 105–107),
    implicit in |ū^s|.

    ``load`` [m s-2] is the friction's normal load per unit mass (Eqs. 59, 64: p_b/(ρ^s* h φ^s)
    plus the curvature terms and the weight of an upper grain layer); ``c_v`` = Iv/|ū^s|
    = 3η/(h p) [s m-1] (Eq. 85) with p the normal stress the grain contacts carry (the caller,
    numerics.mixture_sources.layer_friction, uses ρ^s × load × mass), evaluated before the step. No load (≤ 0): no friction. Grains at rest stay at rest while
    |u*| ≤ dt·load·μ1 (static friction μ(0) = μ1). Otherwise v = |u| is the single root of
    v + a μ(c_v v) = |u*|, a = dt·load, in (0, |u*| − a μ1]. The √Iv term has an infinite
    slope at v = 0, which ruins Newton in v when the root is small (large c_v, p_b → 0), so the
    root is sought in s = √v, where the equation is smooth:
    g(s) = (1 + a c_v) s² + (5/2) φ^c a √c_v s + a (μ2 − μ1) c_v s²/(I0 + c_v s²) − r = 0,
    r = |u*| − a μ1. The last term lies in [0, a (μ2 − μ1)), so the root of the quadratic without
    it bounds the root from above, and g(0) = −r < 0; safeguarded Newton from the upper end
    (bisection where a step leaves the bracket) stops after a Newton step |Δs| ≤ 1e-8 s
    (quadratic convergence: the root is then exact to ~1e-14 relative; two iterations for
    most cells), after a bisection step |Δs| ≤ 1e-14 s, or after 60 iterations; a residual
    ≲ 1e-13 |u*|. The sign of u* is kept (never reverses).
    An infinite c_v (p_b = 0) stops the grains.
    """
    done, value, qa, qb, r, dmu, s = _mu_iv_start(u_star, dt, load, c_v, mu1, mu2, phi_c)
    if done:
        return value
    lo, hi = 0.0, s
    for _ in range(60):
        s, lo, hi, converged = _mu_iv_newton(s, lo, hi, qa, qb, r, dmu, c_v, i0)
        if converged:
            break
    return math.copysign(s * s, u_star)


@njit(cache=True, inline="always", error_model="numpy")
def _mu_iv_start(u_star, dt, load, c_v, mu1, mu2, phi_c):
    """The closed-form cases of :func:`mu_iv_velocity` (Eqs. 86, 105–107) and the start of its
    root search: ``(done, value, qa, qb, r, dmu, s0)``, ``value`` the result where ``done``."""
    w = abs(u_star)
    a = dt * load
    r = w - a * mu1
    dmu = a * (mu2 - mu1)
    qa = 1.0 + a * c_v
    qb = 2.5 * phi_c * a * math.sqrt(c_v)
    if load <= 0.0:
        return True, u_star, qa, qb, r, dmu, 0.0
    if w <= a * mu1:
        return True, 0.0, qa, qb, r, dmu, 0.0
    if not c_v < np.inf:
        return True, 0.0, qa, qb, r, dmu, 0.0
    if c_v <= 0.0:
        return True, math.copysign(r, u_star), qa, qb, r, dmu, 0.0  # rate-independent: μ1
    # bracket: g(0) = −r < 0 and g ≥ 0 at the root of the quadratic without the middle term
    # (the bracket's lower end is 0, not the root with r − dmu: one square root less; Newton
    # from the upper end stays inside in practice, and bisection of a larger bracket only
    # costs iterations where it does not)
    return False, 0.0, qa, qb, r, dmu, _sqrt_root(qa, qb, r)


@njit(cache=True, inline="always", error_model="numpy")
def _mu_iv_newton(s, lo, hi, qa, qb, r, dmu, c_v, i0):
    """One safeguarded Newton step of :func:`mu_iv_velocity` on g(s) in the bracket (lo, hi):
    ``(s, lo, hi, converged)``."""
    # g and g' share the denominator D = I0 + Iv: with G = g D (same sign as g),
    # g/g' = G D/((2 qa s + qb) D² + 2 dmu c_v s I0), one division per iteration
    iv = c_v * s * s
    den = i0 + iv
    g_den = (qa * s * s + qb * s - r) * den + dmu * iv
    if g_den == 0.0:
        return s, lo, hi, True
    step = g_den * den / ((2.0 * qa * s + qb) * den * den + 2.0 * dmu * c_v * s * i0)
    if abs(step) <= 1e-8 * s:  # converged (the bracket may have shrunk onto s by round-off)
        return s - step, lo, hi, True
    if g_den > 0.0:
        hi = s
    else:
        lo = s
    s_new = s - step
    newton = lo < s_new < hi
    if not newton:
        s_new = 0.5 * (lo + hi)
    # a Newton step of relative size δ leaves a relative error ≈ K s δ² (quadratic
    # convergence, K s = s g''/2g' ≲ 60 here): δ ≤ 1e-8 is converged to round-off; a
    # bisection step is only as good as the bracket
    return s_new, lo, hi, abs(s_new - s) <= (1e-8 if newton else 1e-14) * s_new


#: Newton steps the batch solve takes for every cell at once (two suffice for most cells,
#: see :func:`mu_iv_velocity`); cells not converged by then are solved one by one
BATCH_NEWTON_STEPS = 3


@borrowing_kernel
def mu_iv_velocities(u_star, dt, load, c_v, mu1, mu2, i0, phi_c, out, count):
    """:func:`mu_iv_velocity` (μ(Iv) of Eq. 86, stopping rule of Eqs. 105–107) for the first
    ``count`` entries of the arrays ``u_star``, ``dt`` (each entry's time step), ``load``,
    ``c_v``, into ``out``; the same numbers, bit for bit. A fixed number of Newton steps with
    the converged entries frozen, written without early exits so that the loop vectorises
    (the scalar solve is a chain of square roots and divisions that one cell at a time leaves
    the processor waiting on); entries still unconverged after :data:`BATCH_NEWTON_STEPS` are
    redone by the scalar solve."""
    for k in range(count):
        done, value, qa, qb, r, dmu, s = _mu_iv_start(u_star[k], dt[k], load[k], c_v[k], mu1,
                                                      mu2, phi_c)
        lo, hi = 0.0, s
        finished = done
        for _ in range(BATCH_NEWTON_STEPS):
            s_n, lo_n, hi_n, converged = _mu_iv_newton(s, lo, hi, qa, qb, r, dmu, c_v[k], i0)
            s = s if finished else s_n
            lo = lo if finished else lo_n
            hi = hi if finished else hi_n
            finished = finished or converged
        out[k] = value if done else (math.copysign(s * s, u_star[k]) if finished else np.nan)
    for k in range(count):
        if out[k] != out[k]:
            out[k] = mu_iv_velocity(u_star[k], dt[k], load[k], c_v[k], mu1, mu2, i0, phi_c)


@njit(cache=True, inline="always", error_model="numpy")
def bulk_velocity(us, uf, phi_s, rho_s, rho_f):
    """Bulk (mass-weighted) velocity of the mixture ū^m = (ϱ^s ū^s + ϱ^f ū^f)/ϱ^m with partial
    densities ϱ^α = ρ^α* φ^α and ϱ^m = ρ^s* φ^s + ρ^f* φ^f (Eq. 40; used by the over-saturated
    inter-layer friction, Eqs. 57–59); φ^f = 1 − φ^s."""
    ws = rho_s * phi_s
    wf = rho_f * (1.0 - phi_s)
    return (ws * us + wf * uf) / (ws + wf)


@njit(cache=True, inline="always", error_model="numpy")
def dilatancy_source(h, shear_rate, tan_psi):
    """Dilatancy part of the mass-transfer source, h^m (γ̇^s)^b tanψ^b [m s-1] (Eq. 72; the first
    part of S in Eqs. 75, 78):
    > 0 dilation (grains pushed up), < 0 compaction (fluid expelled)."""
    return h * shear_rate * tan_psi
