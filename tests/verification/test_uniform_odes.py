"""Spatially uniform layers on a periodic domain: every flux difference vanishes and the
solver integrates the ODE du/dt = g sinζ − friction(u) (Eqs. 68, 71). Each friction law is
compared with an independent solution of that ODE (closed form or scipy's solve_ivp at
rtol 1e-11).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from graflow.physics.mixture import implicit_drag_share
from graflow.solver import run

from .conftest import fluid_scene, grain_scene
from .exact import observed_orders

G = 9.81


def _uniform(kind, h, u0, slope, end, length, times, rheology=None, bed_velocity=0.0,
             **media):
    sections = dict(domain={"origin": 0.0, "length": length, "cells": 4, "left": "periodic",
                            "right": "periodic"},
                    bed={"kind": "constant", "inclination": slope, "velocity": bed_velocity},
                    numerics={"end_time": end, "output_times": list(times), "courant": 0.4},
                    **media)
    if kind == "fluid":
        return fluid_scene(4, {"background": h}, end, velocity={"background": u0}, **sections)
    return grain_scene(4, {"background": h}, end, rheology,
                       velocity={"background": u0}, **sections)


def _velocity_series(result, layer):
    u = result.fields[f"{layer}_velocity"]
    assert np.ptp(u, axis=1).max() == 0.0  # stays exactly uniform
    return u[:, 0]


def test_coulomb_accelerates_exactly():
    # ζ = 35° > δ = 25°: u = u0 + m t, m = g (sinζ − cosζ tanδ); the splitting is exact for
    # constant forces, tolerance 1e-12 relative (round-off over ~100 steps)
    times = np.linspace(0, 1, 6)
    scene = _uniform("grains", 0.05, 0.3, 35.0, 1.0, 0.4, times,
                     rheology={"kind": "coulomb", "friction_angle": 25.0})
    r = run(scene)
    m = G * (np.sin(np.radians(35)) - np.cos(np.radians(35)) * np.tan(np.radians(25)))
    np.testing.assert_allclose(_velocity_series(r, "grain_layer"), 0.3 + m * r.times,
                               rtol=1e-12)


def test_coulomb_stops_in_finite_time_and_stays_stopped():
    # ζ = 20° < δ = 30°, u0 = 1 m/s: u = u0 + m t (m < 0) until t_s = u0/|m|, then 0 exactly
    m = G * (np.sin(np.radians(20)) - np.cos(np.radians(20)) * np.tan(np.radians(30)))
    t_s = 1.0 / -m
    times = np.array([0.0, 0.5, 0.9, 1.1, 2.0, 5.0]) * t_s
    scene = _uniform("grains", 0.01, 1.0, 20.0, times[-1], 0.04, times,
                     rheology={"kind": "coulomb", "friction_angle": 30.0})
    r = run(scene)
    u = _velocity_series(r, "grain_layer")
    before = r.times < 0.95 * t_s  # more than one step (Δt ≈ 0.006 t_s) before the stop
    np.testing.assert_allclose(u[before], 1.0 + m * r.times[before], rtol=1e-12)
    assert np.all(u[r.times > 1.05 * t_s] == 0.0)


def _manning_exact(t, a, k, u0):
    un = np.sqrt(a / k)
    return un * np.tanh(np.sqrt(a * k) * t + np.arctanh(u0 / un))


def test_manning_approaches_normal_velocity(report):
    # ζ = 5°, n = 0.03 s m^-1/3, h = 0.1 m: u' = a − k u², a = g sinζ, k = g n² / h^{4/3};
    # exact u = u_n tanh(√(ak) t + artanh(u0/u_n)). The implicit friction step is first order
    # in Δt during the transient (asserted order ≥ 0.9) and exact at the fixed point u_n.
    a = G * np.sin(np.radians(5.0))
    k = G * 0.03**2 / 0.1 ** (4.0 / 3.0)
    times = np.linspace(0, 4.0, 9)
    errors, dts = [], []
    for length in (4.0, 2.0, 1.0, 0.5):
        scene = _uniform("fluid", 0.1, 0.0, 5.0, 4.0, length, times,
                         fluid={"manning_n": 0.03})
        r = run(scene)
        u = _velocity_series(r, "fluid_layer")
        errors.append(np.abs(u - _manning_exact(r.times, a, k, 0.0)).max())
        dts.append(4.0 / r.steps)
    _, order = observed_orders(1.0 / np.array(dts), errors)
    report("manning_ode_max_errors", [float(f"{e:.3g}") for e in errors])
    report("manning_ode_order_in_dt", float(f"{order:.3f}"))
    assert order >= 0.9 and errors[-1] < 5e-3 * np.sqrt(a / k)
    # the normal velocity is a fixed point of the scheme: start there, stay there
    scene = _uniform("fluid", 0.1, np.sqrt(a / k), 5.0, 4.0, 1.0, times,
                     fluid={"manning_n": 0.03})
    u = _velocity_series(run(scene), "fluid_layer")
    np.testing.assert_allclose(u, np.sqrt(a / k), rtol=1e-13)


def test_coulomb_on_a_moving_bed_drags_the_grains_to_its_speed():
    # a level bed moving at V = 0.5 m/s under grains at rest: the friction acts on u − V, so
    # u = μ g t (δ = 30°) until t_s = V/(μ g), then the grains ride on the bed, u = V exactly
    # (the stopping rule on the relative velocity); the moving-bed loop of the binding
    v_bed, mu = 0.5, np.tan(np.radians(30.0))
    t_s = v_bed / (mu * G)
    times = np.array([0.0, 0.3, 0.8, 1.2, 3.0]) * t_s
    scene = _uniform("grains", 0.01, 0.0, 0.0, times[-1], 0.04, times,
                     rheology={"kind": "coulomb", "friction_angle": 30.0},
                     bed_velocity=v_bed)
    r = run(scene)
    u = _velocity_series(r, "grain_layer")
    before = r.times < 0.95 * t_s
    np.testing.assert_allclose(u[before], mu * G * r.times[before], rtol=1e-12)
    assert np.all(u[r.times > 1.05 * t_s] == v_bed)


def test_manning_on_a_moving_bed_relaxes_to_its_speed():
    # water at rest on a level bed moving at V: w = u − V obeys w' = −k|w|w, w = w0/(1 + k|w0|t)
    # with w0 = −V; first order in Δt (the implicit step, as on a still bed), and u = V is a
    # fixed point
    v_bed, n, h = 0.4, 0.03, 0.1
    k = G * n**2 / h ** (4.0 / 3.0)
    times = np.linspace(0, 4.0, 9)
    errors, dts = [], []
    for length in (4.0, 2.0, 1.0):
        scene = _uniform("fluid", h, 0.0, 0.0, 4.0, length, times, bed_velocity=v_bed,
                         fluid={"manning_n": n})
        r = run(scene)
        u = _velocity_series(r, "fluid_layer")
        errors.append(np.abs(u - (v_bed - v_bed / (1.0 + k * v_bed * r.times))).max())
        dts.append(4.0 / r.steps)
    _, order = observed_orders(1.0 / np.array(dts), errors)
    assert order >= 0.9 and errors[-1] < 1e-2 * v_bed
    scene = _uniform("fluid", h, v_bed, 0.0, 4.0, 1.0, times, bed_velocity=v_bed,
                     fluid={"manning_n": n})
    assert np.all(_velocity_series(run(scene), "fluid_layer") == v_bed)


MU_I = {"kind": "mu_i", "mu1": 0.381863, "mu2": 0.643468, "beta": 0.136,
        "length_scale": 0.825e-3}
H_STEADY, U_STEADY = 3.19914e-3, 0.16899  # the steady flow rule values


def _mu_i_rhs(h, d=0.5e-3, phi=0.6, zeta=np.radians(29.0)):
    gc = G * np.cos(zeta)
    i0 = 5 * MU_I["beta"] * d / (2 * MU_I["length_scale"] * np.sqrt(phi))

    def rhs(_t, y):
        inertial = 5 * d * abs(y[0]) / (2 * h * np.sqrt(phi * gc * h))
        mu = MU_I["mu1"] + (MU_I["mu2"] - MU_I["mu1"]) * inertial / (i0 + inertial)
        return [G * np.sin(zeta) - mu * gc * np.sign(y[0])]

    return rhs


def test_mu_i_reaches_steady_flow_rule(report):
    times = np.concatenate([np.linspace(0, 2.0, 21), [10.0, 20.0]])
    ode = solve_ivp(_mu_i_rhs(H_STEADY), (0, 20.0), [0.0], t_eval=times, rtol=1e-11,
                    atol=1e-14, method="LSODA")
    errors, dts = [], []
    for length in (0.02, 0.01, 0.005):
        scene = _uniform("grains", H_STEADY, 0.0, 29.0, 20.0, length, times,
                         grains={"diameter": 0.5e-3}, rheology=MU_I)
        r = run(scene)
        u = _velocity_series(r, "grain_layer")
        errors.append(np.abs(u - ode.y[0]).max())
        dts.append(20.0 / r.steps)
    _, order = observed_orders(1.0 / np.array(dts), errors)
    report("mu_i_ode_max_errors", [float(f"{e:.3g}") for e in errors])
    report("mu_i_ode_order_in_dt", float(f"{order:.3f}"))
    assert order >= 0.9
    # steady state: the value to its 5 digits, and the ODE's own limit
    assert abs(u[-1] - U_STEADY) < 5e-6
    assert abs(ode.y[0][-1] - U_STEADY) < 5e-6


@pytest.mark.parametrize("slope", [0.0, 10.0])
def test_frictionless_fluid_accelerates_with_g_sin(slope):
    scene = _uniform("fluid", 0.2, 0.1, slope, 1.0, 1.0, np.linspace(0, 1, 5))
    r = run(scene)
    np.testing.assert_allclose(_velocity_series(r, "fluid_layer"),
                               0.1 + G * np.sin(np.radians(slope)) * r.times, rtol=1e-12)


def test_implicit_drag_converges_to_the_exponential_at_first_order(report):
    # n backward-Euler steps of Δt/n against the exact relaxation e^{−λΔt} of the slip
    # (λΔt = 2): first order, error ∝ 1/n
    ms, mf, cdh, dt = 1.0, 1.0, 1.0, 1.0
    exact = 2.0 * math.exp(-2.0)
    errors = []
    for n in (8, 16, 32, 64):
        us, uf = -1.0, 1.0
        for _ in range(n):
            share = implicit_drag_share(cdh * dt / n, mf)
            us = (ms * us + share * mf * uf) / (ms + share * mf)
            uf += share * (us - uf)
        errors.append(abs((uf - us) - exact))
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    report("implicit_drag_observed_orders", [round(o, 3) for o in orders])
    assert all(0.95 < o < 1.05 for o in orders), orders  # 1 + O(1/n): 0.969 at n = 8
