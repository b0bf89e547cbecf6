"""Continuity in a vanishing layer (issue 11, part 4): a film of ε = 1e-9, 1e-12, 1e-15 m of the
other medium added to a single-medium run through the two-phase path changes it by an amount
that goes to zero with ε, below 1e-9 relative at ε = 1e-15.

Before the layer weights of graflow.numerics.multilayer (docs/numerics.md, "Vanishing
layers") every film added its ū ∓ √(g cosζ H) to the face speeds, and the change did not
depend on ε: 0.85 % of the largest thickness and 1.6 m/s (Coulomb grains under a water
film), 0.59 % and 0.79 m/s (water over a mixture film), the same at 1e-9 and 1e-15. With the
rule as first proposed (a pair ≤ h_min left out of the face speeds only where another pair at
that edge is thicker than h_min) it still stayed at 1e-6 and 2.6e-3 m/s for every ε: the thin
front, where no pair exceeds h_min, kept the film's speeds.
"""

import copy

import numpy as np
import pytest

from graflow.numerics.boundary import NG, OUTFLOW, WALL
from graflow.numerics.multilayer import AM, AP, N_FX, fluxes_stack
from graflow.numerics.reconstruction import desingularised_velocity
from graflow.schemas import parse_scene
from graflow.two_phase import run_two_phase

H_MIN = 1e-4  # the schema's default h_min (graflow.schemas.numerics)
WATER = {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.01}
RHEOLOGY = {"coulomb": {"kind": "coulomb", "friction_angle": 25.0},
            "mu_i": {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64}}
def _box(value):
    return {"shapes": [{"kind": "box", "start": -1.0, "end": 0.0, "value": value}]}
EPSILONS = (1e-9, 1e-12, 1e-15)


def _scene(medium: str) -> dict:
    """A dam break of one medium, with both sections present (so that the film's medium has
    its parameters): 0.2 m of grains on 30° from a wall, or 0.9 m of water on 5° (Manning
    n = 0.01), for x < 0, on x in [-1, 1] m."""
    data = {"domain": {"origin": -1.0, "length": 2.0, "cells": 200, "left": "wall",
                       "right": "outflow"},
            "fluid": WATER,
            "grains": {"diameter": 1e-3, "density": 2500.0, "volume_fraction": 0.6,
                       "rheology": RHEOLOGY.get(medium, RHEOLOGY["mu_i"])},
            # one scheme for every run: the 'auto' Courant number, θ and integrator depend on
            # the layers a scene holds (Cr 0.5, θ 2, SSP-RK2 for one medium; Cr 0.4, θ 1.3,
            # SSP-RK3 with a film of a second one), and would compare two schemes, not the
            # film's effect. Pinned to the two-phase path's default.
            "numerics": {"end_time": 0.5, "output_interval": 0.1, "courant": 0.4,
                         "limiter_theta": 1.3, "time_integrator": "ssp_rk3"}}
    if medium == "fluid":
        data["bed"] = {"kind": "constant", "inclination": 5.0}
        data["initial"] = {"fluid_layer": {"thickness": _box(0.9)}}
        data["numerics"]["end_time"] = 0.3
    else:
        data["bed"] = {"kind": "constant", "inclination": 30.0}
        data["initial"] = {"grain_layer": {"thickness": _box(0.2)}}
    return data


def _with_film(data: dict, film: str, eps: float):
    data = copy.deepcopy(data)
    layer = {"thickness": {"background": eps}}
    if film == "mixture":
        layer["solid_volume_fraction"] = {"background": 0.585}
    data["initial"][f"{film}_layer"] = layer
    return parse_scene(data)


MAIN = {"coulomb": "grain_layer", "mu_i": "grain_layer", "fluid": "fluid_layer"}
CASES = [  # (single medium, film of the other medium)
    ("coulomb", "fluid"),  # water over grains (it fills their pores: a mixture film)
    ("mu_i", "fluid"),
    ("coulomb", "mixture"),  # a mixture film under grains
    ("mu_i", "mixture"),
    ("fluid", "mixture"),  # a mixture film under water
    ("fluid", "grain"),  # grains under water (they take up water: a mixture film)
]


def _completed(scene):
    r = run_two_phase(scene)
    assert r.status == "completed", r.failure
    return r


