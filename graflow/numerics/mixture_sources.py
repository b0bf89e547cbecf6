"""Source steps of the two-phase model on one cell's 8-row state ``e`` (the pair layout of
:mod:`graflow.numerics.multilayer`), called by
:func:`graflow.numerics.mixture_stepper.update_stack`:

- on the forward-Euler value of the stage: :func:`mass_transfer`, the divergence part of
  the transfer, M^s (Eq. 75) or M^f (Eq. 78), limited by what the source holds and by φ_max,
  momentum carried from the layer the mass leaves (Eqs. 48–49, 57–58);
- then, on the combined value of the stage, over a1·Δt (the stiff part):
  :func:`settle_dilute_mixture` and :func:`mix_pure_layers` (a grain-free mixture settles;
  pure fluid meeting pure grains fills their pores — the open point of model-notes: a rule
  that conserves each phase), :func:`fill_film_pores` (a sub-grain film looser than the
  grains above fills with them), :func:`cap_packing` (φ^s ≤ φ_max), :func:`layer_friction`
  (inter-layer friction, Eqs. 48–49 with μ^i from Eq. 84 and 57–59; basal friction, Eq. 49/64
  with μ(Iv) Eq. 86 or Coulomb, with the contact pressure at the new speed where the mixture
  dilates; Manning Eq. 87; the pure layers as in the single-medium paths; the coupled stopping
  rule of Appendix E), the Darcy drag (Eqs. 7, 49–50) solved by backward Euler together with
  the mixture's basal friction (:func:`graflow.physics.mixture.implicit_drag_share`), and
  last :func:`dilatancy_relaxation`, the dilatancy part of the transfer (Eqs. 72–80) as an
  exact relaxation of φ^s at the new velocity.
"""

import math

from numba import njit

from graflow.jit import borrowing_kernel
from graflow.numerics.rows import HF, HG, HS, HW, QF, QG, QS, QW
from graflow.physics.laws import COULOMB, MU_I, MU_IV  # noqa: F401
from graflow.physics.friction import (coulomb_velocity, manning_velocity, mu_i_velocity)
from graflow.physics.coupled_friction import coupled_mu_iv_speed
from graflow.physics.dilatancy import (contact_pressure, dilatancy_weight,
                                       equilibrium_volume_fraction, pore_pressure_per_speed,
                                       relaxation_slope, relaxed_volume_fraction,
                                       shear_thickness)
from graflow.physics.mixture import (implicit_drag_share_of_phases,
                                     mu_iv_velocity)



@njit(cache=True, inline="always", error_model="numpy")
def _vel(h, q):
    return q / h if h > 0.0 else 0.0


@borrowing_kernel
def mix_pure_layers(e, phi_g):
    """Fluid of the pure-fluid layer fills the pores (1 − φ^g) h^g of the pure-grain layer in
    the same cell; the saturated part joins the mixture, each phase with its own momentum;
    what is left (dry grains or free water) stays on top."""
    hg, hf = e[HG], e[HF]
    if hg <= 0.0 or hf <= 0.0:
        return
    ug, uf = _vel(hg, e[QG]), _vel(hf, e[QF])
    pores = (1.0 - phi_g) * hg
    if hf >= pores:
        dg, df = hg, pores  # all grains saturated
    else:
        dg, df = hf / (1.0 - phi_g), hf
    e[HG] = hg - dg if dg < hg else 0.0
    e[QG] = e[HG] * ug
    e[HF] = hf - df if df < hf else 0.0
    e[QF] = e[HF] * uf
    e[HS] += phi_g * dg
    e[QS] += phi_g * dg * ug
    e[HW] += df
    e[QW] += df * uf


@borrowing_kernel
def settle_dilute_mixture(e, phi_settle, phi_g):
    """A mixture with φ^s below φ_settle has no grain skeleton: its grains join the grain
    layer and its fluid the fluid layer, each with its momentum; :func:`mix_pure_layers`
    then fills the grains' pores again, so the cell holds a saturated mixture at φ^g with the
    excess fluid on top (graflow's closure; both phases conserved)."""
    hs, hw = e[HS], e[HW]
    if hw <= 0.0 or hs >= phi_settle * (hs + hw):
        return
    us, uw = _vel(hs, e[QS]), _vel(hw, e[QW])
    e[HG] += hs / phi_g
    e[QG] += hs / phi_g * us
    e[HF] += hw
    e[QF] += hw * uw
    e[HS] = 0.0
    e[QS] = 0.0
    e[HW] = 0.0
    e[QW] = 0.0


