"""Saturated-mixture closures (graflow.physics.mixture) against closed forms, their defining
equations and limits; properties on hypothesis-drawn states: the backward-Euler drag conserves momentum,
the (p_b, tanψ) pair solves Eqs. 73 and 80 together, μ(Iv) friction never reverses."""

import inspect
import math

import numpy as np

from hypothesis import given, settings
from hypothesis import strategies as st

import graflow.physics.mixture as mixture
from graflow.physics.mixture import (IV_MAX, basal_particle_pressure, bulk_velocity,
                                     dilatancy_source, drag_coefficient, drag_per_area,
                                     implicit_drag_share, implicit_drag_share_of_phases,
                                     mixture_shear_rate,
                                     mu_iv_velocities, mu_iv_velocity, mu_of_viscous_number,
                                     viscous_number)

G = 9.81
# Table 2 (Ceccato et al. 2020 case) of the paper, via model-notes
D, RHO_F, ETA, RHO_S = 2.5e-3, 1000.0, 0.02, 2650.0
MU1, MU2, I0, PHI_C = 0.32, 0.7, 0.005, 0.585
K2, K3, K4 = 25.0, 4.09, 1.8
GC = G * math.cos(math.radians(20.0))

# compile (or load from numba's cache) before hypothesis times any example: a cold compile, or
# one slowed by other processes compiling the same cache, would trip its deadline. The
# hypothesis tests also run without a deadline: they test values, not speed.
implicit_drag_share(1.0, 1.0)
basal_particle_pressure(0.1, 0.6, 1.0, RHO_S, RHO_F, GC, ETA, D, PHI_C, K2, K3, K4, True)
mu_iv_velocity(1.0, 0.1, 9.0, 1.0, MU1, MU2, I0, PHI_C)
mu_of_viscous_number(1e-3, MU1, MU2, I0, PHI_C)

velocities = st.floats(-20, 20, allow_nan=False)
heights = st.floats(1e-4, 5.0)
fractions = st.floats(0.3, 0.67)


def _pb(h, phi_s, us, dilatancy=True, rho_s=RHO_S, rho_f=RHO_F, k2=K2, k4=K4, eta=ETA):
    return basal_particle_pressure(h, phi_s, us, rho_s, rho_f, GC, eta, D, PHI_C, k2, K3, k4,
                                   dilatancy)


def _pb_terms(h, phi_s, us, eta=ETA, k2=K2, k4=K4, rho_s=RHO_S, rho_f=RHO_F):
    """P0, E, A, B of the brief, written out independently of the module."""
    p0 = max((rho_s - rho_f) * h * phi_s * GC, 0.0)
    e = k4 * 150 * eta * phi_s**2 / ((1 - phi_s) ** 3 * D**2) * h * abs(us)
    a = K3 * (phi_s - PHI_C)
    b = 3 * K3 * k2 * eta * abs(us) / h
    return p0, e, a, b


# --- drag (Eq. 7) --------------------------------------------------------------------------

def test_drag_coefficient_by_hand():
    # φ^s = 0.6: k = 0.4³ (2.5e-3)² / (150 · 0.36) = 7.4074e-9 m²,
    # C^d = η 0.4²/k = 0.02 · 0.16 / 7.4074e-9 = 4.32e5 kg m-3 s-1
    k = 0.4**3 * D**2 / (150 * 0.36)
    assert math.isclose(drag_coefficient(0.6, ETA, D), ETA * 0.16 / k, rel_tol=1e-13)
    assert math.isclose(drag_coefficient(0.6, ETA, D), 4.32e5, rel_tol=1e-13)
    assert drag_coefficient(0.0, ETA, D) == 0.0  # no grains, no drag


def _momentum_scale(us, uf, ms, mf):
    return abs(ms * us) + abs(mf * uf) + 1e-300