def _changes(ref, r, layer):
    """Largest change of the medium's thickness, relative to its largest thickness, and of
    its velocity where the reference is thicker than h_min (below it the velocity is
    desingularised), relative to its largest speed there; over every output time."""
    h0, h1 = ref.fields[f"{layer}_thickness"], r.fields[f"{layer}_thickness"]
    u0, u1 = ref.fields[f"{layer}_velocity"], r.fields[f"{layer}_velocity"]
    wet = h0 > H_MIN
    dh = np.abs(h1 - h0).max() / np.abs(h0).max()
    du = np.abs(u1 - u0)[wet].max()
    return dh, du, du / np.abs(u0[wet]).max()


@pytest.mark.parametrize("medium,film", CASES)
def test_a_vanishing_film_changes_a_single_medium_run_continuously(medium, film, report):
    data = _scene(medium)
    ref = _completed(parse_scene(data))
    layer = MAIN[medium]
    changes = []
    for eps in EPSILONS:
        dh, du, du_rel = _changes(ref, _completed(_with_film(data, film, eps)), layer)
        changes.append((dh, du_rel))
        report(f"{medium}_{film}_film_{eps:.0e}_thickness_change_rel", float(f"{dh:.3e}"))
        report(f"{medium}_{film}_film_{eps:.0e}_velocity_change_m_s", float(f"{du:.3e}"))
    # the criterion: below 1e-9 relative at ε = 1e-15 (measured with ssp_rk3:
    # ≤ 2.3e-12 in thickness, ≤ 6.1e-10 m/s, i.e. ≤ 3e-10 relative, in velocity)
    dh, du_rel = changes[-1]
    assert dh < 1e-9 and du_rel < 1e-9, changes
    # it goes to zero with ε: the layer weights make the change O(ε) (measured: a factor
    # 990–1010 per factor 1000 in ε); a factor 100 still demands at least 2/3 of first order
    for (dh0, du0), (dh1, du1) in zip(changes, changes[1:]):
        assert dh1 <= 1e-2 * dh0 and du1 <= 1e-2 * du0, changes


# --- the face speeds themselves ------------------------------------------------------------

GC = 9.81 * np.cos(np.radians(30.0))
N_TOT = 1 + 2 * NG
FACE = NG - 1  # between cells NG − 1 (− edge: UR) and NG (+ edge: UL)


def _face(minus, plus, left=OUTFLOW):
    """a⁺, a⁻ and the fluxes of fluxes_stack at one face with 8-row edge states minus | plus
    (a wall at the left end makes it the wall face, from the + edge)."""
    UL, UR = np.zeros((8, N_TOT)), np.zeros((8, N_TOT))
    UR[:, FACE], UL[:, FACE + 1] = minus, plus
    H, fx, speed = np.zeros((8, N_TOT)), np.zeros((N_FX, N_TOT)), np.zeros(N_TOT)
    present = sum(1 << p for p in range(4) if max(minus[2 * p], plus[2 * p]) > 0.0)
    fluxes_stack(UL, UR, np.full(N_TOT + 1, GC), H_MIN, left, OUTFLOW, H, np.zeros(N_TOT),
                 speed, present, fx, 0, FACE, FACE + 1)
    return fx[AP, FACE], fx[AM, FACE], H[:, FACE].copy(), speed[FACE]


def _grains(h, u):
    s = np.zeros(8)
    s[0], s[1] = h, h * u
    return s


def _fluid_film(eps):
    s = np.zeros(8)
    s[2] = eps  # at rest
    return s


@pytest.mark.parametrize("plus_h", [0.05, 5e-5, 0.0])  # thick, thinner than h_min, dry
def test_a_resting_film_leaves_the_face_speeds_of_a_moving_layer(plus_h):
    minus, plus = _grains(0.1, 2.0), _grains(plus_h, 1.8)
    ap0, am0, F0, _ = _face(minus, plus)
    for eps in EPSILONS:
        ap, am, F, _ = _face(minus + _fluid_film(eps), plus + _fluid_film(eps))
        # before: a⁻ = 0 − √(g cosζ H) from the resting film (−1.0 m/s where the grains are
        # 0.1 m thick), whatever ε. Now: a± move by the film's weighted share, ε/h_min · c,
        # and by the film's part of H in c, O(ε/H): 1e-4 relative per 1e-9 m of film covers
        # both with a factor > 10 (c ≈ 1 m/s, ε/h_min = 1e-5 at 1e-9)
        assert abs(ap - ap0) <= 1e-4 * eps / 1e-9 * abs(ap0)
        assert abs(am - am0) <= 1e-4 * eps / 1e-9 * max(abs(am0), 1.0)
        # the grains' fluxes change as much (relative to their scale)
        scale = np.abs(F0[:2]).max()
        assert np.abs(F[:2] - F0[:2]).max() <= 1e-4 * eps / 1e-9 * scale


