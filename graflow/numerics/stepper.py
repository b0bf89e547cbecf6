"""SSP Runge–Kutta time stepping of one layer, friction split per stage (paper Eq. 105).

Each Runge–Kutta stage is a forward-Euler step of the hyperbolic part and gravity, combined
with the SSP weights of the chosen integrator (forward Euler; SSP-RK2 = Heun; SSP-RK3 of
Shu & Osher 1988), followed by the implicit friction step of :mod:`graflow.physics.friction`
on the combined value over (its weight)·Δt: Δt after stage 1, Δt/2 after the second stage
of SSP-RK2; Δt/4 and 2Δt/3 after the second and third of SSP-RK3. For friction alone every
stage is a backward-Euler step, so the whole step is L-stable. Gauge stations are sampled by
linear interpolation in space between cell centres and in time between the two states around
each sampling instant, so sampling never changes the time steps.

Rest states are exact on any bed (:mod:`graflow.numerics.well_balance`): where ζ varies the
reconstruction limits h against the local rest profile, a fluid's shoreline cells on a slope
are reconstructed as lakes at rest, and its fluxes are limited by the draining time step.
"""

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from graflow.jit import borrowing_kernel
from graflow.numerics.boundary import NG, PERIODIC, fill_ghosts
from graflow.numerics.reconstruction import desingularised_velocity
from graflow.numerics.records import (CoulombFriction, LayerFriction, ManningFriction,
                                      MuIFriction, NoFriction, PlainBed)
from graflow.numerics.rows import BAD_BUFFER, BAD_CELL
from graflow.physics.laws import COULOMB, MANNING, MU_I, NO_FRICTION  # noqa: F401
from graflow.numerics.single_layer import fluxes, max_speed, reconstruct
from graflow.numerics.well_balance import (N_WB, bed_coefficients, drained_fluxes,
                                           reconstruct_balanced)
from graflow.physics.friction import (coulomb_velocity, manning_coefficient, manning_velocity,
                                      mu_i_velocity)

# failure codes returned by the kernels
OK, NEGATIVE_THICKNESS, NAN_THICKNESS, NAN_MOMENTUM = 0, 1, 2, 3
POSITIVITY_CFL = 0.5  # Kurganov & Petrova (2007): a forward-Euler stage keeps h >= 0
# the second-stage speed check ignores rises of the face speed below 0.1 %: at Cr = 1/2 a
# round-off rise (median 6e-7 relative) redid 40 % of the steps of a dam break
SPEED_TOL = 1.0 + 1e-3
ONE = np.uint64(1)  # the step of the unsigned cell indices of the update loops
# m s-1: in a film thinner than h_min, a velocity q/h above this is an artefact of momentum
# fluxed into a vanishing mass (free fall over 10 km reaches 440 m s-1); the friction step
# then takes the desingularised velocity of the face fluxes instead (_friction_velocity)
FILM_SPEED = 1.0e3
# the largest factor h_in/hn of a stage's friction time (friction_time): a cell that drains
# to a film within a stage keeps a finite friction time
FRICTION_TIME_CAP = 1.0e3
STAGES = {"forward_euler": 1, "ssp_rk2": 2, "ssp_rk3": 3}  # numerics.time_integrator


@njit(cache=True, inline="always", error_model="numpy")
def _friction(fr, u_star, h, dt, normal, h_min):
    """The basal friction step of law ``fr`` over dt on the velocity u* relative to the
    bed in :func:`_update_friction` (Coulomb Eqs. 68, 106–107; μ(I) Eqs. 81–83, 106–107);
    NaN for any other code (Manning has its own loop, :func:`_update_manning`; the registry,
    graflow.physics.laws, binds only registered codes). A law's record
    (:data:`graflow.numerics.records.FRICTION_RECORDS`) compiles only its law; a plain
    :class:`graflow.numerics.records.LayerFriction` selects by ``fr.law`` at run time."""
    return _law_velocity(fr, u_star, h, dt, normal, h_min)


@njit(cache=True, inline="always", error_model="numpy")
def _coulomb_step(fr, u_star, h, dt, normal, h_min):
    """Coulomb's friction step of :func:`_friction` (Eqs. 68, 106–107)."""
    return coulomb_velocity(u_star, dt, normal, fr.tan_delta)


@njit(cache=True, inline="always", error_model="numpy")
def _mu_i_step(fr, u_star, h, dt, normal, h_min):
    """μ(I)'s friction step of :func:`_friction` (Eqs. 81–83, 106–107)."""
    return mu_i_velocity(u_star, h, dt, normal, fr.mu1, fr.mu2, fr.i0, fr.diameter,
                         fr.volume_fraction, h_min)


