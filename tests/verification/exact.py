"""Closed-form solutions used by the verification tests (each with its source)."""

import numpy as np

G = 9.81


def stoker(x, t, h0=1.0, hr=0.1, g=G, hm=0.39617, um=2.32135, shock=3.10513):
    """Stoker (1957) wet dam break at x = 0: rarefaction, constant state (hm, um), shock.

    hm, um and the shock speed for h0 = 1 m, hr = 0.1 m are the values of the issue
    (roots of the Rankine–Hugoniot/Riemann-invariant system, 5 significant digits)."""
    c0 = np.sqrt(g * h0)
    cm = np.sqrt(g * hm)
    fan = (2.0 * c0 - x / t) ** 2 / (9.0 * g)
    return np.where(x < -c0 * t, h0,
                    np.where(x < (um - cm) * t, fan, np.where(x < shock * t, hm, hr)))


def stoker_state(h0=1.0, hr=0.1, g=G):
    """(hm, um, shock speed) solved to machine precision: u_m = 2(c0 − cm) (Riemann invariant
    through the fan) and the shock's Rankine–Hugoniot conditions."""
    from scipy.optimize import brentq

    c0 = np.sqrt(g * h0)

    def rh_momentum(hm):
        um = 2.0 * (c0 - np.sqrt(g * hm))
        s = hm * um / (hm - hr)
        # momentum jump: s (hm um - 0) = hm um² + g hm²/2 − g hr²/2
        return s * hm * um - (hm * um**2 + 0.5 * g * (hm**2 - hr**2))

    hm = brentq(rh_momentum, hr * (1 + 1e-9), h0 * (1 - 1e-9), xtol=1e-15)
    um = 2.0 * (c0 - np.sqrt(g * hm))
    return hm, um, hm * um / (hm - hr)


def ritter(x, t, h0=1.0, g=G):
    """Ritter (1892) dam break onto a dry bed at x = 0."""
    c0 = np.sqrt(g * h0)
    fan = (2.0 * c0 - x / t) ** 2 / (9.0 * g)
    return np.where(x < -c0 * t, h0, np.where(x < 2.0 * c0 * t, fan, 0.0))


def mangeney(x, t, h0, slope_deg, friction_deg, g=G):
    """Mangeney et al. (2000) Coulomb dam break on an incline (θ > δ), x = 0 at the dam.

    Returns (h, u): the Ritter solution in the frame sliding with acceleration
    m = g (sinθ − cosθ tanδ), with c0 = √(g cosθ h0)."""
    th, de = np.radians(slope_deg), np.radians(friction_deg)
    m = g * (np.sin(th) - np.cos(th) * np.tan(de))
    c0 = np.sqrt(g * np.cos(th) * h0)
    xi = x - 0.5 * m * t * t
    h = np.where(xi < -c0 * t, h0,
                 np.where(xi < 2 * c0 * t, (2 * c0 - xi / t) ** 2 / (9 * g * np.cos(th)), 0.0))
    u = np.where(xi < -c0 * t, m * t,
                 np.where(xi < 2 * c0 * t, 2.0 / 3.0 * (xi / t + c0) + m * t, 0.0))
    return h, u


def thacker_planar(x, t, radius, h_centre, amplitude, g=G):
    """Thacker (1981) planar oscillation in a parabolic bowl z = x²/(2R), frictionless:
    the free surface stays a plane and the water body sloshes as a whole,

        h = max(0, h_c − (x − X)²/(2R)),  u = X'(t) where wet,  X = A cos ωt,  ω = √(g/R).

    (Substituting u = X', h = h_c − (x − X)²/(2R) into the shallow-water equations over that
    bowl: mass gives (x − X)(X' − u)/R = 0 and momentum X'' = −g X/R.) The wet span is
    X ± √(2 R h_c). Returns (h, u) with u = NaN where dry."""
    w = np.sqrt(g / radius)
    centre = amplitude * np.cos(w * t)
    h = np.maximum(0.0, h_centre - (np.asarray(x) - centre) ** 2 / (2.0 * radius))
    u = np.where(h > 0.0, -amplitude * w * np.sin(w * t), np.nan)
    return h, u


