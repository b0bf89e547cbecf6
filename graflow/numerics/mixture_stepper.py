"""SSP Runge–Kutta time stepping (forward Euler, SSP-RK2, SSP-RK3) of the two-phase,
two-layer state (8 rows, see :mod:`graflow.numerics.multilayer`), sources split per stage as
in :mod:`graflow.numerics.stepper`.

Per stage and cell: the flux difference, gravity g sinζ on every layer and phase, and the
non-conservative products of Eqs. 48–49, 57–59 (layered interplay: −h^g g cosζ ∂x h^m,
−h^m g ∂x(h^g φ^g cosζ), −h^pf g cosζ ∂x h^m, −h^m φ^f g ∂x(h^pf cosζ),
−γ h^m φ^s g ∂x(h^pf cosζ); phased interplay: ½ γ (h^m)² g cosζ ∂x φ^s and
½ (h^m)² g cosζ ∂x φ^f), gradients by the generalised minmod limiter; then the source steps
of :mod:`graflow.numerics.mixture_sources`. The non-conservative products of a layer thinner
than h_min and the dilatancy of a mixture thinner than max(h_min, d) are off; fluxes,
gravity, drag and friction act on every layer.
"""

import math

import numpy as np
from numba import njit
from numba.extending import overload

from graflow.jit import borrowing_kernel
from graflow.numerics.boundary import NG
from graflow.numerics.records import PlainStackBed
from graflow.numerics.multilayer import (N_FX, NPAIR, W_G_P, ZEROED, fill_ghosts_stack,
                                        fluxes_stack, reconstruct_stack)
from graflow.numerics.reconstruction import desingularised_velocity, limited_difference
from graflow.numerics.rows import (BAD_BUFFER, BAD_CELL, BAD_ROW, EMPTY, GEO_HOOP, GEO_INV_R,
                                   GEO_R_FACE, GEO_U_WALL, HF, HG, HS, HW, OVER_SATURATED,
                                   PURE_FLUID, PURE_GRAINS, QF, QG, QS, QW, ROWS, SATURATED,
                                   UNDER_SATURATED)
from graflow.numerics.well_balance import N_WB, bed_coefficients
from graflow.numerics.mixture_sources import (COULOMB, COUPLED, FIXED_LOAD, bed_pressure,
                                              buoyant_weight, cap_packing,
                                              dilatancy_relaxation,
                                              friction_after_basal, friction_before_basal,
                                              fill_film_pores, mass_transfer, mix_pure_layers,
                                              move_to_fraction,
                                              settle_dilute_mixture)
from graflow.physics.coupled_friction import coupled_mu_iv_speeds
from graflow.physics.friction import manning_coefficient
from graflow.physics.mixture import mu_iv_velocities

OK, NEGATIVE_THICKNESS, NAN_THICKNESS, NAN_MOMENTUM = 0, 1, 2, 3
# rows of the per-cell scratch ``kf`` of update_stack: the Manning coefficients of the fluid
# layer and of the mixture fluid (kept from the first stage), then the batch of cells whose
# μ(Iv) basal friction is solved together: cell index, the solve's inputs and output, and
# the velocities, drag share and locking that friction_after_basal needs
KF_FLUID, KF_MIX = 0, 1
B_CELL, B_U, B_LOAD, B_CV, B_OUT, B_UG, B_UF, B_UW, B_SHARE, B_LOCKED, B_US = range(2, 13)
# then the batch of cells whose basal friction takes the contact pressure at the new speed
# (mode COUPLED of friction_before_basal): cell index, the signed velocity relative to the
# bed, the solve's inputs (physics.coupled_friction.coupled_mu_iv_speeds), its scratch and
# output, and what friction_after_basal needs
(C_CELL, C_U, C_W, C_ADT, C_X0, C_E1, C_K2Q, C_Q, C_PHI, C_SHEAR, C_S, C_LO, C_HI, C_STATE,
 C_OUT, C_PHI1, C_UG, C_UF, C_UW, C_SHARE, C_LOCKED, C_US) = range(13, 35)
# the time each batch entry's stiff sources act for (stepper.friction_time of its cell)
B_DT, C_DT = 35, 36
N_KF = 37
assert (B_UF, B_UW, B_SHARE, B_LOCKED, B_US) == tuple(range(B_UG + 1, B_UG + 6))
assert (C_UF, C_UW, C_SHARE, C_LOCKED, C_US) == tuple(range(C_UG + 1, C_UG + 6))
from graflow.numerics.stepper import (POSITIVITY_CFL, SPEED_TOL, friction_time,  # noqa: E402
                                      cells_around)


@njit(cache=True, inline="always", error_model="numpy")
def _vel(h, q):
    return q / h if h > 0.0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _phi_s(U, j):
    """φ^s of cell j's mixture, −1 where it holds none (the caller substitutes its own)."""
    hm = U[HS, j] + U[HW, j]
    return U[HS, j] / hm if hm > 0.0 else -1.0


@njit(cache=True, inline="always", error_model="numpy")
def _finite_and_non_negative(V, j):
    """Cheap screen of a cell's 8 rows: all finite and all thicknesses ≥ 0 (NaN and ±inf
    propagate into the sum; a sum that overflows only sends the cell to the full check)."""
    total = 0.0
    for r in range(ROWS):
        total += V[r, j]
    thinnest = min(min(V[HG, j], V[HF, j]), min(V[HS, j], V[HW, j]))
    return total - total == 0.0 and thinnest >= 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _holds(U, j):
    """Whether cell j of U holds a thickness in any pair (NaN counts as held)."""
    return U[HG, j] != 0.0 or U[HF, j] != 0.0 or U[HS, j] != 0.0 or U[HW, j] != 0.0