def _law_velocity(fr, u_star, h, dt, normal, h_min):
    """:func:`_friction` for the numba type of ``fr``; kernels only
    (:func:`_select_law_velocity`)."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    impl = _select_law_velocity(fr, u_star, h, dt, normal, h_min)
    return impl(fr, u_star, h, dt, normal, h_min)


def _calling_step(step):
    """An implementation of :func:`_law_velocity` that calls ``step``."""
    def impl(fr, u_star, h, dt, normal, h_min):
        return step(fr, u_star, h, dt, normal, h_min)
    return impl


@overload(_law_velocity, inline="always", jit_options={"error_model": "numpy"})
def _select_law_velocity(fr, u_star, h, dt, normal, h_min):
    """:func:`_law_velocity` for the record class of ``fr``."""
    cls = getattr(fr, "instance_class", None)
    if cls is CoulombFriction:
        return _calling_step(_coulomb_step)
    if cls is MuIFriction:
        return _calling_step(_mu_i_step)
    if cls is NoFriction:
        def frictionless(fr, u_star, h, dt, normal, h_min):
            return u_star
        return frictionless
    if cls is ManningFriction:  # Manning has its own loop (_update_manning)
        def not_here(fr, u_star, h, dt, normal, h_min):
            return math.nan
        return not_here

    def by_code(fr, u_star, h, dt, normal, h_min):
        law = fr.law
        if law == COULOMB:
            return _coulomb_step(fr, u_star, h, dt, normal, h_min)
        if law == MU_I:
            return _mu_i_step(fr, u_star, h, dt, normal, h_min)
        if law == NO_FRICTION:
            return u_star
        return math.nan
    return by_code


@njit(cache=True, inline="always", error_model="numpy")
def _friction_velocity(qn, hn, h_min):
    """The velocity the basal friction acts on: q/h (0 without mass), except in a film
    thinner than h_min whose q/h exceeds FILM_SPEED: there the desingularised velocity
    2hq/(h² + h_min²) the face fluxes use. Such a film (1e-232 m holding the momentum of a
    neighbour's pressure flux) gave q/h = 1.8e212 m s-1, which overflowed the μ(I) solve
    (docs/numerics.md, "Films")."""
    u = qn / hn if hn > 0.0 else 0.0
    if hn < h_min and abs(u) > FILM_SPEED:
        u = desingularised_velocity(hn, qn, h_min)
    return u


@njit(cache=True, inline="always", error_model="numpy")
def friction_time(dt_f, h_in, hn, h_min):
    """The time the friction of a stage acts for on its combined value: ``dt_f`` = a1 Δt
    scaled by h_in/hn, the stage input's thickness over the combined one (capped at
    FRICTION_TIME_CAP). The friction's impulse on q is then a1 Δt σ h_in: weighted by the
    mass of the state the stage's fluxes and gravity are evaluated at, as an explicit source
    of the Runge–Kutta stages would be, so a friction force per unit mass that does not
    change over the step (Coulomb while the grains move one way) keeps the integrator's
    order. Weighted by hn instead (the implicit step alone), the stages of SSP-RK2 add
    ½ Δt σ (h¹ + hⁿ⁺¹) where Heun adds ½ Δt σ (hⁿ + h¹): a first-order error in Δt
    wherever h changes, as in a spreading heap (docs/numerics.md, "The friction time"). At
    rest h_in = hn, and the stopping rule and fixed points are those of the implicit step. A film
    thinner than h_min keeps dt_f: there hn is the difference of much larger fluxes, and
    its ratio would carry their round-off into the friction. Only the grain laws take it:
    Manning's friction per unit mass k(h)|u|u depends on h itself, through k taken once per
    step at the first stage's thickness, and weighted this way the Δt error of a release
    onto a dry 10° slope grew 4.6 times (docs/numerics.md, "The friction time")."""
    if hn >= h_min:
        return dt_f * min(h_in / hn, FRICTION_TIME_CAP)
    return dt_f


def _flux_divergence(lam, r_e, inv_r_c, H, j, jm, jp):
    """Δt/Δx (r_{j+½} H_{j+½} − r_{j−½} H_{j−½}) / r_j of the face values H: on a plane
    (``r_e`` None, the binding's choice: every weight 1) Δt/Δx (H_{j+½} − H_{j−½}), the same
    bits without the three weight arrays; kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 it is the implementation
    if r_e is None:
        return lam * (H[j] - H[jm])
    return lam * (r_e[jp] * H[j] - r_e[j] * H[jm]) * inv_r_c[j]


@overload(_flux_divergence, inline="always", jit_options={"error_model": "numpy"})
def _select_flux_divergence(lam, r_e, inv_r_c, H, j, jm, jp):
    """The plane form where ``r_e`` is None, the axisymmetric one otherwise."""
    if isinstance(r_e, types.NoneType):
        def plane(lam, r_e, inv_r_c, H, j, jm, jp):
            return lam * (H[j] - H[jm])
        return plane

    def axisymmetric(lam, r_e, inv_r_c, H, j, jm, jp):
        return lam * (r_e[jp] * H[j] - r_e[j] * H[jm]) * inv_r_c[j]
    return axisymmetric


def _hoop_source(dt, hoop, j, gc, h):
    """Δt · the hoop pressure source ½ g cosζ h² h/r of cell j (axisymmetric); 0 on a plane
    (``hoop`` None); kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 it is the implementation
    return 0.0 if hoop is None else dt * hoop[j] * 0.5 * gc * h * h


@overload(_hoop_source, inline="always", jit_options={"error_model": "numpy"})
def _select_hoop_source(dt, hoop, j, gc, h):
    """The constant 0 where ``hoop`` is None (a plane: the + 0 that stays keeps the bits of
    the sum, as the zero term did), the hoop term otherwise."""
    if isinstance(hoop, types.NoneType):
        def plane(dt, hoop, j, gc, h):
            return 0.0
        return plane

    def axisymmetric(dt, hoop, j, gc, h):
        return dt * hoop[j] * 0.5 * gc * h * h
    return axisymmetric


@njit(cache=True, inline="always", error_model="numpy")
def _stage_cell(h, q, h0, q0, j, jm, jp, a0, a1, lam, dt, Hh, Hq, gs_c, gc_c, r_e, inv_r_c,
                hoop, neg_tol):
    """The stage values of cell j (its neighbours jm = j − 1, jp = j + 1, of the loop's index
    type): the forward-Euler value he of h (the flux difference; a round-off below zero
    becomes 0) and the Heun combinations hn, qn of h and q, with the gravity g sinζ h and
    hoop pressure sources in q (Eqs. 66–71), before any friction."""
    he = h[j] - _flux_divergence(lam, r_e, inv_r_c, Hh, j, jm, jp)
    qe = (q[j] - _flux_divergence(lam, r_e, inv_r_c, Hq, j, jm, jp)
          + dt * gs_c[j] * h[j] + _hoop_source(dt, hoop, j, gc_c[j], h[j]))
    if he < 0.0 and he > neg_tol:
        he = 0.0  # round-off at a drying front
    return he, a0 * h0[j] + a1 * he, a0 * q0[j] + a1 * qe


@njit(cache=True, inline="always", error_model="numpy")
def _failed(he, hn, qn, neg_tol):
    """Whether a cell fails the stage checks (:func:`_first_failure` names the first)."""
    return (he < neg_tol) | (not hn >= 0.0) | (qn != qn) | (abs(qn) == math.inf)


@borrowing_kernel
def _update_frictionless(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, gs_c, gc_c, r_e, inv_r_c, hoop,
                         h_min, h_out, q_out, bad):
    """:func:`update` without friction (no velocity division: a separate loop, so that
    LLVM vectorises both). The loop takes plain arrays, indexes from a constant start
    (``j = ng + i``: numba then emits no negative-index fix-up and the loop vectorises) and
    only counts failing cells; :func:`_first_failure` finds the first one
    (``docs/contributing.md``, "Loops that vectorise")."""
    ng = NG
    n = h.shape[0] - 2 * ng
    lam = dt / dx
    neg_tol = -1e-9 * h_min
    n_bad = 0
    for i in range(n):
        j = ng + i
        he, hn, qn = _stage_cell(h, q, h0, q0, j, j - 1, j + 1, a0, a1, lam, dt, Hh, Hq,
                                 gs_c, gc_c, r_e, inv_r_c, hoop, neg_tol)
        if not hn > 0.0:
            qn = 0.0  # no momentum without mass (what the friction step gives)
        h_out[j] = hn
        q_out[j] = qn
        if _failed(he, hn, qn, neg_tol):
            n_bad += 1
    if n_bad == 0:
        return OK
    return _first_failure(h, Hh, r_e, inv_r_c, lam, neg_tol, h_out, q_out, bad)


@borrowing_kernel
def _first_failure(h, Hh, r_e, inv_r_c, lam, neg_tol, h_out, q_out, bad):
    """The failure code of the first failing interior cell of a stage update (the cells a
    loop did not visit are empty, and valid), written
    into ``bad[BAD_CELL]``; a stage thickness below round-off is kept in ``h_out`` there
    (the same stage value, recomputed)."""
    ng = NG
    n = h.shape[0] - 2 * ng
    for i in range(n):
        j = ng + i
        he = h[j] - _flux_divergence(lam, r_e, inv_r_c, Hh, j, j - 1, j + 1)
        hn, qn = h_out[j], q_out[j]
        if he < neg_tol:  # a stage value below round-off: positivity lost
            bad[BAD_CELL] = i
            h_out[j] = he
            return NEGATIVE_THICKNESS
        if not hn >= 0.0:
            bad[BAD_CELL] = i
            return NEGATIVE_THICKNESS if hn < 0.0 else NAN_THICKNESS
        if qn != qn or abs(qn) == math.inf:
            bad[BAD_CELL] = i
            return NAN_MOMENTUM
    return OK


@borrowing_kernel
def held_span(h):
    """(first, last): the first and last index where h is not 0 (NaN counts as held);
    (len(h), −1) where there is none."""
    n_tot = h.shape[0]
    for j in range(n_tot):
        if h[j] != 0.0:
            for k in range(n_tot - 1, j - 1, -1):
                if h[k] != 0.0:
                    return j, k
    return n_tot, -1


@borrowing_kernel
def cells_around(first, last, ng, n):
    """The interior cells [j0, j1) within one cell of the cells first … last (indices with
    ghosts); (ng, ng) where last < first (nothing held)."""
    if last < first:
        return ng, ng
    j0 = min(max(first - 1, ng), ng + n)
    return j0, max(min(last + 2, ng + n), j0)


@borrowing_kernel
def occupied_range(h, h0, ng, n):
    """The interior cells [j0, j1) within one cell of a cell (ghosts included) where h or h0
    is not 0 (NaN counts as held, so that a failure is not lost); (ng, ng) where there is
    none. A cell two or more cells from every held one has empty neighbours, zero edge
    values (the minmod slope of an empty cell is 0) and so no flux."""
    a, b = held_span(h)
    a0, b0 = held_span(h0)
    return cells_around(min(a, a0), max(b, b0), ng, n)


@borrowing_kernel
def _zero_outside(j0, j1, h_out, q_out):
    """The interior cells outside [j0, j1) (farther than one cell from any thickness of h
    or h0): no flux reaches them and their result is zero, exactly what the cell loop gives
    them (a dry bed ahead of a front is not visited)."""
    ng = NG
    n = h_out.shape[0] - 2 * ng
    for j in range(ng, j0):
        h_out[j] = 0.0
        q_out[j] = 0.0
    for j in range(j1, ng + n):
        h_out[j] = 0.0
        q_out[j] = 0.0


@borrowing_kernel
def _dry_manning_outside(j0, j1, kf, n_manning, g, h_min):
    """Manning's k of h_min in the interior cells outside [j0, j1), what the first stage's
    cell loop would give their empty cells."""
    ng = NG
    n = kf.shape[0] - 2 * ng
    k_dry = manning_coefficient(0.0, g, n_manning, h_min)
    for j in range(ng, j0):
        kf[j] = k_dry
    for j in range(j1, ng + n):
        kf[j] = k_dry


@borrowing_kernel
def update(h, q, h0, q0, a0, a1, dt, h_out, q_out, w, geo, fr, sch, drain, Hd, Hqd):
    """One stage: U_out = F_{a1 dt}(a0 U0 + a1 (U + dt L(U))) on the interior cells.

    L is the flux difference (fluxes in ``w.Hh``, ``w.Hq``) plus the gravity source
    g sinζ h (Eqs. 68, 71); F_τ the implicit friction step over τ of the law ``fr``,
    applied to the combined stage value: over Δt after the first stage, over Δt/2 after the
    second, for the grain laws (Coulomb, μ(I)) each scaled by the stage input's thickness
    over the combined one (:func:`friction_time`). Friction is thus L-stable (no part of an
    unrelaxed state survives the Heun average: stopped grains are at rest, steady flows are
    fixed points) and the hyperbolic part keeps SSP-RK2. Manning's k(h) is evaluated once
    per step, at the first stage's thickness (``w.kf``), and reused in the second. Returns a
    failure code and writes the first offending cell into ``w.bad[BAD_CELL]``. With ``drain``
    (a fluid on a slope, whose shoreline cells are reconstructed as lakes at rest) the fluxes
    are first limited by the draining time step of the cells they leave
    (:func:`graflow.numerics.well_balance.drained_fluxes`, into the scratch Hd, Hqd; 1, or
    2 on a periodic domain; 0: none).
    """
    dx = geo.dx
    Hh, Hq = _drained(geo, h, w.Hh, w.Hq, dt, dx, drain, Hd, Hqd)
    return _update_law(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w)


@njit(cache=True, inline="always", error_model="numpy")
def _frictionless_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
    """:func:`_update_frictionless` with the arguments of :func:`_update_law`."""
    return _update_frictionless(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo.gs_c, geo.gc_c,
                                geo.r_e, geo.inv_r_c, geo.hoop, sch.h_min, h_out, q_out, w.bad)


@njit(cache=True, inline="always", error_model="numpy")
def _manning_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
    """:func:`_update_manning` with the arguments of :func:`_update_law`."""
    return _update_manning(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo.gs_c, geo.gc_c, geo.r_e,
                           geo.inv_r_c, geo.hoop, geo.u_wall, sch.h_min, sch.gravity,
                           fr.manning_n, h_out, q_out, w.kf, w.bad)


@njit(cache=True, inline="always", error_model="numpy")
def _friction_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
    """:func:`_update_friction` (Coulomb, μ(I)) with the arguments of :func:`_update_law`."""
    return _update_friction(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo.gs_c, geo.gc_c,
                            geo.kappa_c, geo.r_e, geo.inv_r_c, geo.hoop, geo.u_wall, sch.h_min,
                            fr, h_out, q_out, w.bad)


def _calling(loop):
    """An implementation of :func:`_update_law` that calls ``loop``."""
    def impl(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
        return loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w)
    return impl


def _update_law(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
    """The update loop of the law ``fr`` in :func:`update`; kernels only
    (:func:`_select_update_law`)."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    impl = _select_update_law(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w)
    return impl(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w)


@overload(_update_law, inline="always", jit_options={"error_model": "numpy"})
def _select_update_law(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
    """:func:`_update_law` for the record class of ``fr``: a law's record
    (:data:`graflow.numerics.records.FRICTION_RECORDS`) compiles only its own loop, so a run
    compiles one of the three; a plain LayerFriction selects by ``fr.law`` at run time."""
    cls = getattr(fr, "instance_class", None)
    if cls is NoFriction:
        return _calling(_frictionless_loop)
    if cls is ManningFriction:
        return _calling(_manning_loop)
    if cls is not None and issubclass(cls, LayerFriction) and cls is not LayerFriction:
        return _calling(_friction_loop)  # Coulomb, μ(I) and any law of a record class

    def by_code(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out, q_out, w):
        if fr.law == NO_FRICTION:
            return _frictionless_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch,
                                      h_out, q_out, w)
        if fr.law == MANNING:
            return _manning_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out,
                                 q_out, w)
        return _friction_loop(fr, h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, geo, sch, h_out,
                              q_out, w)
    return by_code