@given(heights, fractions)
def test_drag_per_area_is_the_drag_coefficient_times_the_thickness(h, phi_s):
    hs, hw = h * phi_s, h * (1.0 - phi_s)
    expected = drag_coefficient(phi_s, ETA, D) * h
    assert math.isclose(drag_per_area(hs, hw, 150.0 * ETA / (D * D)), expected, rel_tol=1e-13)
    assert drag_per_area(hs, 0.0, 150.0 * ETA / (D * D)) == math.inf  # no fluid: stiff


def _drag(us, uf, ms, mf, cdh, dt):
    """The backward-Euler drag step built from the share, as the solver applies it (no
    friction: the grains take the combined velocity, the fluid follows)."""
    share = implicit_drag_share(cdh * dt, mf)
    us1 = (ms * us + share * mf * uf) / (ms + share * mf)
    return us1, uf + share * (us1 - uf)


@settings(max_examples=400, deadline=None)
@given(velocities, velocities, st.floats(1e-3, 1e4), st.floats(1e-3, 1e4),
       st.floats(-10, 6), st.floats(1e-6, 10.0))
def test_implicit_drag_solves_the_backward_euler_system(us, uf, ms, mf, log_ldt, dt):
    # λ dt drawn log-uniformly in [1e-10, 1e6]: cdh chosen to hit it
    lam = 10.0**log_ldt / dt
    cdh = lam / (1 / ms + 1 / mf)
    us1, uf1 = _drag(us, uf, ms, mf, cdh, dt)
    # 1e-300: subnormal velocities round to nothing (below any physical meaning)
    vel = abs(us) + abs(uf) + 1e-300
    # momentum: rounding of a few products and sums, ~ eps of the momentum scale
    assert abs(ms * us1 + mf * uf1 - (ms * us + mf * uf)) <= 1e-12 * _momentum_scale(
        us, uf, ms, mf)
    # the fluid's backward-Euler equation m^f (ū^f' − ū^f) + Δt C h (ū^f' − ū^s') = 0, to the
    # rounding of its terms (each velocity difference carries ~eps·vel)
    cdt = cdh * dt
    assert abs(mf * (uf1 - uf) + cdt * (uf1 - us1)) <= 1e-12 * (mf + cdt) * vel
    # the slip decays by 1/(1 + λΔt) (absolute on the velocity scale: each new velocity
    # carries a rounding of order eps·max|u|)
    lam_dt = cdh * (1 / ms + 1 / mf) * dt
    assert abs((uf1 - us1) - (uf - us) / (1.0 + lam_dt)) <= 1e-12 * vel
    # the new velocities lie between the old ones (L-stable and monotone: no overshoot)
    assert min(us, uf) - 1e-12 * vel <= us1 <= max(us, uf) + 1e-12 * vel
    assert min(us, uf) - 1e-12 * vel <= uf1 <= max(us, uf) + 1e-12 * vel


def test_implicit_drag_long_step_gives_common_velocity():
    ms, mf = 2650 * 0.1 * 0.6, 1000 * 0.1 * 0.4
    common = (ms * 1.0 + mf * -0.5) / (ms + mf)
    for dt in (1e9, 1e15, math.inf):
        us1, uf1 = _drag(1.0, -0.5, ms, mf, 4.32e5 * 0.1, dt)
        assert math.isclose(us1, common, rel_tol=1e-9)  # slip 1.5/(1 + λΔt), λΔt ≥ 2e11
        assert math.isclose(uf1, common, rel_tol=1e-9)
    assert implicit_drag_share(math.inf, mf) == 1.0


def test_implicit_drag_by_hand_and_no_drag():
    # ms = mf = 1, cdh = 0.5, dt = 1: λΔt = 1, s = 1/3, slip 2 → 1, mean 0 kept
    assert math.isclose(implicit_drag_share(0.5, 1.0), 1.0 / 3.0, rel_tol=1e-15)
    us1, uf1 = _drag(-1.0, 1.0, 1.0, 1.0, 0.5, 1.0)
    assert math.isclose(us1, -0.5, rel_tol=1e-15) and math.isclose(uf1, 0.5, rel_tol=1e-15)
    assert implicit_drag_share(0.0, 1.0) == 0.0 and implicit_drag_share(-1.0, 1.0) == 0.0
    assert _drag(1.0, 2.0, 1.0, 1.0, 5.0, 0.0) == (1.0, 2.0)