@borrowing_kernel
def _held_span_stack(U):
    """(first, last) index (ghosts included) where any pair of U holds a thickness;
    ``(n_tot, −1)`` where none does: :func:`graflow.numerics.stepper.held_span` of each
    pair, joined, in one scan from each end (a pair absent from the whole domain costs no
    scan of its own)."""
    n_tot = U.shape[1]
    for j in range(n_tot):
        if _holds(U, j):
            for k in range(n_tot - 1, j - 1, -1):
                if _holds(U, k):
                    return j, k
    return n_tot, -1


@borrowing_kernel
def _occupied_range(U, U0, ng, n):
    """The interior cells [j0, j1) within one cell of a cell (ghosts included) where U or U0
    holds a thickness (as :func:`graflow.numerics.stepper.occupied_range`); (ng, ng) where
    there is none."""
    a, b = _held_span_stack(U)
    a0, b0 = _held_span_stack(U0)
    return cells_around(min(a, a0), max(b, b0), ng, n)


@njit(cache=True, inline="always", error_model="numpy")
def _keep_for_after_basal(kf, row, k, ug, uf, uw, share, locked, us_lower):
    """Store what friction_after_basal needs for batch entry k in the six rows of kf from
    ``row`` (B_UG … B_US or C_UG … C_US: velocities, drag share, locking, the mixture
    grains' own velocity)."""
    kf[row, k] = ug
    kf[row + 1, k] = uf
    kf[row + 2, k] = uw
    kf[row + 3, k] = share
    kf[row + 4, k] = 1.0 if locked else 0.0
    kf[row + 5, k] = us_lower


@njit(cache=True, inline="always", error_model="numpy")
def _keep_feedback(kf, k, u_rel, feedback, p):
    """Store in the rows C_* of kf, for coupled entry k, what the solve takes besides what the
    cell loop stores itself: w = |u_rel| and the cell's feedback coefficients
    (mixture_sources.feedback_coefficients, as _needs_coupled_solve computed them)."""
    phi, e1, q, shear = feedback
    kf[C_W, k] = abs(u_rel)
    kf[C_E1, k] = e1
    kf[C_K2Q, k] = p.k2 * q
    kf[C_Q, k] = q
    kf[C_PHI, k] = phi
    kf[C_SHEAR, k] = shear


@njit(cache=True, inline="always", error_model="numpy")
def _finish_batch_entry(Uout, e, j, kf, row, k, us_rel, phi0, phi1, dt, gc_c, kappa_c, geo,
                        manning, p):
    """The end of the friction of batch entry k (cell j, its state before the basal friction
    in ``Uout``) once its mixture grains' velocity relative to the bed ``us_rel`` is solved:
    friction_after_basal with what the five rows of kf from ``row`` keep
    (:func:`_keep_for_after_basal`), then the dilatancy relaxation: to φ^s = ``phi1`` where
    it differs from ``phi0`` (the coupled solve's own), by dilatancy_relaxation on the new
    velocity where ``phi1`` < 0; the result back into ``Uout``."""
    for r in range(ROWS):
        e[r] = Uout[r, j]
    u_wall = geo[GEO_U_WALL, j]
    was_locked = kf[row + 4, k] > 0.5
    locked = friction_after_basal(e, dt, gc_c[j], kappa_c[j], kf[row, k], kf[row + 1, k],
                                  us_rel + u_wall, kf[row + 2, k], kf[row + 3, k], was_locked,
                                  kf[row + 5, k], kf[KF_FLUID, j] if manning else 0.0,
                                  u_wall, p)
    if was_locked and not locked:
        phi1 = -1.0  # the solve's φ^s was that of the locked pair: relax at the new speed
    if phi1 < 0.0:
        dilatancy_relaxation(e, dt, gc_c[j], kappa_c[j], u_wall, p)
    elif phi1 != phi0:  # phi0 = h^s/(h^s + h^w) of the cell as it is (the solve's)
        move_to_fraction(e, phi0, phi1, p.phi_g)
    for r in range(ROWS):
        Uout[r, j] = e[r]


@borrowing_kernel
def _coupled_batch(Uout, kf, count, gc_c, kappa_c, geo, manning, p, e):
    """The basal friction of the ``count`` cells of mode COUPLED stored in the rows C_* of
    ``kf`` (their state before it in ``Uout``), solved together
    (physics.coupled_friction.coupled_mu_iv_speeds), then the rest of their friction and
    their dilatancy relaxation to the φ^s the solve found at the new speed (what
    dilatancy_relaxation gives, but for the curvature part of the load, which the solve takes
    at the velocities before the friction)."""
    coulomb = int(p.mix_law) == COULOMB
    # Coulomb: μ = tanδ without rate terms (μ1 = μ2 = tanδ, no I0)
    mu1 = p.mix_tan_delta if coulomb else p.mix_mu1
    coupled_mu_iv_speeds(kf[C_W], kf[C_ADT], kf[C_X0], kf[C_E1], kf[C_K2Q], kf[C_Q],
                         kf[C_PHI], kf[C_SHEAR], p.k3, p.phi_c, p.phi_lo, mu1,
                         mu1 if coulomb else p.mix_mu2, p.mix_i0,
                         0.0 if coulomb else 1.0, p.phi_max, kf[C_DT], kf[C_S], kf[C_LO],
                         kf[C_HI], kf[C_STATE], kf[C_OUT], kf[C_PHI1], count)
    for k in range(count):
        # the dilatancy relaxation at the new speed: the solve's (the φ^s its friction
        # pressure took, as dilatancy_relaxation would give it on a bed without curvature)
        _finish_batch_entry(Uout, e, int(kf[C_CELL, k]), kf, C_UG, k,
                            math.copysign(kf[C_OUT, k], kf[C_U, k]), kf[C_PHI, k],
                            kf[C_PHI1, k], kf[C_DT, k], gc_c, kappa_c, geo, manning, p)