@njit(cache=True, inline="always", error_model="numpy")
def _manning_cell(h, q, h0, q0, j, a0, a1, lam, dt, dt_f, Hh, Hq, gs_c, gc_c, r_e, inv_r_c,
                  hoop, u_wall, h_min, g, n_manning, first, h_out, q_out, kf, neg_tol):
    """One cell of :func:`_update_manning`: its stage values, the Manning step over ``dt_f``
    (not scaled by :func:`friction_time`: see there) with k computed into ``kf[j]`` where
    ``first`` (a constant of each of the two loops, which LLVM folds) and read from it
    otherwise; 1 where the cell fails the checks, else 0."""
    he, hn, qn = _stage_cell(h, q, h0, q0, j, j - ONE, j + ONE, a0, a1, lam, dt, Hh, Hq,
                             gs_c, gc_c, r_e, inv_r_c, hoop, neg_tol)
    u_star = qn / hn if hn > 0.0 else 0.0  # the friction acts on the true velocity
    if first:
        kf[j] = manning_coefficient(hn, g, n_manning, h_min)
    # basal friction acts on the velocity relative to the bed (a moving drum wall)
    u_b = _wall_speed(u_wall, j)
    u = manning_velocity(u_star - u_b, dt_f, kf[j]) + u_b
    qn = hn * u
    h_out[j] = hn
    q_out[j] = qn
    return 1 if _failed(he, hn, qn, neg_tol) else 0