@borrowing_kernel
def mass_transfer(e, s_rate, dt, phi_g, phi_max):
    """Apply S = h^m γ̇ tanψ − ∂x(h^m φ^f (ū^s − ū^f)) [m s-1] over dt (Eqs. 75, 78).

    S > 0: fluid of an upper fluid layer returns into the mixture (M^f < 0) and, once none is
    left, grains leave it upwards (M^s = ρ^s φ^s/(1−φ^s) S > 0). S < 0: grains of an upper
    grain layer return (M^s < 0) while φ^s < φ_max, then fluid is expelled upwards
    (M^f = −ρ^f S > 0). Every amount is limited by its source and by φ^s ≤ φ_max.
    Returns the signed grain volume moved up (for diagnostics)."""
    hs, hw = e[HS], e[HW]
    if hw <= 0.0 or s_rate == 0.0:
        return 0.0
    budget = abs(s_rate) * dt  # mixture volume change demanded [m]
    us, uw = _vel(hs, e[QS]), _vel(hw, e[QW])
    moved = 0.0
    if s_rate > 0.0:
        df = min(budget, e[HF])
        if df > 0.0:
            uf = _vel(e[HF], e[QF])
            e[HF] -= df
            e[QF] = e[HF] * uf
            e[HW] += df
            e[QW] += df * uf
            hw += df
            budget -= df
        if budget > 0.0 and hs > 0.0:
            phi_s = hs / (hs + hw)
            ds = min(budget * phi_s / (1.0 - phi_s), hs)
            e[HS] = hs - ds
            e[QS] = e[HS] * us
            e[HG] += ds / phi_g
            e[QG] += ds / phi_g * us
            moved = ds
    else:
        if e[HG] > 0.0 and hs > 0.0:
            phi_s = hs / (hs + hw)
            room = max((phi_max * (hs + hw) - hs) / (1.0 - phi_max), 0.0)
            ds = min(budget * phi_s / (1.0 - phi_s), phi_g * e[HG], room)
            if ds > 0.0:
                ug = _vel(e[HG], e[QG])
                e[HG] = max(e[HG] - ds / phi_g, 0.0)  # round-off when the layer empties
                e[QG] = e[HG] * ug
                e[HS] += ds
                e[QS] += ds * ug
                hs += ds
                budget -= ds * (1.0 - phi_s) / phi_s
                moved = -ds
        if budget > 0.0:
            room = max(hw + hs - hs / phi_max, 0.0)
            df = min(budget, hw, room)
            e[HW] = hw - df
            e[QW] = e[HW] * uw
            e[HF] += df
            e[QF] += df * uw
    return moved


@borrowing_kernel
def move_to_fraction(e, phi0, phi1, phi_g):
    """Bring the mixture of cell state ``e`` to φ^s = ``phi1`` by the transfers of Eqs. 75, 78,
    in the paper's order: towards a looser mixture (dilation, S > 0) fluid of an upper fluid
    layer returns into it first (M^f < 0), then grains leave it upwards into the grain layer
    (M^s > 0); towards a denser one (compaction, S < 0) grains of an upper grain layer return
    first (M^s < 0), then fluid is expelled upwards (M^f > 0). Each amount is limited by what
    its source holds; momentum moves at the velocity of the layer the mass leaves; both phases
    are conserved exactly. Needs 0 < ``phi1`` < 1 and a mixture holding both phases;
    ``phi0`` is its φ^s now, h^s/(h^s + h^w) as the caller has it (one division fewer)."""
    hs, hw = e[HS], e[HW]
    if phi1 < phi0:
        if e[HF] > 0.0:
            need = hs * (1.0 - phi1) / phi1 - hw
            if need > 0.0:
                uf = _vel(e[HF], e[QF])
                df = min(need, e[HF])
                e[HF] = e[HF] - df if df < e[HF] else 0.0
                e[QF] = e[HF] * uf
                hw += df
                e[HW] = hw
                e[QW] += df * uf
        hs_t = phi1 * hw / (1.0 - phi1)
        if hs_t < hs:
            us = _vel(hs, e[QS])
            ds = hs - hs_t
            e[HS] = hs_t
            e[QS] = hs_t * us
            e[HG] += ds / phi_g
            e[QG] += ds / phi_g * us
    elif phi1 > phi0:
        if e[HG] > 0.0:
            need = phi1 * hw / (1.0 - phi1) - hs
            if need > 0.0:
                ug = _vel(e[HG], e[QG])
                held = phi_g * e[HG]
                ds = min(need, held)
                e[HG] = e[HG] - ds / phi_g if ds < held else 0.0
                e[QG] = e[HG] * ug
                hs += ds
                e[HS] = hs
                e[QS] += ds * ug
        hw_t = hs * (1.0 - phi1) / phi1
        if hw_t < hw:
            uw = _vel(hw, e[QW])
            df = hw - hw_t
            e[HW] = hw_t
            e[QW] = hw_t * uw
            e[HF] += df
            e[QF] += df * uw