@settings(deadline=None, max_examples=300)
@given(st.floats(1e-6, 3.0), st.floats(1e-6, 3.0), st.floats(1e-7, 1.0),
       st.floats(1e-5, 1.0), st.floats(1e-4, 1e-2))
def test_drag_share_of_phases_is_the_share_of_eq7(hs, hw, dt, eta, d):
    # the one-division form the solver calls equals s(Δt C^d h, m^f) of the reference forms:
    # both are a few roundings of the same ratio, so they agree to a few ulp (1e-14)
    drag_k = mixture.KOZENY_CARMAN * eta / d**2
    ref = implicit_drag_share(dt * drag_per_area(hs, hw, drag_k), RHO_F * hw)
    assert math.isclose(implicit_drag_share_of_phases(dt * drag_k, hs, hw, RHO_F), ref,
                        rel_tol=1e-14, abs_tol=1e-300)


def test_drag_share_of_phases_limits():
    assert implicit_drag_share_of_phases(1.0, 0.0, 0.1, RHO_F) == 0.0  # no grains
    assert implicit_drag_share_of_phases(0.0, 0.1, 0.1, RHO_F) == 0.0  # no drag
    assert implicit_drag_share_of_phases(1.0, 0.1, 1e-200, RHO_F) == 1.0  # hw² underflows
    assert implicit_drag_share_of_phases(1.0, 0.1, 5e-324, RHO_F) == 1.0  # subnormal fluid


# --- particle pressure and dilatancy (Eqs. 73, 79, 80) --------------------------------------

def test_particle_pressure_without_dilatancy_is_eq79():
    # (2650 − 1000) · 0.1 · 0.6 · g cos20° = 99 · 9.2184 = 912.6 Pa
    assert _pb(0.1, 0.6, 1.3, dilatancy=False) == (1650 * 0.1 * 0.6 * GC, 0.0, 0.0)
    assert math.isclose(1650 * 0.1 * 0.6 * GC, 912.62, rel_tol=1e-4)
    # lighter grains than fluid: no contact load (P0 floored)
    assert _pb(0.1, 0.6, 1.3, dilatancy=False, rho_s=900.0) == (0.0, 0.0, 0.0)
    assert _pb(0.0, 0.6, 1.3) == (0.0, 0.0, 0.0)
    assert _pb(-1.0, 0.6, 1.3) == (0.0, 0.0, 0.0)


def test_particle_pressure_at_rest_is_hydrostatic_with_static_dilatancy():
    # u = 0: no excess pore pressure, tanψ = K3 (φ^s − φ^c)
    for phi_s in (0.55, 0.6):
        p_b, tan_psi, p_e = _pb(0.1, phi_s, 0.0)
        assert p_b == 1650 * 0.1 * phi_s * GC
        assert math.isclose(tan_psi, K3 * (phi_s - PHI_C), rel_tol=1e-14)
        assert p_e == 0.0