@borrowing_kernel
def _fixed_load_batch(Uout, kf, count, gc_c, kappa_c, geo, manning, p, e):
    """The μ(Iv) basal friction at the fixed load (Eq. 86) of the ``count`` cells stored in
    the rows B_* of ``kf`` (their state before it in ``Uout``), solved together
    (physics.mixture.mu_iv_velocities), then the rest of their friction and their dilatancy
    relaxation on the new velocity (a dilating cell whose pore-pressure feedback is
    negligible is in this batch too)."""
    mu_iv_velocities(kf[B_U], kf[B_DT], kf[B_LOAD], kf[B_CV], p.mix_mu1, p.mix_mu2,
                     p.mix_i0, p.phi_c, kf[B_OUT], count)
    for k in range(count):
        # the dilatancy relaxation on the new velocity (phi1 < 0: dilatancy_relaxation)
        _finish_batch_entry(Uout, e, int(kf[B_CELL, k]), kf, B_UG, k, kf[B_OUT, k], -1.0,
                            -1.0, kf[B_DT, k], gc_c, kappa_c, geo, manning, p)


@njit(cache=True, inline="always", error_model="numpy")
def _flux_difference(U, H, j, lam, geo, e):
    """e = U_j − Δt/Δx (r_{j+½} H_{j+½} − r_{j−½} H_{j−½}) / r_j on all 8 rows: the
    conservative part of the forward-Euler stage (Eqs. 66–78; r = 1 on a plane)."""
    w_out, w_in, inv_r = geo[GEO_R_FACE, j + 1], geo[GEO_R_FACE, j], geo[GEO_INV_R, j]
    for r in range(ROWS):
        e[r] = U[r, j] - lam * (w_out * H[r, j] - w_in * H[r, j - 1]) * inv_r


@njit(cache=True, inline="always", error_model="numpy")
def _gravity(e, hg, hf, hs, hw, gs, gc, hoop_weight, dt):
    """The axisymmetric hoop pressure source ½ g cosζ h (layer total) h / r (graflow.grid)
    and gravity along the bed g sinζ h of every layer and phase (Eqs. 48–50, 57–59, 64–65,
    68, 71), over dt."""
    hm = hs + hw
    hoop = dt * hoop_weight * 0.5 * gc
    e[QG] += hoop * hg * hg
    e[QF] += hoop * hf * hf
    e[QS] += hoop * hm * hs
    e[QW] += hoop * hm * hw
    e[QG] += dt * gs * hg
    e[QF] += dt * gs * hf
    e[QS] += dt * gs * hs
    e[QW] += dt * gs * hw


@njit(cache=True, inline="always", error_model="numpy")
def _phased_interplay(e, hm, gc, dphi, gamma, dt):
    """The phased interplay of the mixture over dt: ½ γ (h^m)² g cosζ ∂x φ^s on the grains
    and −½ (h^m)² g cosζ ∂x φ^s = ½ (h^m)² g cosζ ∂x φ^f on the fluid (Eqs. 49–50,
    58–59, 64–65)."""
    e[QS] += dt * 0.5 * gamma * hm * hm * gc * dphi
    e[QW] -= dt * 0.5 * hm * hm * gc * dphi


@njit(cache=True, inline="always", error_model="numpy")
def _layered_interplay(U, UL, UR, j, e, gc_c, theta, inv_dx, dt, h_min, phi_g, gamma):
    """The layered interplay over dt where an upper layer is thicker than h_min (Eqs. 48–49,
    57–59): the grain layer −h^g g cosζ ∂x h^m and, on the mixture grains,
    −h^m φ^g ∂x(h^g g cosζ); the fluid layer −h^pf g cosζ ∂x h^m and, on the mixture,
    −h^m φ^f ∂x(h^pf g cosζ) and −γ h^m φ^s ∂x(h^pf g cosζ). ∂x h^m from the cell's edge
    values, the loads' gradients by the generalised minmod limiter."""
    hg, hf, hs, hw = U[HG, j], U[HF, j], U[HS, j], U[HW, j]
    hm = hs + hw
    gc = gc_c[j]
    if hg > h_min or hf > h_min:
        dhm = (UR[HS, j] + UR[HW, j] - UL[HS, j] - UL[HW, j]) * inv_dx
    if hg > h_min:
        e[QG] -= dt * hg * gc * dhm
        dload = limited_difference(U[HG, j - 1] * gc_c[j - 1], hg * gc,
                                   U[HG, j + 1] * gc_c[j + 1], theta) * inv_dx
        e[QS] -= dt * hm * phi_g * dload
    if hf > h_min:
        e[QF] -= dt * hf * gc * dhm
        dload = limited_difference(U[HF, j - 1] * gc_c[j - 1], hf * gc,
                                   U[HF, j + 1] * gc_c[j + 1], theta) * inv_dx
        e[QW] -= dt * hw * dload
        e[QS] -= dt * gamma * hs * dload