def spreading_cap_half_width(t, h0, half_width, slope_deg, g=G):
    """Half-width ℓ(t) and its rate ℓ'(t) of the parabolic cap of :func:`parabolic_cap`,
    from ℓ'' = K/ℓ² (K = 3/2 g cosθ M, M = 4/3 h0 ℓ0 the cap's area), ℓ(0) = ℓ0, ℓ'(0) = 0.
    Energy: ℓ'² = 2K (1/ℓ0 − 1/ℓ); time: t = √(ℓ0³/2K) (√(s(s − 1)) + arcosh √s), s = ℓ/ℓ0,
    inverted by Brent's method."""
    from scipy.optimize import brentq

    area = 4.0 / 3.0 * h0 * half_width
    k = 1.5 * g * np.cos(np.radians(slope_deg)) * area
    scale = np.sqrt(half_width**3 / (2.0 * k))

    def time_of(s):
        return scale * (np.sqrt(s * (s - 1.0)) + np.arccosh(np.sqrt(s)))

    if t == 0.0:
        return half_width, 0.0
    hi = 2.0
    while time_of(hi) < t:
        hi *= 2.0
    s = brentq(lambda s: time_of(s) - t, 1.0, hi, xtol=1e-15, rtol=1e-15)
    ell = s * half_width
    return ell, np.sqrt(max(0.0, 2.0 * k * (1.0 / half_width - 1.0 / ell)))


def parabolic_cap(x, t, h0, half_width, u0, slope_deg, friction_deg, x0=0.0, g=G):
    """Savage & Hutter (1989) parabolic cap: a Coulomb granular mass (earth pressure
    coefficient 1) on a uniform incline θ > δ, released with a parabolic profile of height
    h0 and half-width ℓ0 at x0 and a uniform velocity u0 > 0. While every grain moves
    downslope (u > 0, checked by the caller) the friction is the constant force g cosθ tanδ
    per unit mass and the similarity solution is exact:

        h = h0 ℓ0/ℓ (1 − ξ²) for |ξ| < 1,  u = u0 + m t + ξ ℓ',  ξ = (x − x_c)/ℓ,
        x_c = x0 + u0 t + m t²/2,  m = g (sinθ − cosθ tanδ),

    with ℓ(t) of :func:`spreading_cap_half_width` (substitute in the shallow-water equations
    with pressure ½ g cosθ h²: mass holds for any ℓ, momentum gives x_c'' = m and
    ℓ'' = 2 g cosθ h_c/ℓ = K/ℓ²). Returns (h, u), u = NaN where dry."""
    th, de = np.radians(slope_deg), np.radians(friction_deg)
    m = g * (np.sin(th) - np.cos(th) * np.tan(de))
    ell, rate = spreading_cap_half_width(t, h0, half_width, slope_deg, g=g)
    xi = (np.asarray(x) - (x0 + u0 * t + 0.5 * m * t * t)) / ell
    inside = np.abs(xi) < 1.0
    h = np.where(inside, h0 * half_width / ell * (1.0 - xi**2), 0.0)
    u = np.where(inside, u0 + m * t + xi * rate, np.nan)
    return h, u


def cell_averages(profile, edges, samples=64):
    """Cell averages of ``profile(x)`` over the cells between ``edges`` (midpoint rule with
    ``samples`` points per cell: for a profile with one kink per cell the error is
    O(Δx²/samples²) of its slope jump)."""
    edges = np.asarray(edges, dtype=float)
    dx = np.diff(edges)
    offsets = (np.arange(samples) + 0.5) / samples
    xs = edges[:-1, None] + dx[:, None] * offsets[None, :]
    return profile(xs).mean(axis=1)


def observed_orders(resolutions, errors):
    """log2 ratios of successive errors for doubling resolutions, and the least-squares
    slope of log(error) against log(N)."""
    e = np.asarray(errors, dtype=float)
    n = np.asarray(resolutions, dtype=float)
    pairwise = np.log(e[:-1] / e[1:]) / np.log(n[1:] / n[:-1])
    fit = -np.polyfit(np.log(n), np.log(e), 1)[0]
    return pairwise, fit
