"""The basal friction of a dilating mixture with its contact pressure at the new speed
(paper Eqs. 73, 80, 86; graflow's backward-Euler coupling, docs/two-phase.md Section 3.5).

One cell's speed v ≥ 0 after the step solves v + a_dt F(v) = w, F(v) = μ(Iv) p_c(v)
(:func:`coupled_mu_iv_speed`); :func:`coupled_mu_iv_speeds` solves it for many cells at once
with the same arithmetic, so that the results agree bit for bit. Both are built from one
start (:func:`_coupled_start`), one residual (:func:`_residual`: inlined in the batch's
Newton loop, a call, :func:`_residual_call`, elsewhere) and one safeguarded Newton step
(:func:`_newton_update`).
"""

import math

from numba import njit

from graflow.jit import borrowing_kernel
from graflow.physics.dilatancy import _friction_residual, _pressure_of_speed, _relaxed_at_speed

# Newton steps the batch takes before the entries still unconverged are redone by the scalar
# solve (from a start one step away from the root, two steps converge almost everywhere)
COUPLED_BATCH_STEPS = 3
MAX_NEWTON_STEPS = 60
# a Newton step of relative size δ leaves a relative error ≈ K s δ² + ρ δ/(1 − ρ): K s =
# s g''/2g' (quadratic convergence, ≲ 60 as in graflow.physics.mixture.mu_iv_velocity) and ρ
# the rate of the inexact step (dg/ds leaves out dφ/ds of the relaxation): over 10⁴ random
# cells of the unit tests' ranges ρ had median 4e-6, 99 % below 0.1, at most 0.67, so δ ≤ 1e-7
# leaves at most 2e-7, far below the time-discretisation error of a step; one evaluation
# for most cells
NEWTON_TOL = 1e-7
# probes of :func:`_root_below` (v down to w/4096)
ROOT_PROBES = 6
#: what :func:`_coupled_start` says of an entry (the batch's ``state``)
SEARCHING, AT_REST, CONVERGED, PROBE = 0.0, 1.0, 2.0, 3.0


@njit(cache=True, inline="always", error_model="numpy")
def _residual(s, w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, dmu, i0,
              rate_terms, phi_max, shear_per_v, relax_dt):
    """``(g, dg/ds, φ)``: g(s) = v + a_dt F(v) − w at v = s², with φ^s that after the
    dilatancy relaxation at the speed s² where ``relax_dt`` > 0 (dg/ds leaves out dφ/ds)."""
    phi = phi_s
    if relax_dt > 0.0:
        phi = _relaxed_at_speed(s * s, load, e1, k3, k2q, phi_s, phi_c, phi_lo, phi_max,
                                shear_per_v, relax_dt)
    g, dg = _friction_residual(s, w, a_dt, load, e1, k3 * (phi - phi_c), k3, k2q, q, phi,
                               phi_c, phi_lo, mu1, dmu, i0, rate_terms)
    return g, dg, phi


@borrowing_kernel
def _residual_call(s, w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, dmu, i0,
                   rate_terms, phi_max, shear_per_v, relax_dt):
    """:func:`_residual` as a call: the scalar solve and the probes of rest, off the batch's
    hot loop, share one compiled copy of it instead of an inlined copy each (compile time,
    docs/contributing.md)."""
    return _residual(s, w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, dmu, i0,
                     rate_terms, phi_max, shear_per_v, relax_dt)