@borrowing_kernel
def fill_film_pores(e, p):
    """A mixture film looser than the grains above it fills with them (graflow's closure,
    docs/two-phase.md Section 5e): where pure grains lie on a mixture whose pore fluid h^m φ^f,
    at their packing φ^g, would make a layer no thicker than half a grain diameter d (and
    h_min), grains of the layer come down into it, at the layer's velocity, until φ^s = φ^g
    or the layer is used up (a vanishing grain layer changes the film by a vanishing amount;
    no fluid is expelled). Between half a grain and a grain the packing it fills to falls
    linearly from φ^g to 0 (:func:`film_fill_fraction`), so the rule is continuous in the
    film's fluid: with an all-or-nothing bound at one grain the late Taylor-Noonan chute
    flow, whose films sit near it, switched the rule on and off by Δt, and its Δt errors
    stopped falling below Courant 0.1.

    Such a film has no skeleton of its own (it does not dilate, :func:`dilatancy_active`):
    it is the wetted base of the grain layer, and nothing else would bring its φ^s back once
    the divergence part of the transfer (:func:`mass_transfer`) has diluted it; that drift
    made the run-out of a coarse immersed collapse depend on Δt. The rule moves no fluid, so
    the fraction it fills to does not change as it acts: applied twice it gives what it gave
    once. A film this rule fills stays thinner than a grain (no switching between this rule
    and the dilatancy relaxation from one stage to the next). Both phases and the momentum
    are conserved."""
    hg, hs, hw = e[HG], e[HS], e[HW]
    phi_g = p.phi_g
    if hg <= 0.0 or hs <= 0.0 or hw <= 0.0:
        return
    target = film_fill_fraction(hw, phi_g, max(p.h_min, p.diameter))
    if hs < target * (hs + hw):
        held = phi_g * hg
        ds = min(target * hw / (1.0 - target) - hs, held)
        ug = _vel(hg, e[QG])
        e[HG] = hg - ds / phi_g if ds < held else 0.0
        e[QG] = e[HG] * ug
        e[HS] = hs + ds
        e[QS] += ds * ug


@njit(cache=True, inline="always", error_model="numpy")
def film_fill_fraction(hw, phi_g, grain):
    """The solid fraction :func:`fill_film_pores` fills a film of pore fluid ``hw`` [m] to:
    φ^g while the filled film (hw/(1 − φ^g)) is at most half of ``grain`` (the grain diameter,
    at least h_min), 0 from one ``grain`` on, linear between."""
    bound = (1.0 - phi_g) * grain
    if hw <= 0.5 * bound:
        return phi_g
    return phi_g * max(0.0, 2.0 * (bound - hw) / bound)


@njit(cache=True, inline="always", error_model="numpy")
def _extra_load(e, gc, kappa, p):
    """p_extra [Pa]: the normal stress on the mixture's bed contacts beyond its own buoyant
    weight, as the basal friction counts it (Eq. 49/64, model-notes 7): the curvature load
    of the mixture and the weight of an upper grain layer."""
    hg, hs, hw = e[HG], e[HS], e[HW]
    ug, us, uw = _vel(hg, e[QG]), _vel(hs, e[QS]), _vel(hw, e[QW])
    return p.rho_s * (kappa * hs * (us * us - p.gamma * uw * uw)
                         + p.phi_g * hg * (gc + kappa * ug * ug))


@borrowing_kernel
def bed_pressure(e, gc, kappa, u_wall, p):
    """(p_c, tanψ, p_e, p_extra) of the cell state ``e`` (graflow.physics.dilatancy.
    contact_pressure on the shear thickness, with the extra load of :func:`_extra_load`);
    the mixture must be thicker than 0. Where the mixture does not dilate
    (:func:`dilatancy_active`: dilatancy off, or a film thinner than a grain) p_e = 0 and
    p_c = P0 + p_extra, the load its friction takes (:func:`buoyant_weight`), so that the
    pressures written out are those the step used."""
    hg, hs, hw = e[HG], e[HS], e[HW]
    hm = hs + hw
    us = _vel(hs, e[QS]) - u_wall
    p_extra = _extra_load(e, gc, kappa, p)
    pc, tp, pe = contact_pressure(hm, shear_thickness(hm, hg, p.diameter), hs / hm, us,
                                  p_extra, p.rho_s, p.rho_f, gc, p.eta, p.diameter,
                                  p.phi_c, p.phi_lo, p.k2, p.k3,
                                  p.k4 * dilatancy_weight(hm, _dilatancy_onset(p)),
                                  dilatancy_active(e, p))
    return pc, tp, pe, p_extra


@njit(cache=True, inline="always", error_model="numpy")
def _dilatancy_onset(p):
    """h_on = max(h_min, d) [m]: the mixture thickness up to which there is no dilatancy."""
    return max(p.h_min, p.diameter)


@njit(cache=True, inline="always", error_model="numpy")
def dilatancy_active(e, p):
    """Whether the cell's mixture dilates or compacts (Eqs. 72–80): dilatancy on, a mixture
    thicker than h_min and than one grain diameter d (a sub-grain film has no skeleton to
    dilate: graflow's closure, docs/two-phase.md Section 4), holding both phases. Above that
    thickness the dilatancy fades in (graflow.physics.dilatancy.dilatancy_weight)."""
    hs, hw = e[HS], e[HW]
    return (p.dilatancy > 0.5 and hs > 0.0 and hw > 0.0
            and hs + hw > _dilatancy_onset(p))