@njit(cache=True, inline="always", error_model="numpy")
def _screen_euler_stage(e, j, code, neg_tol, bad, neg_value):
    """Thicknesses of the forward-Euler value within round-off below 0 become 0; the first
    one below that (in the first failing cell) sets NEGATIVE_THICKNESS, its cell and row in
    ``bad`` and its value (reported in Uout, the diagnostic); returns ``(code, neg_value)``."""
    for r in range(0, ROWS, 2):
        if e[r] < 0.0:
            if e[r] > neg_tol:
                e[r] = 0.0
            elif code == OK:
                code = NEGATIVE_THICKNESS
                bad[BAD_CELL] = j - NG
                bad[BAD_ROW] = r
                neg_value = e[r]
    return code, neg_value


@njit(cache=True, inline="always", error_model="numpy")
def _stiff_time(dt_f, held_in, grains, held, h_min):
    """The time the stiff sources of a cell act for: a1 Δt (``dt_f``) blended by the pure
    grain layer's share of the cell's volume (``grains`` over ``held``) with the weighted
    time of the single-medium grain laws (stepper.friction_time: a1 Δt × the volume the
    stage's fluxes and gravity were evaluated at, ``held_in``, over the combined one,
    ``held``). A cell of pure grains takes the single path's time and one of pure fluid a1 Δt
    (the single path does not weight Manning), so that one medium gives the single paths'
    numbers (the degeneracy tests); a mixture keeps a1 Δt, where weighting its coupled drag,
    friction and dilatancy made the Δt orders of the columns and cases no better and some
    worse (docs/two-phase.md, Section 6); between them the share moves the time
    continuously, so a vanishing film of either kind changes the run continuously."""
    if grains == 0.0:
        return dt_f
    weighted = friction_time(dt_f, held_in, held, h_min)
    if grains == held:
        return weighted
    return dt_f + (grains / held) * (weighted - dt_f)


@njit(cache=True, inline="always", error_model="numpy")
def _stiff_sources(e, j, a0, dt_f, gc, kappa, u_wall, p, kf, manning, batch, coupled):
    """The stiff source sequence over a1 Δt on the combined stage value e of cell j:
    settling of a grain-free mixture, pore filling (of pure grains and of a sub-grain film),
    φ^s ≤ φ_max, then the friction and drag
    (inter-layer Eqs. 48–49, 57–59; basal Eqs. 49/64, 86, 87; drag Eqs. 6–7) and the
    dilatancy relaxation (Eqs. 72–80). Manning's k is taken in the first stage and kept.
    A cell whose μ(Iv) basal friction is left to a batch solve is stored in the rows B_*
    (fixed load) or C_* (contact pressure at the new speed) of kf; returns the batch sizes
    ``(batch, coupled)``."""
    h_min = p.h_min
    settle_dilute_mixture(e, p.phi_settle, p.phi_g)
    mix_pure_layers(e, p.phi_g)
    fill_film_pores(e, p)
    cap_packing(e, p)
    p_b = buoyant_weight(e, gc, p)
    if a0 == 0.0 and manning:  # Manning's k from the first stage, kept
        kf[KF_FLUID, j] = (manning_coefficient(e[HF], p.gravity, p.manning_n, h_min)
                           if e[HF] > 0.0 else 0.0)
        hm_e = e[HS] + e[HW]
        kf[KF_MIX, j] = (manning_coefficient(hm_e, p.gravity, p.manning_n, h_min)
                         if hm_e > 0.0 else 0.0)
    k_fluid = kf[KF_FLUID, j] if manning else 0.0
    k_mix = kf[KF_MIX, j] if manning else 0.0
    ug, uf, us, uw, share, locked, mode, u_rel, load_m, c_v, x0, a_dt, us_lower, feedback = (
        friction_before_basal(e, dt_f, gc, kappa, p_b, k_fluid, k_mix, u_wall, p))
    if mode == FIXED_LOAD:  # the μ(Iv) basal friction: solved for all such cells at once
        kf[B_CELL, batch] = j
        kf[B_U, batch] = u_rel
        kf[B_LOAD, batch] = load_m
        kf[B_CV, batch] = c_v
        kf[B_DT, batch] = dt_f
        _keep_for_after_basal(kf, B_UG, batch, ug, uf, uw, share, locked, us_lower)
        batch += 1
    elif mode == COUPLED:  # the friction at the new speed: also solved at once
        kf[C_CELL, coupled] = j
        kf[C_U, coupled] = u_rel
        kf[C_X0, coupled] = x0
        kf[C_ADT, coupled] = a_dt
        kf[C_DT, coupled] = dt_f
        _keep_feedback(kf, coupled, u_rel, feedback, p)
        _keep_for_after_basal(kf, C_UG, coupled, ug, uf, uw, share, locked, us_lower)
        coupled += 1
    else:
        friction_after_basal(e, dt_f, gc, kappa, ug, uf, us, uw, share, locked, us_lower,
                             k_fluid, u_wall, p)
        # dilatancy on the new velocity (the cells of the batches: after their solve)
        dilatancy_relaxation(e, dt_f, gc, kappa, u_wall, p)
    return batch, coupled