@borrowing_kernel  # a call, not inlined: the probes stay out of the batch's start loop
def _root_below(w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, dmu, i0, rate_terms,
                phi_max, shear_per_v, relax_dt):
    """``(state, s0, lo, hi)`` of an entry :func:`_coupled_start` left to :data:`PROBE`, whose
    grains would stop at the pressure of rest (g(0) = a_dt μ1 p_c(0) − w ≥ 0). Where the
    friction falls with the speed (a loose, contracting mixture: the excess pore pressure of
    the motion liquefies it) g can dip below 0 between g(0) ≥ 0 and g(√w) > 0: the moving
    grains then have a speed that balances the step, and stopping them would make the stop
    depend on Δt (the speed below which a creeping mixture stops grows with Δt). Probed at
    v = w/4, w/16, …, w 4^-ROOT_PROBES: at the first probe with g < 0 (g > 0 at the one above)
    :data:`SEARCHING` from the midpoint of that bracket (lo, hi) in s; with none
    :data:`AT_REST`."""
    hi = math.sqrt(w)
    s = hi
    for _ in range(ROOT_PROBES):
        s = 0.5 * s
        g, _, _ = _residual_call(s, w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo, mu1,
                                 dmu, i0, rate_terms, phi_max, shear_per_v, relax_dt)
        if g < 0.0:
            return SEARCHING, 0.5 * (s + hi), s, hi
        hi = s
    return AT_REST, 0.0, 0.0, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _coupled_start(w, a_dt, load, e1, a, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, rate_terms):
    """``(state, s0, top)``: :data:`AT_REST` where the grains stay at rest (w ≤ a_dt μ1 p_c(0)
    with nothing to probe), :data:`PROBE` where the test of rest holds but a root may lie below
    (:func:`_root_below`: a contracting mixture, a < 0, with w > 0); else :data:`SEARCHING`
    from the start s0 of the search in s = √v, the root of the fixed-load μ(Iv) quadratic at
    p_c(w) (an upper bound of the fixed-load root, as in graflow.physics.mixture.mu_iv_velocity),
    kept in [1e-3 √w, √w], with the bracket (0, top = √w). No call inside: the batch's loop
    over this start stays a plain loop."""
    x0 = max(load, 0.0)
    if w <= a_dt * mu1 * x0:
        # a ≥ 0 (φ^s ≥ φ^c, dilating): p_c(v) ≥ p_c(0) at every v, the relaxation never
        # passing φ*(v) ≤ φ^c, so F(v) ≥ μ1 p_c(0) and g > 0 on (0, √w]: no root to probe for
        return (PROBE if w > 0.0 and a < 0.0 else AT_REST), 0.0, 0.0
    top = math.sqrt(w)
    xw, _, _ = _pressure_of_speed(w, load, e1, a, k3, k2q, phi_s, phi_c, phi_lo)
    r = w - a_dt * xw * mu1
    qa = 1.0 + rate_terms * a_dt * q
    qb = rate_terms * 2.5 * phi_c * a_dt * math.sqrt(q * xw)
    s = 2.0 * r / (qb + math.sqrt(qb * qb + 4.0 * qa * r)) if r > 0.0 else 0.5 * top
    return SEARCHING, min(max(s, 1e-3 * top), top), top


@njit(cache=True, inline="always", error_model="numpy")
def _newton_update(s, lo, hi, g, dg):
    """One Newton step on g(s) = v + a_dt F(v) − w from ``g``, ``dg`` = g(s), dg/ds,
    safeguarded by bisection of the bracket (lo, hi): ``(s, lo, hi, converged)``; converged
    once a Newton step is at most :data:`NEWTON_TOL` s (a bisection step 1e-14 s) or g = 0.
    A step that small is taken without the bracket test: at the root the bracket's end can be
    s itself, and the step, rounded, would then fall outside it and send the search into
    bisection."""
    if g == 0.0:
        return s, lo, hi, True
    step = g / dg if dg > 0.0 else math.inf
    if abs(step) <= NEWTON_TOL * s:  # converged (the bracket may have shrunk onto s)
        return s - step, lo, hi, True
    if g > 0.0:
        hi = s
    else:
        lo = s
    s_new = s - step
    newton = lo < s_new < hi
    if not newton:
        s_new = 0.5 * (lo + hi)
    return s_new, lo, hi, abs(s_new - s) <= (NEWTON_TOL if newton else 1e-14) * s_new


@borrowing_kernel
def coupled_mu_iv_speed(w, a_dt, load, e1, a, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, mu2, i0,
                        rate_terms, phi_max=1.0, shear_per_v=0.0, relax_dt=0.0):
    """Speed v ≥ 0 after the μ(Iv) basal friction (Eq. 86) with the contact pressure taken at
    the new speed (backward Euler in the pore-pressure feedback of Eqs. 73, 80):
    v + a_dt F(v) = w, F(v) = μ(Iv) p_c(v) = μ1 p_c + (μ2 − μ1) p_c Iv/(I0 + Iv) + q v
    + (5/2) φ^c √(p_c q v), Iv = q v/p_c, q = 3η/h_γ [Pa s m-1], p_c(v) of
    :func:`graflow.physics.dilatancy.contact_pressure` with E = e1 v (``load`` = P0 + p_extra,
    ``a`` = K3 (φ^s − φ^c), ``k2q`` = K2 q). ``a_dt`` = Δt/(ρ^s* m) [m2 s kg-1 … per unit
    grain volume], ``w`` = |u*|.

    With E ≫ P0/|A| (fine grains, dense) p_c grows with v and the friction acts as a stiff
    viscosity; lagging p_c by a step alternates stop and surge. Grains at rest stay at rest
    while w ≤ a_dt μ1 p_c(0). Otherwise the root in (0, w] is found in s = √v (smooth where
    the √Iv term is not) by Newton safeguarded by bisection (:func:`_newton_update`) from
    :func:`_coupled_start`; where F falls with v (loose mixtures, liquefaction) a moving cell
    under the test of rest is kept moving if g has a root below √w (:func:`_root_below`),
    and the root found is one of the roots. ``rate_terms`` 0 drops the q v and √Iv terms (Coulomb friction
    μ1 = μ2 = tanδ). With ``relax_dt`` > 0 the pressure is that of the mixture after its
    dilatancy relaxation over ``relax_dt`` at the new speed (γ̇ = ``shear_per_v`` v): friction
    and dilatancy as one backward-Euler step in the speed (E and the load are kept at the
    current state); bisection guards the inexact Newton steps."""
    return _coupled_solve(w, a_dt, load, e1, a, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, mu2, i0,
                          rate_terms, phi_max, shear_per_v, relax_dt)[0]