@njit(cache=True, inline="always", error_model="numpy")
def buoyant_weight(e, gc, p):
    """P0 = (ρ^s* − ρ^f*) h^m φ^s g cosζ [Pa] (Eq. 79, ≥ 0): the particle pressure without
    excess pore pressure, which the basal friction of a cell without dilatancy uses (the
    friction of a dilating cell takes its contact pressure at the new speed instead)."""
    return max((p.rho_s - p.rho_f) * e[HS] * gc, 0.0) if e[HS] > 0.0 else 0.0


@borrowing_kernel
def cap_packing(e, p):
    """A mixture (thicker than h_min) denser than φ_max gives its excess grains to the grain
    layer (or takes fluid of an upper fluid layer first, :func:`move_to_fraction`): φ^s ≤
    φ_max however the fluxes of its two phases left it (closest packing)."""
    hs, hw = e[HS], e[HW]
    if hw > 0.0 and hs + hw > p.h_min and hs > p.phi_max * (hs + hw):
        move_to_fraction(e, hs / (hs + hw), p.phi_max, p.phi_g)


@borrowing_kernel
def dilatancy_relaxation(e, dt, gc, kappa, u_wall, p):
    """The dilatancy transfer of one cell over dt as a stiff source (Eqs. 72–78), after the
    friction step so that the shear rate is that of the new velocity:
    dφ^s/dt = −γ̇ φ^s tanψ with tanψ ≈ K (φ^s − φ*) integrated exactly
    (graflow.physics.dilatancy.relaxed_volume_fraction; φ* the equilibrium packing of the
    current load, K the secant slope through the current tanψ, γ̇ = 3|ū^s − u_b|/h_γ), the
    amounts moved by :func:`move_to_fraction` (φ^s ≤ φ_max). Only where
    :func:`dilatancy_active`."""
    if not dilatancy_active(e, p):
        return
    hg, hs, hw = e[HG], e[HS], e[HW]
    hm = hs + hw
    phi0 = hs / hm
    us = _vel(hs, e[QS]) - u_wall
    h_sh = shear_thickness(hm, hg, p.diameter)
    _, tp, _, p_extra = bed_pressure(e, gc, kappa, u_wall, p)
    phi_star = equilibrium_volume_fraction(hm, h_sh, phi0, us, p_extra, p.rho_s,
                                           p.rho_f, gc, p.eta, p.phi_c, p.phi_lo,
                                           p.k2)
    rate = (3.0 * abs(us) / h_sh * dilatancy_weight(hm, _dilatancy_onset(p))
            * relaxation_slope(tp, phi0, phi_star, p.k3))
    phi1 = min(relaxed_volume_fraction(phi0, phi_star, rate, dt), p.phi_max)
    if phi1 != phi0:
        move_to_fraction(e, phi0, phi1, p.phi_g)


@njit(cache=True, inline="always", error_model="numpy")
def _hyperbolic_slip(w, gc, rho_upper, rho_lower, h_total):
    """Bound the slip between an upper layer and the mixture by the internal wave speed
    √(g' H), g' = g cosζ (1 − ρ_upper/ρ_lower)⁺: beyond it a two-layer shallow flow is not
    hyperbolic (Kelvin–Helmholtz; with g' ≤ 0 an upper layer denser than the mixture is
    Rayleigh–Taylor unstable at any slip) and grid-scale oscillations grow without bound.
    The minimal inter-layer friction that restores hyperbolicity (in the spirit of Castro,
    Macías & Parés 2001); momentum conserved by the caller. graflow's regularisation, not in
    the paper, which relies on its mass and momentum exchange (Section 3.2)."""
    g_red = gc * max(1.0 - rho_upper / rho_lower, 0.0)
    w_max = math.sqrt(g_red * h_total)
    return max(min(w, w_max), -w_max)


@njit(cache=True, inline="always", error_model="numpy")
def _grain_friction(law, u, h, dt, normal, p, gain):
    if law == COULOMB:
        return coulomb_velocity(u, dt, normal * gain, p.grain_tan_delta)
    if law == MU_I:
        return mu_i_velocity(u, h, dt, normal, p.grain_mu1, p.grain_mu2, p.grain_i0,
                             p.diameter, p.phi_g, p.h_min, gain)
    return math.nan  # not a registered code (graflow.physics.laws binds only those)


# what friction_before_basal leaves of the mixture grains' basal friction
SOLVED, FIXED_LOAD, COUPLED = 0, 1, 2