@borrowing_kernel
def _check_results(Uout, j0, j1, code, neg_value, neg_tol, bad):
    """The checks, cell by cell in order: the first failure counts (a negative Euler-stage
    thickness found by the cell loop, or a non-finite or negative result before it; a
    negative thickness within round-off empties its layer); returns the failure code."""
    ng = NG
    for j in range(j0, j1):
        if code != OK and bad[BAD_CELL] == j - ng:
            if code == NEGATIVE_THICKNESS:
                Uout[bad[BAD_ROW], j] = neg_value  # the Euler-stage value that failed the check
            break
        if not _finite_and_non_negative(Uout, j):
            for r in range(ROWS):
                v = Uout[r, j]
                if v != v or abs(v) == math.inf:
                    code = NAN_THICKNESS if r % 2 == 0 else NAN_MOMENTUM
                    bad[BAD_CELL] = j - ng
                    bad[BAD_ROW] = r
                    break
                if r % 2 == 0 and v < 0.0:
                    if v > neg_tol:  # round-off of an emptied layer
                        Uout[r, j] = 0.0
                        Uout[r + 1, j] = 0.0
                        continue
                    code = NEGATIVE_THICKNESS
                    bad[BAD_CELL] = j - ng
                    bad[BAD_ROW] = r
                    break
            if code != OK and bad[BAD_CELL] == j - ng:
                break
    return code


@njit(cache=True, inline="always", error_model="numpy")
def _zero_outside(Uout, kf, j0, j1):
    """The interior cells outside [j0, j1) (farther than one cell from any layer of U or U0,
    ghosts included) get no flux and no source: their result is zero, exactly what the cell
    loop would give them."""
    ng = NG
    n = Uout.shape[1] - 2 * ng
    for r in range(ROWS):
        Uout[r, ng:j0] = 0.0
        Uout[r, j1:ng + n] = 0.0
    kf[KF_FLUID, ng:j0] = 0.0
    kf[KF_FLUID, j1:ng + n] = 0.0
    kf[KF_MIX, ng:j0] = 0.0
    kf[KF_MIX, j1:ng + n] = 0.0


@borrowing_kernel
def update_stack(U, U0, a0, a1, dt, Uout, w, bed, sch, p):
    """One stage U_out = F_{a1 dt}(a0 U0 + a1 (U + dt L(U))) on the interior cells, with the
    fluxes in ``w.H``, ``w.R`` and the edges in ``w.UL``, ``w.UR`` (L: flux difference,
    gravity, the phased and layered non-conservative products, mass transfer; F: settling,
    pore filling, friction with the drag solved jointly with the mixture's basal friction,
    backward Euler, dilatancy relaxation); returns a failure code (first offending cell and
    row in ``w.bad``)."""
    ng = NG
    n = U.shape[1] - 2 * ng
    lam = dt / bed.dx
    inv_dx = 1.0 / bed.dx
    dt_f = a1 * dt
    h_min, phi_g, gamma, theta = p.h_min, p.phi_g, p.gamma, sch.limiter_theta
    neg_tol = -1e-9 * h_min
    manning = p.manning_n > 0.0
    H, R, kf, e, bad, geo = w.H, w.R, w.kf, w.e, w.bad, bed.geo
    gs_c, gc_c, kappa_c = bed.gs_c, bed.gc_c, bed.kappa_c
    # the counters start as int64, not as literals: a literal 0 would give the batch
    # kernels a second signature to compile (docs/contributing.md, compile time)
    batch = np.int64(0)  # cells whose μ(Iv) basal friction is solved together (rows B_*)
    coupled = np.int64(0)  # cells whose friction takes the pressure at the new speed (C_*)
    code = np.int64(OK)
    neg_value = 0.0
    j0, j1 = _occupied_range(U, U0, ng, n)
    _zero_outside(Uout, kf, j0, j1)
    # φ^s of the cells j − 1, j (rolled along the loop: one division per cell)
    phi_next = _phi_s(U, j0 - 1)
    phi_here = _phi_s(U, j0)
    for j in range(j0, j1):
        phi_left, phi = phi_next, phi_here
        phi_right = _phi_s(U, j + 1)
        phi_next, phi_here = phi, phi_right
        _flux_difference(U, H, j, lam, geo, e)
        hg, hf, hs, hw = U[HG, j], U[HF, j], U[HS, j], U[HW, j]
        hm = hs + hw
        gc = gc_c[j]
        _gravity(e, hg, hf, hs, hw, gs_c[j], gc, geo[GEO_HOOP, j], dt)
        if hm > h_min:
            # an empty neighbour counts as this cell's φ^s
            dphi = limited_difference(phi_left if phi_left >= 0.0 else phi, phi,
                                      phi_right if phi_right >= 0.0 else phi, theta) * inv_dx
            _phased_interplay(e, hm, gc, dphi, gamma, dt)
            _layered_interplay(U, w.UL, w.UR, j, e, gc_c, theta, inv_dx, dt, h_min, phi_g,
                               gamma)
        # the dilatancy part h^m γ̇ tanψ of S is stiff: it is integrated with the other stiff
        # sources (mixture_sources.dilatancy_relaxation); the divergence part stays here
        s_rate = 0.0
        if hw > 0.0:
            s_rate -= (R[j] - R[j - 1]) * inv_dx  # − ∂x(h^m φ^f (ū^s − ū^f))
        code, neg_value = _screen_euler_stage(e, j, code, neg_tol, bad, neg_value)
        mass_transfer(e, s_rate, dt, phi_g, p.phi_max)
        # Heun combination, then the stiff steps over a1 dt on the combined value (L-stable,
        # see graflow.numerics.stepper.update)
        for r in range(ROWS):
            e[r] = a0 * U0[r, j] + a1 * e[r]
        if e[HG] == 0.0 and e[HF] == 0.0 and e[HS] == 0.0 and e[HW] == 0.0:  # a dry cell
            for r in range(ROWS):
                Uout[r, j] = 0.0
            kf[KF_FLUID, j] = 0.0
            kf[KF_MIX, j] = 0.0
            continue
        held = e[HG] + e[HF] + e[HS] + e[HW]
        tau = _stiff_time(dt_f, hg + hf + hs + hw, e[HG], held, h_min)
        batch, coupled = _stiff_sources(e, j, a0, tau, gc, kappa_c[j], geo[GEO_U_WALL, j], p,
                                        kf, manning, batch, coupled)
        for r in range(ROWS):
            Uout[r, j] = e[r]
    if batch > 0:
        _fixed_load_batch(Uout, kf, batch, gc_c, kappa_c, geo, manning, p, e)
    if coupled > 0:
        _coupled_batch(Uout, kf, coupled, gc_c, kappa_c, geo, manning, p, e)
    return _check_results(Uout, j0, j1, code, neg_value, neg_tol, bad)