def test_one_layer_and_layers_thicker_than_h_min_keep_the_whole_stack_bound():
    # one layer: ū ± √(g cosζ h) exactly (the single-layer bound, bit for bit; ū
    # desingularised below h_min, as in the kernel)
    ap, am, _, _ = _face(_grains(0.1, 2.0), _grains(5e-5, 1.8))
    c_m, c_p = np.sqrt(GC * 0.1), np.sqrt(GC * 5e-5)
    u_p = desingularised_velocity(5e-5, 5e-5 * 1.8, H_MIN)
    assert ap == max(2.0 + c_m, u_p + c_p) and am == min(2.0 - c_m, u_p - c_p, 0.0)
    # a thin front of two media, both thinner than h_min: the thicker keeps its full speeds,
    # the other ū ± (h / h_thicker) c (here ū = 0 and h / h_thicker = 1/2)
    ap, am, _, _ = _face(_grains(5e-5, 1.0) + _fluid_film(2.5e-5), np.zeros(8))
    c = np.sqrt(GC * (5e-5 + 2.5e-5))
    u = desingularised_velocity(5e-5, 5e-5, H_MIN)
    assert u - c > 0.0  # so that a⁻ comes from the film
    assert ap == u + c and am == pytest.approx(-0.5 * c, rel=1e-15)  # 1e-15: w c rounds
    # both thicker than h_min: every pair's ū ± c of the whole stack, as before
    both = _grains(0.1, 2.0) + _fluid_film(0.01)
    ap, am, _, _ = _face(both, both)
    c = np.sqrt(GC * (0.1 + 0.01))
    assert ap == 2.0 + c and am == -c


def test_the_wall_face_speed_is_continuous_in_a_film():
    # the wall face (speed max |ū| + c over the pairs) with grains sliding into the wall
    plus = _grains(0.1, -1.5)
    _, _, F0, a0 = _face(np.zeros(8), plus, left=WALL)
    for eps in EPSILONS:
        film = _fluid_film(eps)
        film[3] = eps * 3.0  # a film moving faster than the grains
        _, _, F, a = _face(np.zeros(8), plus + film, left=WALL)
        # the film adds its own |ū| (desingularised: 3 (ε/h_min)² · 2, < 1e-9 m/s at 1e-9)
        # and ε/h_min of c, O(ε/H) to c itself; 1e-4 relative per 1e-9 m covers both
        assert abs(a - a0) <= 1e-4 * eps / 1e-9 * a0
        assert abs(F[1] - F0[1]) <= 1e-4 * eps / 1e-9 * abs(F0[1])
        assert F[0] == 0.0 and F[2] == 0.0  # a wall carries no mass


def test_a_film_on_one_edge_changes_the_face_continuously():
    # grains with 0.2 mm of water moving at 2 m/s on the − edge, grains only on the + edge,
    # and a film ε of resting water added on the + edge: as ε → 0 the face must tend to the
    # face without it. With the face's layer weight (the larger edge's, 1 for the water) the
    # + film added its ū − c = −c to a⁻ whatever ε (a jump from 0 to −0.93 m/s; and with a
    # sub-h_min water layer on the − edge, of its weight times c: docs/two-phase.md,
    # Section 6, "Where round-off is amplified"); each edge's own weight makes it ε/h_min c
    water = np.zeros(8)
    water[2], water[3] = 2e-4, 2e-4 * 2.0
    minus = _grains(0.1, 2.0) + water
    plus = _grains(0.1, 1.8)
    ap0, am0, F0, _ = _face(minus, plus)
    c = np.sqrt(GC * 0.1002)
    for eps in EPSILONS:
        ap, am, F, _ = _face(minus, plus + _fluid_film(eps))
        # a± move by at most the film's weighted share of c and its part of H in c
        assert abs(ap - ap0) <= 2.0 * eps / H_MIN * c, (eps, ap, ap0)
        assert abs(am - am0) <= 2.0 * eps / H_MIN * c, (eps, am, am0)
        scale = np.abs(F0).max()
        assert np.abs(F - F0).max() <= 2.0 * eps / H_MIN * scale, (eps, F - F0)
