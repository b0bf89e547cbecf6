"""The friction of a grain layer riding on the mixture grains (under-saturated regime, Eqs.
48–49) solved jointly with the mixture grains' basal friction and the Darcy drag
(graflow.numerics.mixture_sources._grain_layer_slip, issue 11).

With Coulomb laws at the interface and at the bed, one backward-Euler step of the three bodies
(grain layer, mixture grains, mixture fluid) is a linear complementarity problem with a unique
solution: each contact either sticks with an impulse inside its Coulomb bound or slides with
the bound against its slip. The oracle solves all nine stick/slide combinations as linear
systems and keeps the consistent one; the solver's step must reproduce it to round-off. A lock
decided on the interface alone, before the basal friction, missed it and made the step jump
where the lock began (the dense 2.5 mm column's Δt order fell to 0.8: docs/two-phase.md,
Section 6); with μ(I) at the interface the step must at least be continuous there."""

import itertools
import math

import numpy as np
import pytest

from graflow.numerics import mixture_params as P
from graflow.numerics.mixture_sources import layer_friction
from graflow.schemas import parse_scene
from graflow.two_phase import parameters

GC = 9.81 * math.cos(math.radians(20.0))


def _params(grains="coulomb"):
    rheology = ({"kind": "coulomb", "friction_angle": 30.0} if grains == "coulomb"
                else {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64})
    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 4},
        "fluid": {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.0},
        "grains": {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
                   "rheology": rheology},
        # the printed equations (no slip bound) and a fixed contact pressure (no dilatancy)
        "mixture": {"dilatancy": False, "slip_limit": False,
                    "rheology": {"kind": "coulomb", "friction_angle": 20.0}},
        "initial": {"mixture_layer": {"thickness": {"background": 0.1},
                                      "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.1}})
    return parameters(scene)


def _step(p, hg, hs, hw, ug, us, uw, dt, u_wall):
    """One friction step of a cell holding a grain layer over a mixture; (ug, us, uw) after."""
    e = np.array([hg, hg * ug, 0.0, 0.0, hs, hs * us, hw, hw * uw])
    p_b = (p[P.RHO_S] - p[P.RHO_F]) * hs * GC  # buoyant weight (Eq. 79)
    layer_friction(e, dt, GC, 0.0, p_b, 0.0, 0.0, u_wall, p)
    return e[1] / hg, e[5] / hs, e[7] / hw


def _oracle(p, hg, hs, hw, ug, us, uw, dt, u_wall):
    """The backward-Euler step of the three bodies with both Coulomb contacts, by cases.

    Masses per area M^g = ρ^s φ^g h^g, M^s = ρ^s h^s, M^f = ρ^f h^w; unknowns the new
    velocities and the interface and basal impulses J_i, J_b:
    M^g (u_g' − u_g) = −J_i, M^s (u_s' − u_s) = J_i − J_b + D (u_w' − u_s'),
    M^f (u_w' − u_w) = −D (u_w' − u_s'), D = Δt K (h^s)²/h^w (Eq. 7);
    bounds c_i = Δt tanδ_g M^g g cosζ, c_b = Δt tanδ_m (p_b + M^g g cosζ)."""
    rho_s, rho_f = p[P.RHO_S], p[P.RHO_F]
    mg, ms, mf = rho_s * p[P.PHI_G] * hg, rho_s * hs, rho_f * hw
    d = dt * p[P.DRAG_K] * hs * hs / hw
    ci = dt * p[P.GRAIN_TAN_DELTA] * mg * GC
    cb = dt * p[P.MIX_TAN_DELTA] * ((rho_s - rho_f) * hs * GC + mg * GC)
    found = []
    for si, sb in itertools.product((0, 1, -1), repeat=2):
        # x = (ug', us', uw', Ji, Jb)
        a = np.zeros((5, 5))
        b = np.zeros(5)
        a[0] = [mg, 0, 0, 1, 0]
        b[0] = mg * ug
        a[1] = [0, ms + d, -d, -1, 1]
        b[1] = ms * us
        a[2] = [0, -d, mf + d, 0, 0]
        b[2] = mf * uw
        if si == 0:
            a[3] = [1, -1, 0, 0, 0]
        else:
            a[3, 3], b[3] = 1.0, si * ci
        if sb == 0:
            a[4, 1], b[4] = 1.0, u_wall
        else:
            a[4, 4], b[4] = 1.0, sb * cb
        x = np.linalg.solve(a, b)
        slip, rel = x[0] - x[1], x[1] - u_wall
        tol = 1e-12
        ok_i = abs(x[3]) <= ci * (1 + tol) if si == 0 else si * slip > 0
        ok_b = abs(x[4]) <= cb * (1 + tol) if sb == 0 else sb * rel > 0
        if ok_i and ok_b:
            found.append(x[:3])
    assert found, "no consistent case"
    return found[0]


def _states(count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        hs = rng.uniform(0.01, 0.06)
        phi = rng.uniform(0.5, 0.6)
        dt = 10.0 ** rng.uniform(-4, -1.5)
        u_wall = rng.choice([0.0, 0.3])
        # speeds relative to the bed and slips from a few times the Coulomb change per step
        # (Δt g cosζ tanδ) down to rest, or up to 2 m/s: both contacts stick and slide
        us = u_wall + (rng.uniform(-2.0, 2.0) if rng.uniform() < 0.5
                       else rng.uniform(-1.0, 1.0) * dt * GC)
        ug, uw = us + rng.uniform(-3.0, 3.0, 2) * dt * GC
        yield rng.uniform(1e-3, 0.05), hs, hs * (1 - phi) / phi, ug, us, uw, dt, u_wall


def test_the_step_is_the_solution_of_the_three_body_complementarity_problem():
    p = _params()
    scale = 2.0  # velocities up to 2 m/s
    worst = 0.0
    cases = {"locked": 0, "sliding": 0, "at rest": 0}
    for state in _states(400, 20261224):
        got = np.array(_step(p, *state))
        want = _oracle(p, *state)
        worst = max(worst, float(np.max(np.abs(got - want))))
        cases["locked" if got[0] == got[1] else "sliding"] += 1
        cases["at rest"] += got[1] == state[-1]
    # round-off of the eliminations (velocities ~1, masses over 2 decades): 1e-12 of the scale
    assert worst <= 1e-12 * scale, worst
    # the interface locks and slides, and the mixture grains stop, in the sample
    assert min(cases.values()) >= 40, cases


@pytest.mark.parametrize("grains", ["coulomb", "mu_i"])
@pytest.mark.parametrize("u_wall", [0.0, 0.3])
def test_the_step_is_continuous_where_the_grain_layer_locks(grains, u_wall):
    p = _params(grains)
    hg, hs, hw, us, uw, dt = 0.01, 0.03, 0.02, 1.0, 0.9, 5e-3
    # the grain layer's speed from far below the locking range to far above it
    ugs = np.linspace(0.0, 2.0, 4001)
    out = np.array([_step(p, hg, hs, hw, ug, us, uw, dt, u_wall) for ug in ugs])
    locked = out[:, 0] == out[:, 1]
    assert locked.any() and not locked.all()  # the sweep crosses the lock boundary
    # the step is 1-Lipschitz in ug with these masses (each output changes by at most the
    # change of the input): a jump at the lock boundary would be O(Δt g tanδ) = 1e-2 m/s,
    # 20 times the sweep's step of 5e-4 m/s
    step = ugs[1] - ugs[0]
    assert np.max(np.abs(np.diff(out, axis=0))) <= 1.0 * step + 1e-14