def test_particle_pressure_by_hand():
    # h = 0.1, φ^s = 0.6, ū^s = 0.5: P0 = 912.62 Pa,
    # E = 1.8 · 150 · 0.02 · 0.36 / (0.064 · 6.25e-6) · 0.1 · 0.5 = 243000 Pa,
    # A = 4.09 · 0.015 = 0.06135, B = 3 · 4.09 · 25 · 0.02 · 0.5 / 0.1 = 30.675 Pa
    p0, e, a, b = _pb_terms(0.1, 0.6, 0.5)
    assert math.isclose(e, 243000.0, rel_tol=1e-12) and math.isclose(b, 30.675, rel_tol=1e-12)
    lin = p0 + e * a
    expected = 0.5 * (lin + math.sqrt(lin * lin + 4 * e * b))
    p_b, tan_psi, p_e = _pb(0.1, 0.6, 0.5)
    assert math.isclose(p_b, expected, rel_tol=1e-14)
    assert math.isclose(tan_psi, a + b / expected, rel_tol=1e-14)
    assert math.isclose(p_e, -e * tan_psi, rel_tol=1e-14)
    assert math.isclose(p_b, p0 - p_e, rel_tol=1e-12)  # Eq. 80: p_b = P0 + E tanψ
    # the velocity enters as |ū^s| (model-notes 5): same pressure flowing either way
    assert _pb(0.1, 0.6, -0.5) == (p_b, tan_psi, p_e)


def _off_or(lo, hi):
    # a switched-off constant or a physical range (subnormal constants only test underflow)
    return st.one_of(st.just(0.0), st.floats(lo, hi))


@settings(max_examples=400, deadline=None)
@given(heights, fractions, velocities, st.floats(1e-4, 1.0), _off_or(1e-3, 50.0),
       _off_or(1e-3, 5.0))
def test_particle_pressure_solves_eqs73_and_80_together(h, phi_s, us, eta, k2, k4):
    p_b, tan_psi, p_e = _pb(h, phi_s, us, eta=eta, k2=k2, k4=k4)
    p0, e, a, b = _pb_terms(h, phi_s, us, eta=eta, k2=k2, k4=k4)
    assert p_b >= 0.0 and math.isfinite(tan_psi) and math.isfinite(p_e)
    if p_b > 0.0:
        # residual of p² − (P0 + E A) p − E B against the size of its terms: rounding only
        lin = p0 + e * a
        scale = p_b * p_b + abs(lin) * p_b + e * b
        assert abs(p_b * p_b - lin * p_b - e * b) <= 1e-12 * scale
        # Eq. 73 with the same p_b, and Eq. 80 with the same tanψ. tanψ = A + B/p_b cancels
        # near φ^s = φ^eq, so its rounding is eps (|A| + B/p_b), amplified by E in Eq. 80
        assert abs(tan_psi - (a + b / p_b)) <= 1e-14 * (abs(a) + b / p_b)
        assert abs(p_b - (p0 + e * tan_psi)) <= 1e-12 * (p_b + p0 + e * (abs(a) + b / p_b))
        assert math.isclose(p_e, -e * tan_psi, rel_tol=1e-14, abs_tol=0.0)
    # shear only ever raises tanψ above the static value (Iv ≥ 0 lowers φ^eq, Eq. 18)
    assert tan_psi >= a - 1e-15
    # dilation lowers the pore pressure, compaction raises it (Eq. 80 with E ≥ 0)
    assert p_e * tan_psi <= 0.0


@settings(deadline=None)
@given(heights, st.floats(0.59, 0.67), st.floats(1e-3, 20.0))
def test_dense_mixture_dilates_and_sucks_in_fluid(h, phi_s, speed):
    # φ^s > φ^c: tanψ ≥ A > 0 for any shear; moving -> E > 0 -> negative excess pore pressure
    p_b, tan_psi, p_e = _pb(h, phi_s, speed)
    assert tan_psi > 0.0 and p_e < 0.0
    assert p_b > _pb(h, phi_s, speed, dilatancy=False)[0]  # grains carry more than Eq. 79


def test_loose_mixture_compacts_and_raises_pore_pressure():
    # φ^s = 0.55 < φ^c, slow flow (Iv ~ 1e-5): tanψ ≈ A < 0, p_e > 0 (toward liquefaction)
    p_b, tan_psi, p_e = _pb(0.1, 0.55, 0.01)
    assert tan_psi < 0.0 and p_e > 0.0
    assert 0.0 < p_b < _pb(0.1, 0.55, 0.01, dilatancy=False)[0]
    # strong loose compaction at K2 = 0 (tanψ = A): P0 + E A < 0 -> full liquefaction, p_b = 0
    p0, e, a, _ = _pb_terms(0.1, 0.55, 0.5, k2=0.0)
    assert p0 + e * a < 0.0
    assert _pb(0.1, 0.55, 0.5, k2=0.0) == (0.0, a, p0)


