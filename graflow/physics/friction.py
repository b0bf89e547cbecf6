"""Basal friction of a single layer, integrated over one time step (paper Eqs. 68, 71, 82,
105–107).

Every function returns the depth-averaged velocity after the friction step from the velocity
``u_star`` left by the hyperbolic/gravity step: the friction part of the splitting of Eq. 105,
taken implicitly in the velocity so that the time step is never limited by it and steady flows
(gravity balanced by friction) are fixed points of the scheme. Friction never reverses the sign
of the velocity.

Symbols: ``dt`` time step [s]; ``normal`` the normal acceleration g cosζ + κ ū² [m s-2]
(Eq. 68: the friction's normal load per unit mass, curvature κ included; friction is switched
off where it is not positive, the layer then leaves the bed); ``h`` thickness [m].
"""

import math

from numba import njit

from graflow.physics.elementary import inverse_cube_root


@njit(cache=True, inline="always", error_model="numpy")
def manning_coefficient(h, g, n_manning, h_min):
    """k = g n² / h^{4/3} [m-1] of Eq. 71 with C^f = g n² / h^{1/3} (model-notes typo 2);
    the thickness is floored at h_min. h^{-4/3} = (h^{-1/3})⁴ by
    :func:`graflow.physics.elementary.inverse_cube_root` (no libm call, no division; k to
    ~7 ulp of g n²/(h·cbrt(h)))."""
    r = inverse_cube_root(max(h, h_min))
    r2 = r * r
    return g * n_manning * n_manning * (r2 * r2)


@njit(cache=True, inline="always", error_model="numpy")
def manning_velocity(u_star, dt, k):
    """Backward-Euler Manning friction (Eq. 71): solves u + dt k |u| u = u* exactly,
    u = 2u* / (1 + √(1 + 4 dt k |u*|)), with k from :func:`manning_coefficient`."""
    return 2.0 * u_star / (1.0 + math.sqrt(1.0 + 4.0 * dt * k * abs(u_star)))


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_velocity(u_star, dt, normal, tan_delta):
    """Coulomb friction with the stopping rule of Eqs. 106–107 (σ = tanδ · normal per unit h φ).

    The grains stop when |u*| ≤ dt σ; otherwise |u| = |u*| − dt σ, sign kept.
    """
    if normal <= 0.0:
        return u_star
    du = dt * tan_delta * normal
    if abs(u_star) <= du:
        return 0.0
    return u_star - math.copysign(du, u_star)


@njit(cache=True, inline="always", error_model="numpy")
def inertial_number_per_velocity(h, d, phi, normal):
    """I/|ū| for the Bagnold profile: I = 5 d |ū| / (2 h √(φ normal h)) (Eqs. 81, 83 corrected)."""
    return 5.0 * d / (2.0 * h * math.sqrt(phi * normal * h))


@njit(cache=True, inline="always", error_model="numpy")
def mu_of_inertial_number(inertial, mu1, mu2, i0):
    """μ(I) = μ1 + (μ2 − μ1) I / (I0 + I) (Eq. 82)."""
    return mu1 + (mu2 - mu1) * inertial / (i0 + inertial)


@njit(cache=True, inline="always", error_model="numpy")
def mu_i_velocity(u_star, h, dt, normal, mu1, mu2, i0, d, phi, h_min, gain=1.0):
    """μ(I) friction with the stopping rule (Eqs. 82, 106–107), implicit in |ū|.

    Grains at rest stay at rest while |u*| ≤ dt μ1 normal (the static friction μ(0) = μ1).
    Otherwise v = |u| solves v + dt·normal·μ(c v) = |u*| with c = I/|ū|, which is the
    quadratic c v² + (I0 + c(a μ2 − w)) v + I0 (a μ1 − w) = 0 with a = dt·normal, w = |u*|;
    its single positive root is taken in the cancellation-free form. ``gain`` scales the
    deceleration but not the inertial number: the interface friction between two layers acts
    on their relative velocity with gain 1 + m_upper/m_lower (Eqs. 48–49, E1–E5).
    """
    if normal <= 0.0:
        return u_star
    w = abs(u_star)
    a = dt * normal * gain
    if w <= a * mu1:
        return 0.0
    # the inertial number over at least one grain diameter: a film thinner than a grain is
    # not sheared over its own thickness (docs/model.md, μ(I) on films)
    c = inertial_number_per_velocity(max(h, max(h_min, d)), d, phi, normal)
    bq = i0 + c * (a * mu2 - w)
    cq = i0 * (w - a * mu1)  # minus the constant term, > 0
    disc = math.sqrt(bq * bq + 4.0 * c * cq)
    if bq >= 0.0:
        v = 2.0 * cq / (bq + disc)
    else:
        v = (disc - bq) / (2.0 * c)
    return math.copysign(v, u_star)