@borrowing_kernel
def _update_manning(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, gs_c, gc_c, r_e, inv_r_c, hoop,
                    u_wall, h_min, g, n_manning, h_out, q_out, kf, bad):
    """:func:`update` with Manning's friction (Eq. 71): a loop of its own, without the
    branches of the other laws, indexed with unsigned integers from the occupied range's
    start (numba emits no negative-index fix-up for them, and the loop vectorises) and
    counting failures as :func:`_update_frictionless`. Manning's k is computed in the first
    stage (a0 = 0) from the predictor thickness and kept in ``kf`` for the second: two loops,
    one per kind of stage (:func:`_manning_cell`), so that neither carries the test of the
    stage in its body (one loop with the test ran 1.06–1.12 times slower, docs/numerics.md)."""
    ng = NG
    n = h.shape[0] - 2 * ng
    lam = dt / dx
    dt_f = a1 * dt
    neg_tol = -1e-9 * h_min
    first = a0 == 0.0
    j0, j1 = occupied_range(h, h0, ng, n)
    _zero_outside(j0, j1, h_out, q_out)
    if first:
        _dry_manning_outside(j0, j1, kf, n_manning, g, h_min)
    start = np.uint64(j0)
    n_bad = 0
    if first:
        for i in range(j1 - j0):
            j = start + np.uint64(i)
            n_bad += _manning_cell(h, q, h0, q0, j, a0, a1, lam, dt, dt_f, Hh, Hq, gs_c, gc_c,
                                   r_e, inv_r_c, hoop, u_wall, h_min, g, n_manning, True,
                                   h_out, q_out, kf, neg_tol)
    else:
        for i in range(j1 - j0):
            j = start + np.uint64(i)
            n_bad += _manning_cell(h, q, h0, q0, j, a0, a1, lam, dt, dt_f, Hh, Hq, gs_c, gc_c,
                                   r_e, inv_r_c, hoop, u_wall, h_min, g, n_manning, False,
                                   h_out, q_out, kf, neg_tol)
    if n_bad == 0:
        return OK
    return _first_failure(h, Hh, r_e, inv_r_c, lam, neg_tol, h_out, q_out, bad)