@borrowing_kernel
def _sample(U, idx, wgt, out):
    for s in range(idx.shape[0]):
        i = idx[s]
        w = wgt[s]
        for r in range(ROWS):
            out[r, s] = (1.0 - w) * U[r, i] + w * U[r, i + 1]


@borrowing_kernel
def _stage(U, w, bed, sch, p, wb, var_idx, n_var):
    """Ghosts, reconstruction, fluxes and the face values R of h^m φ^f (ū^s − ū^f) (into
    ``w``) for the state U; returns the largest face speed."""
    fill_ghosts_stack(U, bed.left, bed.right, bed.wall_offset_left, bed.wall_offset_right)
    ng = NG
    n = U.shape[1] - 2 * ng
    n_tot = U.shape[1]
    sc, speed = w.sc, w.speed
    # the cells (ghosts included) from the first to the last that hold a thickness: only
    # their edges and the faces next to them can be other than zero
    first, last = _held_span_stack(U)
    zeroed = int(sc[ZEROED, 0])  # pairs whose edge, flux and velocity rows are all zero
    present = reconstruct_stack(U, sch.limiter_theta, w.UL, w.UR, speed, zeroed,
                                max(first - 1, 1), min(last + 2, n_tot - 1), wb, var_idx,
                                n_var, bed.gs_c, bed.gc_e, bed.dx, p.h_min,
                                w.sc[W_G_P])  # speed, sc[W_G_P]: scratch
    fluxes_stack(w.UL, w.UR, bed.gc_e, p.h_min, bed.left, bed.right, w.H, w.R, speed,
                 present, sc, zeroed, max(first - 1, ng - 1), min(last + 1, ng + n))
    sc[ZEROED, 0] = (~present) & ((1 << NPAIR) - 1)  # absent now: their rows are zero
    a = 0.0
    for f in range(ng - 1, ng + n):
        a = max(a, speed[f])
    return a


@njit(cache=True, inline="always", error_model="numpy")
def _first_stage(U, w, bed, sch, p, dt, update):
    """The first forward-Euler stage into U1, redone with the same fluxes over Δt/2, at most
    max_step_halvings times, while it goes negative (as graflow.numerics.stepper); returns
    ``(code, dt)``. One call site of ``update`` (each call site passes every record: the
    time loop's code grows with them, docs/contributing.md)."""
    halvings = 0
    while True:
        code = update(U, U, 0.0, 1.0, dt, w.U1, w, bed, sch, p)
        if code != NEGATIVE_THICKNESS or halvings >= sch.max_step_halvings:
            return code, dt
        halvings += 1
        dt *= 0.5


@njit(cache=True, inline="always", error_model="numpy")
def _stages(U, w, bed, sch, p, t, t_end, a, dt, wb, var_idx, n_var, update, stage):
    """The Runge–Kutta stages of one step from U, whose fluxes are in w.H, w.R (as
    :func:`graflow.numerics.stepper._stages`, Eq. 105), with the cell update ``update``
    (:func:`update_stack`) and the face fluxes ``stage`` (:func:`_stage`); returns ``(code,
    dt, out)``, the result in U1 when ``out`` is 1, in U2 when it is 2."""
    stages, bad, dx = sch.stages, w.bad, bed.dx
    code, dt = _first_stage(U, w, bed, sch, p, dt, update)
    if code != OK or stages == 1:
        bad[BAD_BUFFER] = 1
        return code, dt, 1
    retries = 0
    while True:
        a2 = stage(w.U1, w, bed, sch, p, wb, var_idx, n_var)
        if not (a2 * dt > POSITIVITY_CFL * dx * SPEED_TOL and a2 > a * SPEED_TOL
                and retries < 8):
            break
        retries += 1
        # the second stage is faster than the first allowed for: positivity (Cr <= 1/2
        # per Euler stage) would be lost; redo the step with the second stage's speed
        a = a2
        dt = min(t_end - t, min(sch.courant, POSITIVITY_CFL) * dx / a2)
        stage(U, w, bed, sch, p, wb, var_idx, n_var)
        code = update(U, U, 0.0, 1.0, dt, w.U1, w, bed, sch, p)
        if code != OK:
            bad[BAD_BUFFER] = 1
            return code, dt, 1
    # the later stages: U2 from U1 (SSP-RK2: ½, ½; SSP-RK3: ¾, ¼), then, for SSP-RK3, U1
    # from U2 (⅓, ⅔) after the fluxes of U2
    src, dst, out = w.U1, w.U2, 2
    for k in range(2, stages + 1):
        if k == 3:
            stage(w.U2, w, bed, sch, p, wb, var_idx, n_var)
            src, dst, out = w.U2, w.U1, 1
        b0, b1 = ((0.5, 0.5) if stages == 2
                  else ((0.75, 0.25) if k == 2 else (1.0 / 3.0, 2.0 / 3.0)))
        code = update(src, U, b0, b1, dt, dst, w, bed, sch, p)
        if code != OK:
            break
    bad[BAD_BUFFER] = out
    return code, dt, out