@njit(cache=True, inline="always", error_model="numpy")
def feedback_coefficients(hg, hs, hw, p):
    """(φ^s, e1, q, r1) of a dilating mixture: its solid fraction, e1 = w E/|ū^s| [Pa s m-1]
    of Eq. 80 (graflow.physics.dilatancy.pore_pressure_per_speed), q = 3η/h_γ [Pa s m-1]
    (Iv = q |ū^s|/p_c) and r1 = 3 w/h_γ [m-1], the relaxation's shear rate per unit speed;
    h_γ the shear thickness, w the dilatancy weight (graflow.physics.dilatancy)."""
    hm = hs + hw
    phi = hs / hm
    h_sh = shear_thickness(hm, hg, p.diameter)
    w = dilatancy_weight(hm, _dilatancy_onset(p))
    return (phi, pore_pressure_per_speed(hm, phi, p.eta, p.diameter, p.k4) * w,
            3.0 * p.eta / h_sh, 3.0 * w / h_sh)


@njit(cache=True, inline="always", error_model="numpy")
def coupled_friction_speed(feedback, u_rel, x0, a_dt, dt, p):
    """|ū^s − u_b| after the basal friction of mode :data:`COUPLED` of one cell
    (graflow.physics.coupled_friction.coupled_mu_iv_speed on the cell's coefficients
    ``feedback``, :func:`feedback_coefficients` as :func:`_basal_mode` gave them; Coulomb:
    μ = tanδ without rate terms; the relaxation over ``dt``)."""
    phi, e1, q, shear = feedback
    coulomb = int(p.mix_law) == COULOMB
    mu1 = p.mix_tan_delta if coulomb else p.mix_mu1
    return coupled_mu_iv_speed(abs(u_rel), a_dt, x0, e1, p.k3 * (phi - p.phi_c),
                               p.k3, p.k2 * q, q, phi, p.phi_c, p.phi_lo, mu1,
                               mu1 if coulomb else p.mix_mu2, p.mix_i0,
                               0.0 if coulomb else 1.0, p.phi_max, shear, dt)


@njit(cache=True, inline="always", error_model="numpy")
def _under_saturated_interface(e, gc, kappa, ug, us, p):
    """The candidate of the friction between the pure-grain layer and the mixture grains
    under it (Eqs. 48–49): both locked, moving as one body with their joint momentum, so
    that the basal friction decelerates the two together; :func:`_grain_layer_slip` decides
    after the basal friction whether the interface can hold that. Returns
    ``(us, locked)``: the joint velocity and whether the candidate applies (a grain layer
    with a normal load on mixture grains)."""
    hg, hs = e[HG], e[HS]
    mg = p.phi_g * hg
    normal = gc + kappa * ug * ug
    if normal > 0.0 and hs > 0.0:
        return (mg * ug + hs * us) / (mg + hs), True
    return us, False


@njit(cache=True, inline="always", error_model="numpy")
def _grain_layer_slip(e, dt, gc, kappa, ug, us_lower, v, uw, share, u_wall, p):
    """The interface friction of a grain layer over mixture grains (Eqs. 48–49 with μ^i of
    Eqs. 82, 84), solved jointly with the basal friction of the mixture grains: ``v`` is the
    velocity the basal friction gave both locked together (:func:`_under_saturated_interface`),
    ``ug`` and ``us_lower`` their velocities before. They stay locked iff the interface
    can give the grain layer the change ug → v, i.e. iff the slip w = g (ug − v), g = 1 +
    m^g/m^l, stops under the interface friction in the step (|ug − v| ≤ Δt μ1 normal); else
    the slip that friction leaves, w', sets the interface impulse m^g (w − w')/g, and the
    mixture grains (with the drag-coupled fluid, mass m^l) take it and then their own basal
    friction alone. At the lock boundary both give ug = us = v: the result is continuous in
    the state (a lock decided on the interface alone, before the basal friction, made it
    jump: docs/two-phase.md Section 6). Returns ``(ug, us, locked)``."""
    hg, hs, hw = e[HG], e[HS], e[HW]
    mg = p.phi_g * hg
    c = share * p.rho_f * hw * p.inv_rho_s
    m_l = hs + c
    gain = 1.0 + mg / m_l
    normal = gc + kappa * ug * ug
    w = gain * (ug - v)
    w1 = _grain_friction(int(p.grain_law), w, hg, dt, normal, p, gain)
    if w1 == 0.0:
        return v, v, True
    if p.slip_limit > 0.5:
        hm = hs + hw
        w1 = _hyperbolic_slip(w1, gc, p.phi_g * p.rho_s,
                              p.rho_s * hs / hm + p.rho_f * hw / hm, hg + hm)
    impulse = (w - w1) / gain  # the grain layer's velocity change
    p_b = buoyant_weight(e, gc, p)
    # the load as the candidate had it (its curvature part at the joint velocity), so that
    # the basal friction is the same function of the new speed at the lock boundary
    us_joint, _ = _under_saturated_interface(e, gc, kappa, ug, us_lower, p)
    _, load, load_m, _, m_tot = _drag_coupled_velocity(e, dt, kappa, p_b, ug, us_joint, uw,
                                                       False, gc, p)
    u_in = (hs * us_lower + c * uw + impulse * mg) / m_tot
    us = u_in
    if load > 0.0:
        mode, us, u_rel, load_m, c_v, x0, a_dt, feedback = _basal_mode(
            e, dt, gc, p_b, u_in, load, load_m, m_tot, u_wall, p)
        us = _scalar_basal(dt, mode, us, u_rel, load_m, c_v, x0, a_dt, feedback, u_wall, p)
    return ug - impulse, us, False