def test_no_contact_load_and_no_feedback_gives_static_dilatancy():
    # K4 = 0 and neutrally buoyant grains: p_b = 0 under shear, Eq. 73 singular -> tanψ = A
    p_b, tan_psi, p_e = _pb(0.1, 0.6, 1.0, k4=0.0, rho_s=RHO_F)
    assert (p_b, p_e) == (0.0, 0.0) and math.isclose(tan_psi, K3 * (0.6 - PHI_C))


def test_dilatancy_source_by_hand():
    # h = 0.1, ū^s = 0.5: γ̇ = 15 s-1, tanψ = 0.06 -> 0.1 · 15 · 0.06 = 0.09 m/s
    assert math.isclose(dilatancy_source(0.1, mixture_shear_rate(0.5, 0.1), 0.06), 0.09,
                        rel_tol=1e-14)
    assert dilatancy_source(0.1, 15.0, -0.06) < 0.0  # compaction: fluid expelled


# --- shear rate, viscous number, μ(Iv) (Eqs. 85, 86) ---------------------------------------

def test_shear_rate_and_viscous_number_by_hand():
    assert mixture_shear_rate(0.5, 0.1) == 15.0  # 3 · 0.5 / 0.1
    assert mixture_shear_rate(-0.5, 0.1) == 15.0
    assert mixture_shear_rate(0.5, 0.0) == 0.0
    # η γ̇ / p_b = 0.02 · 15 / 300 = 1e-3
    assert math.isclose(viscous_number(ETA, 15.0, 300.0), 1e-3, rel_tol=1e-14)
    assert viscous_number(ETA, 0.0, 0.0) == 0.0
    assert viscous_number(ETA, 0.0, 300.0) == 0.0
    assert viscous_number(ETA, 15.0, 0.0) == IV_MAX == 1e12
    assert viscous_number(ETA, 15.0, -3.0) == IV_MAX
    assert viscous_number(ETA, 15.0, 1e-300) == IV_MAX  # capped, continuous at p_b -> 0+


def test_mu_of_viscous_number_limits_and_value_at_i0():
    assert mu_of_viscous_number(0.0, MU1, MU2, I0, PHI_C) == MU1
    # Iv -> 0: μ -> μ1 like √Iv
    assert abs(mu_of_viscous_number(1e-16, MU1, MU2, I0, PHI_C) - MU1) < 1e-7
    # Iv = I0: μ1 + (μ2 − μ1)/2 + I0 + 2.5 φ^c √I0 = 0.32 + 0.19 + 0.005 + 0.1034 = 0.61842
    at_i0 = MU1 + 0.5 * (MU2 - MU1) + I0 + 2.5 * PHI_C * math.sqrt(I0)
    assert math.isclose(mu_of_viscous_number(I0, MU1, MU2, I0, PHI_C), at_i0, rel_tol=1e-14)
    assert math.isclose(at_i0, 0.618417, rel_tol=1e-5)
    # the printed form of Eq. 86, with I0/Iv + 1 in the denominator
    for iv in (1e-6, 0.3, 40.0):
        printed = MU1 + (MU2 - MU1) / (I0 / iv + 1) + iv + 2.5 * PHI_C * math.sqrt(iv)
        assert math.isclose(mu_of_viscous_number(iv, MU1, MU2, I0, PHI_C), printed,
                            rel_tol=1e-14)


def _residual(u, u_star, dt, load, c_v):
    mu = mu_of_viscous_number(c_v * abs(u), MU1, MU2, I0, PHI_C)
    return abs(u) + dt * load * mu - abs(u_star)