@borrowing_kernel
def _record_sample(gauges, g_next, s_w):
    """Record the sampling time ``g_next``: (1 − s_w) s0 + s_w s1 of the samples before and
    after the step (s0 itself where s_w = 0, the start); element loops, no array
    expression or slice assignment (each compiles numba's shape-error path)."""
    s0, s1, out = gauges.s0, gauges.s1, gauges.out
    for r in range(ROWS):
        for st in range(s0.shape[1]):
            out[r, st, g_next] = (s0[r, st] if s_w == 0.0
                                  else (1.0 - s_w) * s0[r, st] + s_w * s1[r, st])


def _stack_bed(bed, n_tot):
    """``(wb, var_idx, n_var)`` of the bed record ``bed`` for :func:`advance_stack`;
    kernels only (:func:`_select_stack_bed`)."""
    # jitted code never calls this body (the overload below selects at compile time);
    # with NUMBA_DISABLE_JIT=1 the selector picks the implementation at run time
    return _select_stack_bed(bed, n_tot)(bed, n_tot)


@overload(_stack_bed, inline="always", jit_options={"error_model": "numpy"})
def _select_stack_bed(bed, n_tot):
    """On a :class:`graflow.numerics.records.PlainStackBed` no coefficients (``None``: the
    reconstruction's balanced branch is pruned at compile time, so it is not compiled);
    on any other bed record the rest-profile coefficients of
    :func:`graflow.numerics.well_balance.bed_coefficients`: the fluid layer is reconstructed
    with them where ζ varies, so that a lake at rest stays at rest."""
    if getattr(bed, "instance_class", None) is PlainStackBed:
        def plain(bed, n_tot):
            return None, None, np.int64(0)
        return plain

    def scanned(bed, n_tot):
        wb = np.empty((N_WB, n_tot))
        var_idx = np.empty(n_tot, dtype=np.int64)
        n_var, _ = bed_coefficients(bed.gs_c, bed.gc_e, bed.dx, False, wb, var_idx)
        return wb, var_idx, n_var
    return scanned


@njit(cache=True, error_model="numpy")
def advance_stack(U, w, bed, sch, p, gauges, t, t_end, max_steps, g_next, update, stage):
    """Advance the stacked state U in place from t towards t_end by at most max_steps steps
    of the ``sch.stages``-stage SSP Runge–Kutta method (as
    :func:`graflow.numerics.stepper.advance`, whole-step halving included), with the work
    arrays ``w``, the bed ``bed``, the scheme ``sch``, the closures ``p`` and the
    gauge buffers ``gauges`` (:mod:`graflow.numerics.records`); gauges sample the 8 rows."""
    ng = NG
    n = U.shape[1] - 2 * ng
    steps = 0
    code = OK
    n_g = gauges.times.shape[0]
    left, right, off_l, off_r = (bed.left, bed.right, bed.wall_offset_left,
                                 bed.wall_offset_right)
    # the bed's rest-profile coefficients (graflow.numerics.well_balance): the fluid layer
    # is reconstructed with them where ζ varies, so that a lake at rest stays at rest
    wb, var_idx, n_var = _stack_bed(bed, U.shape[1])
    if n_g > 0:
        fill_ghosts_stack(U, left, right, off_l, off_r)
        _sample(U, gauges.idx, gauges.wgt, gauges.s0)
        while g_next < n_g and gauges.times[g_next] <= t:
            _record_sample(gauges, g_next, 0.0)
            g_next += 1
    while t < t_end and steps < max_steps:
        halvings = 0
        dt = t_end - t
        while True:  # the step; then over Δt/2 while a later stage goes negative
            a = stage(U, w, bed, sch, p, wb, var_idx, n_var)
            if halvings == 0 and a > 0.0:
                dt = min(dt, sch.courant * bed.dx / a)
                if t + dt > t_end - 1e-12 * dt:
                    dt = t_end - t
            code, dt, out = _stages(U, w, bed, sch, p, t, t_end, a, dt, wb, var_idx, n_var,
                                    update, stage)
            if code != NEGATIVE_THICKNESS or halvings >= sch.max_step_halvings:
                break
            halvings += 1
            dt *= 0.5
        if code != OK:
            break
        src = w.U1 if out == 1 else w.U2
        for r in range(ROWS):  # element loops, no slice assignment (compile time)
            for j in range(ng, ng + n):
                U[r, j] = src[r, j]
        t_new = t + dt if dt < t_end - t else t_end
        steps += 1
        if n_g > 0 and g_next < n_g:
            fill_ghosts_stack(U, left, right, off_l, off_r)
            _sample(U, gauges.idx, gauges.wgt, gauges.s1)
            while g_next < n_g and gauges.times[g_next] <= t_new:
                _record_sample(gauges, g_next, (gauges.times[g_next] - t) / (t_new - t))
                g_next += 1
            for r in range(ROWS):
                for st in range(gauges.s0.shape[1]):
                    gauges.s0[r, st] = gauges.s1[r, st]
        t = t_new
    fill_ghosts_stack(U, left, right, off_l, off_r)
    return t, steps, code, g_next