@borrowing_kernel
def _update_friction(h, q, h0, q0, a0, a1, dt, dx, Hh, Hq, gs_c, gc_c, kappa_c, r_e, inv_r_c,
                     hoop, u_wall, h_min, fr, h_out, q_out, bad):
    """:func:`update` with the friction step of the law ``fr`` (Coulomb, μ(I); plain arrays,
    unsigned indices and counted failures, as :func:`_update_manning`)."""
    ng = NG
    n = h.shape[0] - 2 * ng
    lam = dt / dx
    dt_f = a1 * dt
    neg_tol = -1e-9 * h_min
    j0, j1 = occupied_range(h, h0, ng, n)
    _zero_outside(j0, j1, h_out, q_out)
    start = np.uint64(j0)
    n_bad = 0
    for i in range(j1 - j0):
        j = start + np.uint64(i)
        he, hn, qn = _stage_cell(h, q, h0, q0, j, j - ONE, j + ONE, a0, a1, lam, dt, Hh, Hq,
                                 gs_c, gc_c, r_e, inv_r_c, hoop, neg_tol)
        u_star = _friction_velocity(qn, hn, h_min)  # the friction acts on the true velocity
        normal = gc_c[j] + kappa_c[j] * u_star * u_star
        # basal friction acts on the velocity relative to the bed (a moving drum wall)
        u_b = _wall_speed(u_wall, j)
        tau = friction_time(dt_f, h[j], hn, h_min)
        u = _friction(fr, u_star - u_b, hn, tau, normal, h_min) + u_b
        qn = hn * u
        h_out[j] = hn
        q_out[j] = qn
        if _failed(he, hn, qn, neg_tol):
            n_bad += 1
    if n_bad == 0:
        return OK
    return _first_failure(h, Hh, r_e, inv_r_c, lam, neg_tol, h_out, q_out, bad)


@borrowing_kernel
def _gauge_values(h, q, idx, wgt, h_min, gh, gu):
    for s in range(idx.shape[0]):
        i = idx[s]
        w = wgt[s]
        gh[s] = (1.0 - w) * h[i] + w * h[i + 1]
        gu[s] = ((1.0 - w) * desingularised_velocity(h[i], q[i], h_min)
                 + w * desingularised_velocity(h[i + 1], q[i + 1], h_min))


@njit(cache=True, inline="always", error_model="numpy")
def _plain_edges(h, q, w, sch, a, b):
    """The plain reconstruction (Eqs. 72–76) of the cells a + 1 … b − 2 into ``w``."""
    reconstruct(h[a:b], q[a:b], sch.limiter_theta, w.hl[a:b], w.hr[a:b], w.ql[a:b],
                w.qr[a:b], w.speed[a:b])