@njit(cache=True, inline="always", error_model="numpy")
def _over_saturated_interface(e, dt, gc, uf, us, uw, k_fluid, p):
    """The Manning friction between the pure-fluid layer and the mixture bulk under it (Eqs.
    57–59 with C^f of Eq. 87); returns ``(uf, us, uw)``.

    Masses m1 = ρ^f* h^pf (fluid layer) and m2 = ρ^s* hs + ρ^f* hw (mixture); the bulk
    velocity ū^m = (ρ^s* hs ū^s + ρ^f* hw ū^f)/m2 (Eq. 40 with the 1/h^m cancelled). The
    slip dv = ū^pf − ū^m has the Manning coefficient k (1 + m1/m2); the fluid layer gives up
    the share w1 = m2/(m1 + m2) of its change, the mixture gains the impulse m1 w1 (dv − dv')
    per unit area, split over its phases by their densities. The divisions depend on
    thicknesses only: they stay off the chain of the velocity update."""
    hf, hs, hw = e[HF], e[HS], e[HW]
    hm = hs + hw
    rho_s, rho_f = p.rho_s, p.rho_f
    m1 = rho_f * hf
    ms, mw = rho_s * hs, rho_f * hw
    m2 = ms + mw
    inv_m2 = 1.0 / m2
    w1 = m2 / (m1 + m2)
    per_mass = 1.0 / (rho_f * hm)  # impulse per unit area → ū^f change
    um = (ms * us + mw * uw) * inv_m2
    dv = uf - um
    dv_new = manning_velocity(dv, dt, k_fluid * (1.0 + m1 * inv_m2))
    if p.slip_limit > 0.5:
        dv_new = _hyperbolic_slip(dv_new, gc, rho_f, m2 / hm, hf + hm)
    change = dv - dv_new
    uf -= change * w1
    dm = change * m1 * w1 * per_mass  # impulse/(ρ^f* h^m)
    uw += dm
    us += dm * p.gamma  # impulse/(ρ^s* h^m) = γ impulse/(ρ^f* h^m)
    return uf, us, uw


@njit(cache=True, inline="always", error_model="numpy")
def _drag_coupled_velocity(e, dt, kappa, p_b, ug, us, uw, locked, gc, p):
    """The mixture grains' load and velocity as the basal friction sees them, with the Darcy
    drag in the same backward-Euler step (Eqs. 6–7, 49/64): the grains carry the coupled
    fluid mass c = s m^f (physics.mixture.implicit_drag_share), the friction acts on
    (mass ū^s + c ū^f)/(mass + c) with the load per mass + c; the upper grains' weight is in
    the load and, locked to them, in the mass (model-notes 7). Returns ``(u_star, load,
    load_m, share, m_tot)``."""
    hg, hs, hw = e[HG], e[HS], e[HW]
    phi_g, gamma, inv_rho_s = p.phi_g, p.gamma, p.inv_rho_s
    load = (p_b * inv_rho_s + kappa * hs * (us * us - gamma * uw * uw)
            + phi_g * hg * (gc + kappa * ug * ug))
    mass = hs + (phi_g * hg if locked else 0.0)
    mf = p.rho_f * hw
    share = 0.0
    if hw > 0.0:
        share = implicit_drag_share_of_phases(dt * p.drag_k, hs, hw, p.rho_f)
    c = share * mf * inv_rho_s  # in grain volume per area, as mass
    m_tot = mass + c
    # a subnormal film (hs ~ 1e-309) would give 1/(mass + c) = inf and 0 · inf = NaN
    # (tests/verification/test_two_phase.py, pores): there, divide
    inv_m = 1.0 / m_tot if m_tot > 1e-290 else 0.0
    if inv_m > 0.0:
        u_star = (mass * us + c * uw) * inv_m
        load_m = load * inv_m
    else:
        u_star = (mass * us + c * uw) / m_tot
        load_m = load / m_tot
    return u_star, load, load_m, share, m_tot