@njit(cache=True, error_model="numpy")
def diagnostics(U, gc_c, kappa_c, u_wall, p, ng, p_b, p_e, regime):
    """Basal contact (particle) pressure p_c, excess pore pressure and flow regime of every
    interior cell (mixture_sources.bed_pressure: graflow.physics.dilatancy.contact_pressure)
    (regime codes: graflow.numerics.rows; a layer is present where it is thicker than h_min);
    the shear is taken relative to the bed velocity ``u_wall``, as in :func:`update_stack`."""
    n = U.shape[1] - 2 * ng
    h_min = p.h_min
    e = np.zeros(ROWS)
    for i in range(n):
        j = i + ng
        hg, hf, hs, hw = U[HG, j], U[HF, j], U[HS, j], U[HW, j]
        hm = hs + hw
        p_b[i] = 0.0
        p_e[i] = 0.0
        if hm > h_min:
            for r in range(ROWS):
                e[r] = U[r, j]
            e[QS] = hs * desingularised_velocity(hs, U[QS, j], h_min)
            p_b[i], _, p_e[i], _ = bed_pressure(e, gc_c[j], kappa_c[j], u_wall[j], p)
            regime[i] = (UNDER_SATURATED if hg > h_min
                         else (OVER_SATURATED if hf > h_min else SATURATED))
        elif hg > h_min:
            regime[i] = PURE_GRAINS
        elif hf > h_min:
            regime[i] = PURE_FLUID
        else:
            regime[i] = EMPTY


def work_arrays(n_tot: int):
    """Scratch arrays for advance_stack (allocated once per run)."""
    return dict(U1=np.zeros((ROWS, n_tot)), U2=np.zeros((ROWS, n_tot)),
                UL=np.zeros((ROWS, n_tot)), UR=np.zeros((ROWS, n_tot)),
                H=np.zeros((ROWS, n_tot)), R=np.zeros(n_tot), speed=np.zeros(n_tot),
                sc=np.zeros((N_FX, n_tot)), kf=np.zeros((N_KF, n_tot)), e=np.zeros(ROWS))


# --- the time loop and its first-class kernels ---------------------------------------------
# advance_stack takes update_stack and _stage as first-class functions (numba FunctionType
# arguments) rather than calling them as globals: numba links the code of every global it
# calls into the caller's library and optimises and emits it there again, so the time loop
# would compile the whole cell update and the face fluxes a second time. Called through
# their addresses (numba's own calling convention), each kernel is compiled once, by itself,
# and the time loop needs only their signatures to compile, so that the three can compile
# at the same time in separate processes (graflow.compile_ahead). The call itself costs one
# indirect call per stage.

def update_signature(U, records):
    """numba signature of :func:`update_stack` as :func:`advance_stack` calls it for the
    state ``U`` and ``records`` = (work, bed, scheme, closures, gauges): state, stage input,
    weights, Δt, output buffer and the records; returns the failure code (int64)."""
    from numba import float64, int64, typeof

    w, bed, sch, p, _gauges = records
    arr = typeof(U)
    return int64(arr, arr, float64, float64, float64, typeof(w.U1), typeof(w), typeof(bed),
                 typeof(sch), typeof(p))


def stage_signature(U, records):
    """numba signature of :func:`_stage` as :func:`advance_stack` calls it: the bed
    coefficients are None on a :class:`graflow.numerics.records.PlainStackBed`
    (:func:`_stack_bed`); returns the largest face speed (float64)."""
    from numba import float64, int64, typeof

    w, bed, sch, p, _gauges = records
    if isinstance(bed, PlainStackBed):
        wb, var_idx = typeof(None), typeof(None)
    else:
        wb, var_idx = typeof(np.empty((2, 2))), typeof(np.empty(2, dtype=np.int64))
    return float64(typeof(U), typeof(w), typeof(bed), typeof(sch), typeof(p), wb, var_idx,
                   int64)


def time_loop_signature(U, records) -> tuple:
    """Argument types of :func:`advance_stack` for ``U`` and ``records``: the records, t,
    t_end, max_steps, g_next and the two kernels as first-class functions."""
    from numba import float64, int64, typeof, types

    return (typeof(U), *(typeof(r) for r in records), float64, float64, int64, int64,
            types.FunctionType(update_signature(U, records)),
            types.FunctionType(stage_signature(U, records)))


def time_loop(U, records):
    """:func:`advance_stack` compiled (or loaded from the cache) for ``U`` and ``records``:
    a callable of (U, *records, t, t_end, max_steps, g_next, update_stack, _stage). Without
    the JIT (NUMBA_DISABLE_JIT=1) the Python function itself. The kernels it calls are not
    compiled here (:func:`bind_kernels`)."""
    from numba import config

    if config.DISABLE_JIT:
        return advance_stack
    sig = time_loop_signature(U, records)
    advance_stack.compile(sig)
    return advance_stack.overloads[sig].entry_point


def bind_kernels(U, records) -> None:
    """Compile, or load from the cache, :func:`update_stack` and :func:`_stage` for their
    signatures (:func:`update_signature`, :func:`stage_signature`), before the time loop's
    first call: that call looks them up by their argument types, and numba before 0.61
    compiled them then for those alone, a cache key other than the signature's (so every
    run compiled ``update_stack`` again). Without the JIT nothing to do."""
    from numba import config

    if not config.DISABLE_JIT:
        update_stack.compile(update_signature(U, records))
        _stage.compile(stage_signature(U, records))