@njit(cache=True, inline="always", error_model="numpy")
def _balanced_edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1):
    """The reconstruction of the cells c0 … c1 − 1 of :func:`_fluxes_of` on a bed whose
    inclination varies (``n_var`` > 0) or for a fluid on a slope (``shore``):
    :func:`graflow.numerics.well_balance.reconstruct_balanced`; else the plain one."""
    a, b = c0 - 1, c1 + 1
    hl, hr, ql, qr = w.hl, w.hr, w.ql, w.qr
    if n_var > 0 or shore:
        reconstruct_balanced(h[a:b], q[a:b], sch.limiter_theta, wb[:, a:b], var_idx,
                             n_var, a, geo.gs_c[a:b], geo.gc_e[a:], geo.dx, shore,
                             hl[a:b], hr[a:b], ql[a:b], qr[a:b], w.speed[a:b])
        if geo.left == PERIODIC:
            # the boundary ghosts take their images' edges (the bed coefficients of a
            # ghost are not its image's), so that both ends see one face
            n = h.shape[0] - 2 * NG
            for g, img in ((NG - 1, NG + n - 1), (NG + n, NG)):
                if c0 <= g < c1 and c0 <= img < c1:
                    hl[g], hr[g], ql[g], qr[g] = hl[img], hr[img], ql[img], qr[img]
    else:
        _plain_edges(h, q, w, sch, a, b)


def _wall_speed(u_wall, j):
    """The bed's velocity along itself at cell j [m s-1]: ``u_wall[j]``, or 0 where the
    binding found the bed still and handed None (:func:`graflow.binding.bed_geometry`);
    kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 it is the implementation
    return 0.0 if u_wall is None else u_wall[j]


@overload(_wall_speed, inline="always", jit_options={"error_model": "numpy"})
def _select_wall_speed(u_wall, j):
    """A still bed (``u_wall`` None) compiles the constant 0: the friction loops then read no
    array of zeros (u* − 0 folds away; the + 0 that stays keeps the result's bits, −0 → +0,
    as before)."""
    if isinstance(u_wall, types.NoneType):
        def still(u_wall, j):
            return 0.0
        return still

    def moving(u_wall, j):
        return u_wall[j]
    return moving


def _edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1):
    """The edge values of :func:`_fluxes_of` for the bed record ``geo``; kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    impl = _select_edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1)
    return impl(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1)


@overload(_edges, inline="always", jit_options={"error_model": "numpy"})
def _select_edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1):
    """A :class:`graflow.numerics.records.PlainBed` compiles the plain reconstruction only;
    any other bed record :func:`_balanced_edges`."""
    if getattr(geo, "instance_class", None) is PlainBed:
        def plain(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1):
            _plain_edges(h, q, w, sch, c0 - 1, c1 + 1)
        return plain

    def balanced(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1):
        _balanced_edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1)
    return balanced


def _bed_setup(geo, sch, wb, var_idx):
    """``(n_var, shore)`` of the bed record ``geo`` for :func:`advance`; kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    impl = _select_bed_setup(geo, sch, wb, var_idx)
    return impl(geo, sch, wb, var_idx)


@overload(_bed_setup, inline="always", jit_options={"error_model": "numpy"})
def _select_bed_setup(geo, sch, wb, var_idx):
    """On a :class:`graflow.numerics.records.PlainBed` no cell varies and no shoreline is
    balanced (the binding has checked it); on any other bed record
    :func:`graflow.numerics.well_balance.bed_coefficients` fills ``wb`` and ``var_idx`` and
    a fluid on a slope (not periodic: no rest state with a shoreline there, and its ghosts
    would need the shoreline rule mirrored) has shorelines."""
    if getattr(geo, "instance_class", None) is PlainBed:
        def plain(geo, sch, wb, var_idx):
            return np.int64(0), False
        return plain

    def scanned(geo, sch, wb, var_idx):
        fluid = not sch.static_faces and geo.left != PERIODIC
        n_var, sloped = bed_coefficients(geo.gs_c, geo.gc_e, geo.dx, fluid, wb, var_idx)
        return n_var, sloped and fluid
    return scanned


def _drained(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd):
    """The fluxes :func:`update` applies, for the bed record ``geo``; kernels only."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    impl = _select_drained(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd)
    return impl(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd)


@overload(_drained, inline="always", jit_options={"error_model": "numpy"})
def _select_drained(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd):
    """On a :class:`graflow.numerics.records.PlainBed` the fluxes as they are; on any
    other bed record, with ``drain``, the fluxes limited by the draining time step
    (:func:`graflow.numerics.well_balance.drained_fluxes`, into Hd, Hqd)."""
    if getattr(geo, "instance_class", None) is PlainBed:
        def plain(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd):
            return Hh, Hq
        return plain

    def draining(geo, h, Hh, Hq, dt, dx, drain, Hd, Hqd):
        if drain > 0:
            drained_fluxes(h, Hh, Hq, dt, dx, drain == 2, Hd, Hqd)
            return Hd, Hqd
        return Hh, Hq
    return draining