@njit(cache=True, inline="always", error_model="numpy")
def _needs_coupled_solve(e, gc, p_b, load, u_rel, p):
    """Whether the pore-pressure feedback changes the contact pressure by more than 1e-6 of
    the load between rest and the current speed (Eq. 80 and the dilatancy angle: |p_c(w) −
    p_c(0)| ≤ E |tanψ|, E = e1 w, |tanψ| ≤ |A| + K3 K2 q w/p_c), so that the friction must
    take it at the new speed; returns ``(coupled, x0, feedback)`` with x0 the load [Pa] and
    ``feedback`` the cell's :func:`feedback_coefficients` (kept for the coupled solve: five
    divisions, not computed twice)."""
    feedback = feedback_coefficients(e[HG], e[HS], e[HW], p)
    phi, e1, q, _ = feedback
    w = abs(u_rel)
    x0 = buoyant_weight(e, gc, p) + p.rho_s * load - p_b
    a_dil = p.k3 * (phi - p.phi_c)
    bound = e1 * w * (abs(a_dil) + p.k3 * p.k2 * q * w / max(x0, 1e-300))
    return bound > 1e-6 * x0, x0, feedback


# what _basal_mode gives for the feedback coefficients where the friction is not coupled
NO_FEEDBACK = (0.0, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def _basal_mode(e, dt, gc, p_b, u_star, load, load_m, m_tot, u_wall, p):
    """What the basal friction of the mixture grains (velocity ``u_star`` with the drag-coupled
    fluid, mass ``m_tot``, ``load`` > 0) needs: ``(mode, us, u_rel, load_m, c_v, x0, a_dt,
    feedback)`` as :func:`friction_before_basal` returns them (Coulomb without dilatancy:
    solved here); ``feedback``: the :func:`feedback_coefficients` of mode :data:`COUPLED`,
    :data:`NO_FEEDBACK` in the others."""
    if dilatancy_active(e, p):
        coupled, x0, feedback = _needs_coupled_solve(e, gc, p_b, load, u_star - u_wall, p)
        if coupled:
            return (COUPLED, u_star, u_star - u_wall, 0.0, 0.0, x0,
                    dt * p.inv_rho_s / m_tot, feedback)
    if int(p.mix_law) == COULOMB:
        return (SOLVED, coulomb_velocity(u_star - u_wall, dt, load_m, p.mix_tan_delta)
                + u_wall, 0.0, 0.0, 0.0, 0.0, 0.0, NO_FEEDBACK)
    # Iv = η γ̇ / p with γ̇ = 3|ū^s|/h_γ (Eq. 85 on the shear thickness, as the dilatancy)
    # and p the whole normal stress the grain contacts carry (ρ^s · load, the p_c of the
    # dilatancy), so that μ p stays finite as p → 0
    h_sh = shear_thickness(e[HS] + e[HW], e[HG], p.diameter)
    c_v = 3.0 * p.eta / (h_sh * p.rho_s * load)
    return FIXED_LOAD, u_star, u_star - u_wall, load_m, c_v, 0.0, 0.0, NO_FEEDBACK


@njit(cache=True, inline="always", error_model="numpy")
def _scalar_basal(dt, mode, us, u_rel, load_m, c_v, x0, a_dt, feedback, u_wall, p):
    """The mixture grains' velocity after the basal friction :func:`_basal_mode` set up
    (with its ``feedback`` coefficients), solved for this cell alone (the same arithmetic as
    the batch solves)."""
    if mode == FIXED_LOAD:
        return mu_iv_velocity(u_rel, dt, load_m, c_v, p.mix_mu1, p.mix_mu2, p.mix_i0,
                              p.phi_c) + u_wall
    if mode == COUPLED:
        return (math.copysign(coupled_friction_speed(feedback, u_rel, x0, a_dt, dt, p),
                              u_rel) + u_wall)
    return us


@njit(cache=True, inline="always", error_model="numpy")
def friction_before_basal(e, dt, gc, kappa, p_b, k_fluid, k_mix, u_wall, p):
    """:func:`layer_friction` up to the mixture grains' basal friction: the interfaces, the
    Manning friction of the mixture fluid, the drag share and, where it is closed here, the
    basal friction itself. Returns ``(ug, uf, us, uw, share, locked, mode, u_rel, load_m,
    c_v, x0, a_dt, us_lower, feedback)``, ``us_lower`` the mixture grains' own velocity
    where the grain layer is ``locked`` to them (the candidate of
    :func:`_under_saturated_interface`); ``mode`` says what is left of the basal friction of
    the mixture grains:

    - :data:`SOLVED`: nothing (``us`` is the velocity after it);
    - :data:`FIXED_LOAD`: the μ(Iv) friction (Eq. 86) at the fixed load, on the velocity
      ``u_rel`` relative to the bed, with the load per mass ``load_m`` and ``c_v`` =
      Iv/|ū^s| (:func:`graflow.physics.mixture.mu_iv_velocity`);
    - :data:`COUPLED`: the friction with the contact pressure at the new speed
      (:func:`graflow.physics.coupled_friction.coupled_mu_iv_speed`, w = |u_rel|, its
      ``load`` = ``x0`` [Pa], ``a_dt``, the rest from :func:`feedback_coefficients`, which
      ``feedback`` holds; :data:`NO_FEEDBACK` in the other modes).

    In the last two ``us`` is the velocity before the basal friction."""
    hg, hf, hs, hw = e[HG], e[HF], e[HS], e[HW]
    hm = hs + hw
    ug, uf, us, uw = _vel(hg, e[QG]), _vel(hf, e[QF]), _vel(hs, e[QS]), _vel(hw, e[QW])
    mixture = hm > p.h_min
    locked = mixture and hg > 0.0
    if mixture and hf > 0.0:
        uf, us, uw = _over_saturated_interface(e, dt, gc, uf, us, uw, k_fluid, p)
    if hw > 0.0 and k_mix > 0.0:
        uw = manning_velocity(uw - u_wall, dt, k_mix) + u_wall
    us_lower = us
    if locked:  # the joint velocity of the candidate
        us, locked = _under_saturated_interface(e, gc, kappa, ug, us, p)
    share = 0.0
    if hs > 0.0:
        # basal friction of the mixture grains (Eq. 49/64) with the drag; with the grain
        # layer locked to them both decelerate together (the lock is tested after it,
        # _grain_layer_slip); then the fluid follows, ū^f' = ū^f + s (ū^s' − ū^f)
        # (friction_after_basal)
        u_star, load, load_m, share, m_tot = _drag_coupled_velocity(e, dt, kappa, p_b, ug, us,
                                                                    uw, locked, gc, p)
        if load > 0.0:
            mode, us, u_rel, load_m, c_v, x0, a_dt, feedback = _basal_mode(
                e, dt, gc, p_b, u_star, load, load_m, m_tot, u_wall, p)
            return (ug, uf, us, uw, share, locked, mode, u_rel, load_m, c_v, x0, a_dt,
                    us_lower, feedback)
        us = u_star
    return (ug, uf, us, uw, share, locked, SOLVED, 0.0, 0.0, 0.0, 0.0, 0.0, us_lower,
            NO_FEEDBACK)


@borrowing_kernel
def friction_after_basal(e, dt, gc, kappa, ug, uf, us, uw, share, locked, us_lower, k_fluid,
                         u_wall, p):
    """The end of :func:`layer_friction` once the mixture grains' velocity ``us`` is known
    (from :func:`friction_before_basal` or the μ(Iv) solve it asks for): where the grain layer
    was locked to them, whether it stays locked (:func:`_grain_layer_slip`, ``us_lower`` the
    mixture grains' velocity before); the mixture fluid follows its grains through the drag,
    a locked grain layer moves with them, and the pure layers of a cell without a mixture
    feel the basal friction; writes the momenta into e and returns whether the grain layer
    stayed locked."""
    hg, hf, hs, hw = e[HG], e[HF], e[HS], e[HW]
    if locked:
        ug, us, locked = _grain_layer_slip(e, dt, gc, kappa, ug, us_lower, us, uw, share,
                                           u_wall, p)
    if share > 0.0:
        uw += (us - uw) * share
    if not hs + hw > p.h_min:  # basal friction relative to the (moving) bed
        if hg > 0.0:
            normal = gc + kappa * ug * ug
            if normal > 0.0:
                ug = _grain_friction(int(p.grain_law), ug - u_wall, hg, dt, normal, p,
                                     1.0) + u_wall
        if hf > 0.0 and k_fluid > 0.0:
            uf = manning_velocity(uf - u_wall, dt, k_fluid) + u_wall
    e[QG] = hg * ug
    e[QF] = hf * uf
    e[QS] = hs * us
    e[QW] = hw * uw
    return locked


@borrowing_kernel
def layer_friction(e, dt, gc, kappa, p_b, k_fluid, k_mix, u_wall, p):
    """Inter-layer and basal friction of one cell and the Darcy drag of its mixture (implicit
    in the velocities, stopping rule; drag and the mixture grains' basal friction are one
    backward-Euler step, Eqs. 6–7, 49/64).

    Over a mixture thicker than h_min the upper layer, however thin, is held by the
    inter-layer friction (a film of grains rising out of a dilating mixture rides on it).

    ``p_b`` particle basal pressure [Pa] (Eq. 80), ``k_fluid``/``k_mix`` Manning coefficients
    [m-1] of the pure fluid and of the mixture fluid (Eq. 87). Returns nothing; edits e."""
    ug, uf, us, uw, share, locked, mode, u_rel, load_m, c_v, x0, a_dt, us_lower, feedback = (
        friction_before_basal(e, dt, gc, kappa, p_b, k_fluid, k_mix, u_wall, p))
    us = _scalar_basal(dt, mode, us, u_rel, load_m, c_v, x0, a_dt, feedback, u_wall, p)
    friction_after_basal(e, dt, gc, kappa, ug, uf, us, uw, share, locked, us_lower, k_fluid,
                         u_wall, p)
