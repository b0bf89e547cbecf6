"""Friction closures (graflow.physics.friction) against closed forms and their defining
implicit equations; property: friction never reverses the velocity."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from graflow.physics.friction import (coulomb_velocity, inertial_number_per_velocity,
                                      manning_coefficient, manning_velocity,
                                      mu_i_velocity, mu_of_inertial_number)

G = 9.81
velocities = st.floats(-20, 20, allow_nan=False)
steps = st.floats(1e-6, 10.0)
heights = st.floats(1e-4, 5.0)


def test_manning_coefficient_closed_form():
    # k = g n² / h^{4/3}: n = 0.03, h = 0.1 -> 9.81 * 9e-4 / 0.1^{4/3}
    assert math.isclose(manning_coefficient(0.1, G, 0.03, 1e-4), G * 9e-4 / 0.1 ** (4 / 3),
                        rel_tol=1e-14)
    # floored at h_min
    assert manning_coefficient(0.0, G, 0.03, 1e-3) == manning_coefficient(1e-3, G, 0.03, 1e-3)


@given(velocities, steps, st.floats(0.0, 100.0))
def test_manning_solves_its_backward_euler_equation(u_star, dt, k):
    u = manning_velocity(u_star, dt, k)
    assert math.isclose(u + dt * k * abs(u) * u, u_star, rel_tol=1e-12, abs_tol=1e-14)
    assert u * u_star >= 0 and abs(u) <= abs(u_star)


def test_coulomb_by_hand():
    # δ = 30°, N = g: Δu = dt tanδ g = 0.1 * 0.57735 * 9.81 = 0.56638 m/s
    du = 0.1 * math.tan(math.radians(30)) * G
    assert math.isclose(coulomb_velocity(2.0, 0.1, G, math.tan(math.radians(30))), 2.0 - du)
    assert math.isclose(coulomb_velocity(-2.0, 0.1, G, math.tan(math.radians(30))), -2.0 + du)
    assert coulomb_velocity(0.5, 0.1, G, math.tan(math.radians(30))) == 0.0  # |u*| <= Δu
    assert coulomb_velocity(0.5, 0.1, -1.0, 0.6) == 0.5  # no normal load: no friction


@given(velocities, steps, st.floats(0.0, 30.0), st.floats(0.01, 2.0))
def test_coulomb_never_reverses(u_star, dt, normal, tan_delta):
    u = coulomb_velocity(u_star, dt, normal, tan_delta)
    assert u * u_star >= 0 and abs(u) <= abs(u_star)


MU1, MU2 = 0.381863, 0.643468


def _i0(d=0.5e-3, phi=0.6, beta=0.136, ell=0.825e-3):
    return 5 * beta * d / (2 * ell * math.sqrt(phi))


def test_mu_of_i_limits_and_rough_bed_law():
    i0 = _i0()
    assert mu_of_inertial_number(0.0, MU1, MU2, i0) == MU1
    assert math.isclose(mu_of_inertial_number(1e12, MU1, MU2, i0), MU2, rel_tol=1e-9)
    # μ(I) = μ1 + Δμ/(1 + β h/(𝓛 Fr)) (Gray & Edwards 2014) for the Bagnold I
    h, u, d, phi = 3e-3, 0.2, 0.5e-3, 0.6
    gc = G * math.cos(math.radians(29))
    inertial = inertial_number_per_velocity(h, d, phi, gc) * u
    assert math.isclose(inertial, 5 * d * u / (2 * h * math.sqrt(phi * gc * h)), rel_tol=1e-14)
    froude = u / math.sqrt(gc * h)
    rough = MU1 + (MU2 - MU1) / (1 + 0.136 * h / (0.825e-3 * froude))
    assert math.isclose(mu_of_inertial_number(inertial, MU1, MU2, _i0(d, phi)), rough,
                        rel_tol=1e-13)


@settings(max_examples=300)
@given(velocities, steps, heights, st.floats(0.5, 30.0))
def test_mu_i_solves_its_implicit_equation(u_star, dt, h, normal):
    d, phi, i0 = 0.5e-3, 0.6, _i0()
    u = mu_i_velocity(u_star, h, dt, normal, MU1, MU2, i0, d, phi, 1e-4)
    assert u * u_star >= 0 and abs(u) <= abs(u_star)
    if abs(u_star) <= dt * normal * MU1:
        assert u == 0.0  # the static threshold μ(0) = μ1
    else:
        # I over at least one grain diameter (films: graflow.physics.friction.mu_i_velocity)
        mu = mu_of_inertial_number(inertial_number_per_velocity(max(h, d), d, phi, normal)
                                   * abs(u), MU1, MU2, i0)
        assert math.isclose(abs(u) + dt * normal * mu, abs(u_star), rel_tol=1e-10,
                            abs_tol=1e-13)


def test_mu_i_steady_flow_rule_is_a_fixed_point():
    # the steady state: ζ = 29°, h = 3.19914 mm, ū = 0.16899 m/s (5 digits)
    zeta = math.radians(29.0)
    h, u_steady = 3.19914e-3, 0.16899
    for dt in (1e-4, 1e-2, 1.0):
        u = mu_i_velocity(u_steady + dt * G * math.sin(zeta), h, dt, G * math.cos(zeta),
                          MU1, MU2, _i0(), 0.5e-3, 0.6, 1e-4)
        assert abs(u - u_steady) < 5e-6


def test_curvature_raises_the_normal_load():
    # N = g cosζ + κ ū²: a concave bed (κ > 0) brakes more, a convex one less (Eq. 68)
    u_star, dt, td = 3.0, 0.01, 0.5
    flat = coulomb_velocity(u_star, dt, G, td)
    concave = coulomb_velocity(u_star, dt, G + 2.0 * u_star**2, td)
    convex = coulomb_velocity(u_star, dt, G - 0.5 * u_star**2, td)
    assert concave < flat < convex
    assert np.isclose(flat - concave, dt * td * 2.0 * u_star**2)
