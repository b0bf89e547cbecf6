"""The stiff source step of the mixture (graflow.numerics.mixture_sources.layer_friction):
the Darcy drag and the basal Coulomb friction of the mixture grains are one backward-Euler
step — its result solves both implicit momentum equations, with the friction inside its
Coulomb bound when the grains stick (issue 4: the drum's long-time state no longer depends
on Δt)."""

import math

import numpy as np
import pytest

from graflow.numerics import mixture_params as P
from graflow.numerics.mixture_sources import layer_friction
from graflow.physics.mixture import drag_coefficient
from graflow.schemas import parse_scene
from graflow.two_phase import parameters

GC = 9.81 * math.cos(math.radians(20.0))
HS, HW = 0.06, 0.04  # mixture grains and fluid [m]: φ^s = 0.6


def _params(friction_angle):
    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 4},
        "fluid": {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.0},
        "grains": {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "coulomb", "friction_angle": 30.0}},
        # without dilatancy the contact pressure is the fixed p_b these tests pass (with it,
        # the friction takes its pressure at the new speed: tests/unit/physics/test_dilatancy.py)
        "mixture": {"dilatancy": False,
                    "rheology": {"kind": "coulomb", "friction_angle": friction_angle}},
        "initial": {"mixture_layer": {"thickness": {"background": 0.1},
                                      "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.1}})
    return parameters(scene)


def _step(p, us, uw, dt, p_b, u_wall):
    e = np.array([0.0, 0.0, 0.0, 0.0, HS, HS * us, HW, HW * uw])
    layer_friction(e, dt, GC, 0.0, p_b, 0.0, 0.0, u_wall, p)
    return e[5] / HS, e[7] / HW


@pytest.mark.parametrize("u_wall", [0.0, 0.3])
@pytest.mark.parametrize("dt", [1e-4, 1e-2, 1.0])
def test_sliding_grains_solve_the_implicit_drag_and_friction_equations(dt, u_wall):
    p = _params(10.0)
    rho_s, rho_f = p[P.RHO_S], p[P.RHO_F]
    ms, mf = rho_s * HS, rho_f * HW
    cdt = dt * drag_coefficient(0.6, p[P.ETA], p[P.DIAM]) * (HS + HW)
    p_b = (rho_s - rho_f) * HS * GC  # buoyant weight (Eq. 79)
    us0, uw0 = 4.0, 6.0
    us, uw = _step(p, us0, uw0, dt, p_b, u_wall)
    assert us > u_wall  # still sliding: the Coulomb force is μ p_b, against ū^s' − u_wall
    friction = dt * p[P.MIX_TAN_DELTA] * p_b
    scale = (ms + mf + cdt) * 10.0  # momentum scale of the equations (velocities ≲ 10 m/s)
    # m^s (ū^s' − ū^s) = −Δt μ p_b + Δt C h (ū^f' − ū^s'); m^f (ū^f' − ū^f) = −Δt C h (ū^f' − ū^s')
    assert abs(ms * (us - us0) + friction - cdt * (uw - us)) <= 1e-12 * scale
    assert abs(mf * (uw - uw0) + cdt * (uw - us)) <= 1e-12 * scale


@pytest.mark.parametrize("u_wall", [0.0, 0.3])
def test_sticking_grains_need_less_than_the_coulomb_bound(u_wall):
    p = _params(40.0)
    rho_s, rho_f = p[P.RHO_S], p[P.RHO_F]
    ms, mf = rho_s * HS, rho_f * HW
    dt = 0.05
    cdt = dt * drag_coefficient(0.6, p[P.ETA], p[P.DIAM]) * (HS + HW)
    p_b = (rho_s - rho_f) * HS * GC
    us0, uw0 = u_wall + 0.05, u_wall - 0.02
    us, uw = _step(p, us0, uw0, dt, p_b, u_wall)
    assert us == u_wall  # the grains stick to the bed
    assert abs(mf * (uw - uw0) + cdt * (uw - us)) <= 1e-12 * (mf + cdt)
    # the friction impulse that holds them lies inside the Coulomb bound Δt μ p_b
    impulse = -(ms * (us - us0) - cdt * (uw - us))
    assert abs(impulse) <= dt * p[P.MIX_TAN_DELTA] * p_b


def test_no_drag_without_mixture_fluid_and_no_friction_without_load():
    p = _params(10.0)
    e = np.array([0.0, 0.0, 0.0, 0.0, HS, HS * 2.0, 0.0, 0.0])
    layer_friction(e, 0.01, GC, 0.0, (p[P.RHO_S] - p[P.RHO_F]) * HS * GC, 0.0, 0.0, 0.0, p)
    expected = 2.0 - 0.01 * p[P.MIX_TAN_DELTA] * (p[P.RHO_S] - p[P.RHO_F]) * GC / p[P.RHO_S]
    assert math.isclose(e[5] / HS, expected, rel_tol=1e-14)
    # no load (p_b = 0): the step is the pure backward-Euler drag, momentum kept
    us, uw = _step(p, 1.0, 2.0, 0.01, 0.0, 0.0)
    ms, mf = p[P.RHO_S] * HS, p[P.RHO_F] * HW
    assert math.isclose(ms * us + mf * uw, ms * 1.0 + mf * 2.0, rel_tol=1e-14)
    cdt = 0.01 * drag_coefficient(0.6, p[P.ETA], p[P.DIAM]) * (HS + HW)
    lam_dt = cdt * (1 / ms + 1 / mf)
    assert math.isclose(uw - us, 1.0 / (1.0 + lam_dt), rel_tol=1e-12)
