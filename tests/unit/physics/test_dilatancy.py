"""graflow.physics.dilatancy: the contact pressure solves Eqs. 73 and 80 together with the
φ^eq floor and the effective-stress floor; the exact relaxation solves its logistic equation
and never passes φ*; the friction with the contact pressure at the new speed solves its
implicit equation (hypothesis-drawn states)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from graflow.physics.coupled_friction import coupled_mu_iv_speed
from graflow.physics.dilatancy import (_pressure_of_speed, contact_pressure,
                                       equilibrium_volume_fraction, relaxation_slope,
                                       relaxed_volume_fraction, shear_thickness)
from graflow.physics.mixture import basal_particle_pressure, mu_of_viscous_number

G = 9.81
GC = G * math.cos(math.radians(20.0))
RHO_S, RHO_F, ETA = 2650.0, 1000.0, 0.02
PHI_C, PHI_LO, K2, K3, K4 = 0.585, 0.4, 25.0, 4.09, 1.8
MU1, MU2, I0 = 0.32, 0.7, 0.005


def _pc(h, h_shear, phi, us, p_extra, d, dilatancy=True, phi_lo=PHI_LO):
    return contact_pressure(h, h_shear, phi, us, p_extra, RHO_S, RHO_F, GC, ETA, d, PHI_C,
                            phi_lo, K2, K3, K4, dilatancy)


def test_shear_thickness_is_the_granular_column_and_at_least_a_grain():
    assert shear_thickness(0.05, 0.01, 1e-3) == 0.05 + 0.01
    assert shear_thickness(1e-4, 0.0, 2.5e-3) == 2.5e-3


@settings(max_examples=400)
@given(h=st.floats(1e-3, 1.0), phi=st.floats(0.3, 0.67), us=st.floats(-10, 10),
       p_extra=st.floats(0.0, 1e4), d=st.sampled_from([1e-4, 1e-3, 8e-3]))
def test_contact_pressure_solves_eqs73_and_80_with_its_floors(h, phi, us, p_extra, d):
    hs = shear_thickness(h, 0.0, d)
    pc, tp, pe = _pc(h, hs, phi, us, p_extra, d)
    p0 = (RHO_S - RHO_F) * h * phi * GC
    e = K4 * 150 * ETA * phi ** 2 / ((1 - phi) ** 3 * d ** 2) * h * abs(us)
    assert pc >= 0.0
    assert math.isclose(pe, p0 + p_extra - pc, rel_tol=1e-12, abs_tol=1e-9)
    if pc > 0.0:  # Eq. 80: p_c = P0 + p_extra + E tanψ
        assert math.isclose(pc, p0 + p_extra + e * tp, rel_tol=1e-9, abs_tol=1e-9 * (1 + e))
        # Eq. 73 with φ^eq = max(φ^c − K2 η γ̇/p_c, φ_lo)
        phi_eq = max(PHI_C - K2 * ETA * 3 * abs(us) / hs / pc, PHI_LO)
        assert math.isclose(tp, K3 * (phi - phi_eq), rel_tol=1e-9, abs_tol=1e-12)


def test_contact_pressure_reduces_to_the_printed_form():
    # h_γ = h, no extra load and no floor: the paper's Eqs. 73 and 80 (physics.mixture)
    for phi, us in ((0.6, 0.5), (0.56, 0.3), (0.59, 2.0)):
        a = _pc(0.1, 0.1, phi, us, 0.0, 2.5e-3, phi_lo=-1e9)
        b = basal_particle_pressure(0.1, phi, us, RHO_S, RHO_F, GC, ETA, 2.5e-3, PHI_C, K2,
                                    K3, K4, True)
        for x, y in zip(a, b):
            assert math.isclose(x, y, rel_tol=1e-12)


def test_without_dilatancy_the_contact_pressure_is_the_buoyant_load():
    assert _pc(0.1, 0.1, 0.6, 3.0, 50.0, 1e-3, dilatancy=False) == (
        (RHO_S - RHO_F) * 0.1 * 0.6 * GC + 50.0, 0.0, 0.0)


@settings(max_examples=300)
@given(phi0=st.floats(0.3, 0.67), phi_star=st.floats(0.4, 0.585), rate=st.floats(0.0, 1e6),
       dt=st.floats(1e-6, 10.0))
def test_relaxation_is_monotone_and_never_passes_phi_star(phi0, phi_star, rate, dt):
    phi = relaxed_volume_fraction(phi0, phi_star, rate, dt)
    lo, hi = min(phi0, phi_star), max(phi0, phi_star)
    assert lo <= phi <= hi
    assert relaxed_volume_fraction(phi_star, phi_star, rate, dt) == phi_star


def test_relaxation_solves_its_logistic_equation():
    # dφ/dt = −k φ (φ − φ*): the exact solution against a fine RK4 integration
    phi0, phi_star, k, T = 0.62, 0.55, 40.0, 0.05
    y, n = phi0, 20000
    f = lambda y: -k * y * (y - phi_star)
    h = T / n
    for _ in range(n):
        k1 = f(y); k2 = f(y + h * k1 / 2); k3 = f(y + h * k2 / 2); k4 = f(y + h * k3)
        y += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    assert math.isclose(relaxed_volume_fraction(phi0, phi_star, k, T), y, rel_tol=1e-12)


def test_equilibrium_and_slope():
    # at rest φ* = φ^c; under fast shear of a light load it is floored at φ_lo
    assert equilibrium_volume_fraction(0.1, 0.1, 0.6, 0.0, 0.0, RHO_S, RHO_F, GC, ETA, PHI_C,
                                       PHI_LO, K2) == PHI_C
    assert equilibrium_volume_fraction(1e-3, 1e-3, 0.6, 10.0, 0.0, RHO_S, RHO_F, GC, ETA,
                                       PHI_C, PHI_LO, K2) == PHI_LO
    assert relaxation_slope(0.02, 0.6, 0.59, K3) == 0.02 / (0.6 - 0.59)
    assert relaxation_slope(-0.02, 0.6, 0.59, K3) == K3  # opposite signs: K3


@settings(max_examples=400)
@given(w=st.floats(1e-4, 10.0), a_dt=st.floats(1e-7, 1e-2), phi=st.floats(0.45, 0.65),
       e1=st.floats(0.0, 1e8), load=st.floats(0.0, 5e3), relax=st.sampled_from([0.0, 1e-3]),
       rate_terms=st.sampled_from([0.0, 1.0]))
def test_friction_at_the_new_speed_solves_its_implicit_equation(w, a_dt, phi, e1, load, relax,
                                                                rate_terms):
    h_shear = 0.05
    q = 3 * ETA / h_shear
    args = (load, e1, K3 * (phi - PHI_C), K3, K2 * q, q, phi, PHI_C, PHI_LO, MU1, MU2, I0,
            rate_terms, 0.675, 3.0 / h_shear, relax)
    v = coupled_mu_iv_speed(w, a_dt, *args)
    assert 0.0 <= v <= w
    if v == 0.0:  # stopped: the static friction μ1 p_c(0) holds it
        assert w <= a_dt * MU1 * max(load, 0.0) * (1 + 1e-12)
        return
    from graflow.physics.dilatancy import _relaxed_at_speed

    phi1 = _relaxed_at_speed(v, load, e1, K3, K2 * q, phi, PHI_C, PHI_LO, 0.675,
                             3.0 / h_shear, relax)
    x, _, _ = _pressure_of_speed(v, load, e1, K3 * (phi1 - PHI_C), K3, K2 * q, phi1, PHI_C,
                                 PHI_LO)
    # μ(Iv) p_c with Iv = q v/p_c (Eq. 86), written as μ1 p + (μ2 − μ1) p q v/(I0 p + q v)
    # + q v + (5/2) φ^c √(p q v), finite as p_c → 0
    force = MU1 * x + (MU2 - MU1) * x * q * v / (I0 * x + q * v)
    if rate_terms:
        force += q * v + 2.5 * PHI_C * math.sqrt(x * q * v)
        if x > 1e-6:  # the same, from the module's μ(Iv)
            assert math.isclose(force, mu_of_viscous_number(q * v / x, MU1, MU2, I0, PHI_C) * x,
                                rel_tol=1e-9)
    # the residual of v + a_dt F(v) = w, to the solver's tolerance (a last Newton step
    # |Δs| ≤ 1e-7 s: quadratic without the relaxation, error ≲ 60 (1e-7)² s; with it the
    # steps are inexact, error ≤ 2e-7 s, residual ≲ 2 × 2e-7 w: coupled_friction.NEWTON_TOL)
    tol = 1e-8 if relax == 0.0 else 1e-6
    assert abs(v + a_dt * force - w) <= tol * w + 1e-12