c_vs = st.floats(-8, 10).map(lambda x: 10.0**x)  # Iv per unit speed [s m-1], log-uniform


@settings(max_examples=500, deadline=None)
@given(velocities, st.floats(1e-6, 10.0), st.floats(0.5, 30.0), c_vs)
def test_mu_iv_solves_its_implicit_equation(u_star, dt, load, c_v):
    u = mu_iv_velocity(u_star, dt, load, c_v, MU1, MU2, I0, PHI_C)
    assert u * u_star >= 0 and abs(u) <= abs(u_star)
    if abs(u_star) <= dt * load * MU1:
        assert u == 0.0  # the static threshold μ(0) = μ1
    else:
        assert u != 0.0
        # relative to |u*|: the terms are O(|u*|), the solver stops at |Δs| ≤ 1e-14 s
        # (s = √v), and evaluating the residual rounds at a few eps of |u*|
        assert abs(_residual(u, u_star, dt, load, c_v)) <= 1e-12 * abs(u_star)


@settings(deadline=None)
@given(st.floats(1e-3, 20.0), st.floats(1e-3, 20.0), st.floats(1e-6, 1.0),
       st.floats(0.5, 30.0), c_vs)
def test_mu_iv_is_monotone_in_u_star(w1, w2, dt, load, c_v):
    lo, hi = sorted((w1, w2))
    u_lo = mu_iv_velocity(lo, dt, load, c_v, MU1, MU2, I0, PHI_C)
    u_hi = mu_iv_velocity(hi, dt, load, c_v, MU1, MU2, I0, PHI_C)
    assert u_lo <= u_hi + 1e-13 * hi
    assert mu_iv_velocity(-hi, dt, load, c_v, MU1, MU2, I0, PHI_C) == -u_hi  # odd


def test_mu_iv_threshold_limits_and_no_load():
    dt, load, c_v = 0.01, 9.0, 3 * ETA / (0.1 * 900.0)
    stop = dt * load * MU1  # 0.0288 m/s
    assert mu_iv_velocity(0.99 * stop, dt, load, c_v, MU1, MU2, I0, PHI_C) == 0.0
    assert mu_iv_velocity(-stop, dt, load, c_v, MU1, MU2, I0, PHI_C) == 0.0
    just = mu_iv_velocity(1.01 * stop, dt, load, c_v, MU1, MU2, I0, PHI_C)
    assert 0.0 < just < 0.01 * stop
    assert mu_iv_velocity(2.0, dt, 0.0, c_v, MU1, MU2, I0, PHI_C) == 2.0  # bed not loaded
    assert mu_iv_velocity(2.0, dt, -1.0, c_v, MU1, MU2, I0, PHI_C) == 2.0
    # c_v = 0 (inviscid): plain Coulomb with μ1
    assert math.isclose(mu_iv_velocity(2.0, dt, load, 0.0, MU1, MU2, I0, PHI_C), 2.0 - stop,
                        rel_tol=1e-15)
    # p_b = 0 (c_v = ∞): any motion meets infinite viscous friction
    assert mu_iv_velocity(2.0, dt, load, math.inf, MU1, MU2, I0, PHI_C) == 0.0


def test_mu_iv_steady_flow_is_a_fixed_point():
    # a steady uniform flow with gravity balanced by μ(Iv) friction: u* = u + dt g sinζ
    # with g sinζ = load μ(c_v u) returns u for every dt
    load, c_v, u_steady = 9.0, 3 * ETA / (0.1 * 900.0), 0.4
    drive = load * mu_of_viscous_number(c_v * u_steady, MU1, MU2, I0, PHI_C)
    for dt in (1e-4, 1e-2, 1.0):
        u = mu_iv_velocity(u_steady + dt * drive, dt, load, c_v, MU1, MU2, I0, PHI_C)
        assert math.isclose(u, u_steady, rel_tol=1e-12)