@borrowing_kernel
def _fluxes_of(h, q, w, geo, sch, wb, var_idx, n_var, shore):
    """Ghosts, reconstruction and fluxes (into ``w``) of the state (h, q); returns the
    largest face speed. On a bed whose inclination varies (``n_var`` cells ``var_idx``) or
    for a fluid on a slope (``shore``) the reconstruction is
    :func:`graflow.numerics.well_balance.reconstruct_balanced` (rest states exact, the
    shorelines of a lake included), otherwise the plain one (Eqs. 72–76)."""
    left, right = geo.left, geo.right
    hl, hr, ql, qr, speed = w.hl, w.hr, w.ql, w.qr, w.speed
    fill_ghosts(h, q, left, right, geo.wall_offset_left, geo.wall_offset_right)
    # only the cells next to a held thickness (ghosts included) have edges and faces other
    # than zero: reconstruct those cells and flux those faces (views of the cells
    # c0 − 1 … c1, whose inner cells are c0 … c1 − 1)
    n_tot = h.shape[0]
    first, last = held_span(h)
    c0, c1 = max(first - 1, 1), min(last + 2, n_tot - 1)
    if c1 > c0:
        _edges(geo, h, q, w, sch, wb, var_idx, n_var, shore, c0, c1)
    fluxes(hl, hr, ql, qr, geo.gc_e, sch.h_min, sch.static_faces, left, right, w.Hh, w.Hq,
           speed, max(first - 1, NG - 1), min(last + 1, n_tot - NG), sch.flux)
    return max_speed(speed, n_tot - 2 * NG)


@njit(cache=True, inline="always", error_model="numpy")
def _first_stage(s, w, geo, fr, sch, dt, drain, Hd, Hqd, fl, up):
    """The first forward-Euler stage into (h1, q1), redone with the same fluxes over Δt/2,
    at most max_step_halvings times, while it goes negative (a Courant number above 1/2 can
    empty a cell beyond what it holds: positivity needs Cr <= 1/2 per Euler stage); returns
    ``(code, dt)``."""
    halvings = 0
    while True:  # one call site of update (each passes every record: compile time)
        code = up(s.h, s.q, s.h, s.q, 0.0, 1.0, dt, w.h1, w.q1, w, geo, fr, sch, drain,
                      Hd, Hqd)
        if code != NEGATIVE_THICKNESS or halvings >= sch.max_step_halvings:
            return code, dt
        halvings += 1
        dt *= 0.5


@njit(cache=True, inline="always", error_model="numpy")
def _stages(s, w, geo, fr, sch, t, t_end, a, dt, wb, var_idx, n_var, shore, drain, Hd, Hqd,
            fl, up):
    """The Runge–Kutta stages of one step from the state ``s``, whose fluxes are in w.Hh,
    w.Hq (Eq. 105).

    ``sch.stages`` = 1 (forward Euler), 2 (SSP-RK2, Heun) or 3 (SSP-RK3, Shu & Osher 1988).
    Returns ``(code, dt, out)``: the result is in (h1, q1) when ``out`` is 1, in (h2, q2)
    when it is 2; ``dt`` is the step taken (a first stage that goes negative is redone with
    the same fluxes over Δt/2; a step whose second stage is faster than its first is
    shortened to the later speed, see the module notes)."""
    h, q, dx, stages, bad = s.h, s.q, geo.dx, sch.stages, w.bad
    code, dt = _first_stage(s, w, geo, fr, sch, dt, drain, Hd, Hqd, fl, up)
    if code != OK or stages == 1:
        bad[BAD_BUFFER] = 1
        return code, dt, 1
    retries = 0
    while True:
        a2 = fl(w.h1, w.q1, w, geo, sch, wb, var_idx, n_var, shore)
        if not (a2 * dt > POSITIVITY_CFL * dx * SPEED_TOL and a2 > a * SPEED_TOL
                and retries < 8):
            break
        retries += 1
        # the second stage is faster than the first allowed for: positivity (Cr <= 1/2
        # per Euler stage) would be lost; redo the step with the second stage's speed
        a = a2
        dt = min(t_end - t, min(sch.courant, POSITIVITY_CFL) * dx / a2)
        fl(h, q, w, geo, sch, wb, var_idx, n_var, shore)
        code = up(h, q, h, q, 0.0, 1.0, dt, w.h1, w.q1, w, geo, fr, sch, drain, Hd, Hqd)
        if code != OK:
            bad[BAD_BUFFER] = 1
            return code, dt, 1
    # the later stages: (h2, q2) from (h1, q1) (SSP-RK2: ½, ½; SSP-RK3: ¾, ¼), then, for
    # SSP-RK3, (h1, q1) from (h2, q2) (⅓, ⅔) after the fluxes of (h2, q2); one call site of
    # update for both
    hs, qs, hd, qd, out = w.h1, w.q1, w.h2, w.q2, 2
    for k in range(2, stages + 1):
        if k == 3:
            fl(w.h2, w.q2, w, geo, sch, wb, var_idx, n_var, shore)
            hs, qs, hd, qd, out = w.h2, w.q2, w.h1, w.q1, 1
        b0, b1 = ((0.5, 0.5) if stages == 2
                  else ((0.75, 0.25) if k == 2 else (1.0 / 3.0, 2.0 / 3.0)))
        code = up(hs, qs, h, q, b0, b1, dt, hd, qd, w, geo, fr, sch, drain, Hd, Hqd)
        if code != OK:
            break
    bad[BAD_BUFFER] = out
    return code, dt, out


@njit(cache=True, inline="always", error_model="numpy")
def _gauges_at_start(s, geo, sch, gauges, t, g_next):
    """Sample the stations at ``t`` into (h0, u0) and record every sampling time ≤ t not
    yet recorded; returns the next sampling index."""
    n_g = gauges.times.shape[0]
    fill_ghosts(s.h, s.q, geo.left, geo.right, geo.wall_offset_left, geo.wall_offset_right)
    _gauge_values(s.h, s.q, gauges.idx, gauges.wgt, sch.h_min, gauges.h0, gauges.u0)
    while g_next < n_g and gauges.times[g_next] <= t:
        for st in range(gauges.idx.shape[0]):
            gauges.h[st, g_next] = gauges.h0[st]
            gauges.u[st, g_next] = gauges.u0[st]
        g_next += 1
    return g_next