@borrowing_kernel
def _coupled_solve(w, a_dt, load, e1, a, k3, k2q, q, phi_s, phi_c, phi_lo, mu1, mu2, i0,
                   rate_terms, phi_max, shear_per_v, relax_dt):
    """(v, φ) of :func:`coupled_mu_iv_speed`: the speed and the relaxed φ^s of the last
    evaluation (φ^s where the grains stay at rest)."""
    state, s, hi = _coupled_start(w, a_dt, load, e1, a, k3, k2q, q, phi_s, phi_c, phi_lo,
                                  mu1, rate_terms)
    lo = 0.0
    if state == PROBE:
        state, s, lo, hi = _root_below(w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo,
                                        mu1, mu2 - mu1, i0, rate_terms, phi_max, shear_per_v,
                                        relax_dt)
    if state == AT_REST:
        return 0.0, phi_s
    phi = phi_s
    for _ in range(MAX_NEWTON_STEPS):
        g, dg, phi = _residual_call(s, w, a_dt, load, e1, k3, k2q, q, phi_s, phi_c, phi_lo,
                                    mu1, mu2 - mu1, i0, rate_terms, phi_max, shear_per_v,
                                    relax_dt)
        s, lo, hi, done = _newton_update(s, lo, hi, g, dg)
        if done:
            break
    return min(s * s, w), phi  # s = √w squared may exceed w by an ulp


@borrowing_kernel
def coupled_mu_iv_speeds(w, a_dt, load, e1, k2q, q, phi_s, shear_per_v, k3, phi_c, phi_lo,
                         mu1, mu2, i0, rate_terms, phi_max, relax_dt, s, lo, hi, state, out,
                         out_phi, count):
    """:func:`coupled_mu_iv_speed` for the first ``count`` entries of the arrays ``w`` …
    ``shear_per_v`` and ``relax_dt`` (each entry's relaxation time; ``a`` = K3 (φ^s − φ^c)
    from ``phi_s``), into ``out``, and the relaxed φ^s of each entry's last evaluation into
    ``out_phi`` (:func:`_coupled_solve`; within
    NEWTON_TOL of the final speed): the same numbers, bit for bit. The entries take :data:`COUPLED_BATCH_STEPS` Newton steps together, one step
    of all of them at a time (the scalar solve is a chain of square roots, divisions and an
    exponential that one cell at a time leaves the processor waiting on); the entries still
    unconverged are redone by the scalar solve. ``s``, ``lo``, ``hi``, ``state``: scratch of
    at least ``count`` entries (``state``: :data:`SEARCHING`, :data:`AT_REST`, :data:`CONVERGED`;
    :data:`PROBE` between the two first passes)."""
    dmu = mu2 - mu1
    for k in range(count):
        state[k], s[k], hi[k] = _coupled_start(w[k], a_dt[k], load[k], e1[k],
                                               k3 * (phi_s[k] - phi_c), k3, k2q[k], q[k],
                                               phi_s[k], phi_c, phi_lo, mu1, rate_terms)
        lo[k] = 0.0
        out_phi[k] = phi_s[k]
    for k in range(count):  # the few entries under the test of rest that may still move
        if state[k] == PROBE:
            state[k], s[k], lo[k], hi[k] = _root_below(
                w[k], a_dt[k], load[k], e1[k], k3, k2q[k], q[k], phi_s[k], phi_c, phi_lo,
                mu1, dmu, i0, rate_terms, phi_max, shear_per_v[k], relax_dt[k])
    for _ in range(COUPLED_BATCH_STEPS):
        for k in range(count):
            if state[k] == SEARCHING:
                g, dg, out_phi[k] = _residual(
                    s[k], w[k], a_dt[k], load[k], e1[k], k3, k2q[k], q[k], phi_s[k], phi_c,
                    phi_lo, mu1, dmu, i0, rate_terms, phi_max, shear_per_v[k], relax_dt[k])
                s[k], lo[k], hi[k], done = _newton_update(s[k], lo[k], hi[k], g, dg)
                if done:
                    state[k] = CONVERGED
    for k in range(count):
        if state[k] == AT_REST:
            out[k] = 0.0
        elif state[k] == CONVERGED:
            out[k] = min(s[k] * s[k], w[k])
        else:
            out[k], out_phi[k] = _coupled_solve(w[k], a_dt[k], load[k], e1[k],
                                                k3 * (phi_s[k] - phi_c), k3, k2q[k], q[k],
                                                phi_s[k], phi_c, phi_lo, mu1, mu2, i0,
                                                rate_terms, phi_max, shear_per_v[k],
                                                relax_dt[k])