# --- Manning (Eq. 87), bulk velocity (Eq. 40) ----------------------------------------------

def test_bulk_velocity_is_mass_weighted():
    # φ^s = 0.6: ϱ^s = 1590, ϱ^f = 400 -> (1590 · 1 + 400 · 3)/1990 = 2790/1990
    assert math.isclose(bulk_velocity(1.0, 3.0, 0.6, RHO_S, RHO_F), 2790 / 1990, rel_tol=1e-15)
    assert bulk_velocity(2.0, 2.0, 0.6, RHO_S, RHO_F) == 2.0
    assert bulk_velocity(5.0, -1.0, 0.0, RHO_S, RHO_F) == -1.0  # pure fluid
    assert bulk_velocity(5.0, -1.0, 1.0, RHO_S, RHO_F) == 5.0  # pure grains


# --- documentation -------------------------------------------------------------------------

def test_every_public_function_names_its_equation():
    public = [(name, getattr(obj, "py_func", obj)) for name, obj in vars(mixture).items()
              if not name.startswith("_") and callable(obj)]
    own = [(name, f) for name, f in public if inspect.getmodule(f) is mixture]
    # the closures the two-phase kernels call (mu_iv_velocities the batch form of
    # mu_iv_velocity), and the reference forms drag_coefficient, drag_per_area and
    # implicit_drag_share
    assert len(own) == 12
    for name, f in own:
        assert f.__doc__ and "Eq." in f.__doc__, name


@settings(deadline=None, max_examples=200)
@given(st.lists(st.tuples(st.floats(-20, 20), st.floats(-1.0, 50.0), st.floats(0.0, 1e3)),
                min_size=1, max_size=40),
       st.sampled_from([1e-5, 1e-3, 0.1, 10.0]))
def test_batch_mu_iv_is_the_scalar_solve_bit_for_bit(entries, dt):
    # the batch solve (fixed Newton steps, converged entries frozen, stragglers redone one by
    # one) returns exactly the scalar solve's numbers: same start, same steps, same stop
    u, load, c_v = (np.array(column, dtype=float) for column in zip(*entries))
    c_v[::3] = np.inf if len(c_v) > 2 else c_v[::3]  # p_b = 0: grains stopped
    out = np.full(len(u) + 1, -7.0)
    mu_iv_velocities(u, np.full(len(u), dt), load, c_v, MU1, MU2, I0, PHI_C, out, len(u))
    ref = [mu_iv_velocity(u[k], dt, load[k], c_v[k], MU1, MU2, I0, PHI_C) for k in range(len(u))]
    assert out[:-1].tolist() == ref
    assert out[-1] == -7.0  # only the first `count` entries are written


def test_batch_mu_iv_redoes_unconverged_entries():
    # a root that needs more Newton steps than the batch takes (BATCH_NEWTON_STEPS): the
    # scalar solve finishes it, with the same result
    u, load, c_v = np.array([3.0, 0.5]), np.array([9.0, 9.0]), np.array([1e6, 1e-3])
    done, _, qa, qb, r, dmu, s = mixture._mu_iv_start.py_func(u[0], 0.3, load[0], c_v[0], MU1,
                                                              MU2, PHI_C)
    lo, hi, steps, converged = 0.0, s, 0, done
    while not converged:
        steps += 1
        s, lo, hi, converged = mixture._mu_iv_newton.py_func(s, lo, hi, qa, qb, r, dmu, c_v[0], I0)
    assert steps > mixture.BATCH_NEWTON_STEPS  # the entry does reach the fallback
    out = np.zeros(2)
    mu_iv_velocities(u, np.full(2, 0.3), load, c_v, MU1, MU2, I0, PHI_C, out, 2)
    for k in range(2):
        assert out[k] == mu_iv_velocity(u[k], 0.3, load[k], c_v[k], MU1, MU2, I0, PHI_C)