@njit(cache=True, inline="always", error_model="numpy")
def _gauges_after_step(s, geo, sch, gauges, t, t_new, g_next):
    """After a step from t to t_new: record every sampling time in (t, t_new] by linear
    interpolation in time between the samples before (h0, u0) and after (h1, u1) the step,
    and keep the new sample as the next step's start; returns the next sampling index."""
    n_g = gauges.times.shape[0]
    times, g_h, g_u = gauges.times, gauges.h, gauges.u
    gh0, gu0, gh1, gu1 = gauges.h0, gauges.u0, gauges.h1, gauges.u1
    if g_next < n_g and times[g_next] <= t_new:
        fill_ghosts(s.h, s.q, geo.left, geo.right, geo.wall_offset_left,
                    geo.wall_offset_right)
        _gauge_values(s.h, s.q, gauges.idx, gauges.wgt, sch.h_min, gh1, gu1)
        while g_next < n_g and times[g_next] <= t_new:
            s_w = (times[g_next] - t) / (t_new - t)
            for st in range(gauges.idx.shape[0]):
                g_h[st, g_next] = (1.0 - s_w) * gh0[st] + s_w * gh1[st]
                g_u[st, g_next] = (1.0 - s_w) * gu0[st] + s_w * gu1[st]
            g_next += 1
        for st in range(gauges.idx.shape[0]):
            gh0[st] = gh1[st]
            gu0[st] = gu1[st]
    elif n_g > 0 and g_next < n_g:
        fill_ghosts(s.h, s.q, geo.left, geo.right, geo.wall_offset_left,
                    geo.wall_offset_right)
        _gauge_values(s.h, s.q, gauges.idx, gauges.wgt, sch.h_min, gh0, gu0)
    return g_next


@njit(cache=True, error_model="numpy")
def advance(s, w, geo, fr, sch, gauges, t, t_end, max_steps, g_next, fl, up):
    """Advance the state ``s`` (:class:`graflow.numerics.records.LayerState`) in place from
    ``t`` towards ``t_end`` by at most ``max_steps`` steps of the ``sch.stages``-stage SSP
    Runge–Kutta method (1, 2 or 3), with the work arrays ``w``, the bed ``geo``, the basal
    friction ``fr``, the scheme ``sch`` and the gauge buffers ``gauges``
    (:mod:`graflow.numerics.records`). ``fl`` and ``up`` are :func:`_fluxes_of` and
    :func:`update`, taken as first-class functions (:mod:`graflow.numerics.layer_loop`:
    the time loop compiles from their signatures, without their code).

    Returns ``(t, steps, code, g_next)``; on failure ``s`` keeps the last good state, ``t``
    is its time, ``w.bad[BAD_CELL]`` the offending cell and ``w.bad[BAD_BUFFER]`` the buffer
    holding its values (1: h1, q1; 2: h2, q2). A step one of whose stages goes negative is
    redone whole with Δt/2, at most max_step_halvings times, before the run stops.
    """
    h, q, dx = s.h, s.q, geo.dx
    ng = NG
    n = h.shape[0] - 2 * ng
    steps = 0
    code = OK
    # the bed's rest-profile coefficients (graflow.numerics.well_balance), once per call
    wb = np.empty((N_WB, h.shape[0]))
    var_idx = np.empty(h.shape[0], dtype=np.int64)
    # a fluid's shorelines on a slope (not on a periodic domain, which has no rest state
    # with a shoreline on a slope and whose ghosts would need the shoreline rule mirrored)
    n_var, shore = _bed_setup(geo, sch, wb, var_idx)
    drain = 1 if shore else 0
    Hd = np.empty_like(w.Hh)
    Hqd = np.empty_like(w.Hq)
    if gauges.times.shape[0] > 0:
        g_next = _gauges_at_start(s, geo, sch, gauges, t, g_next)
    while t < t_end and steps < max_steps:
        halvings = 0
        dt = t_end - t
        while True:  # one call site of _stages, which is inlined, and of _fluxes_of
            a = fl(h, q, w, geo, sch, wb, var_idx, n_var, shore)
            if halvings == 0 and a > 0.0:
                dt = min(dt, sch.courant * dx / a)
                if t + dt > t_end - 1e-12 * dt:
                    dt = t_end - t
            code, dt, out = _stages(s, w, geo, fr, sch, t, t_end, a, dt, wb, var_idx, n_var,
                                    shore, drain, Hd, Hqd, fl, up)
            if code != NEGATIVE_THICKNESS or halvings >= sch.max_step_halvings:
                break
            halvings += 1  # a later stage went negative: the whole step over Δt/2
            dt *= 0.5
        if code != OK:
            break
        if out == 1:
            h1, q1 = w.h1, w.q1
            for i in range(n):  # from a constant start (vectorises)
                h[ng + i] = h1[ng + i]
                q[ng + i] = q1[ng + i]
        else:
            h2, q2 = w.h2, w.q2
            for i in range(n):  # from a constant start (vectorises)
                h[ng + i] = h2[ng + i]
                q[ng + i] = q2[ng + i]
        t_new = t + dt if dt < t_end - t else t_end
        steps += 1
        g_next = _gauges_after_step(s, geo, sch, gauges, t, t_new, g_next)
        t = t_new
    fill_ghosts(h, q, geo.left, geo.right, geo.wall_offset_left, geo.wall_offset_right)
    return t, steps, code, g_next
