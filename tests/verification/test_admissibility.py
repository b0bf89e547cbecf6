"""Admissibility of the two-phase state after every stiff sub-step (issue 11): on random cell
states, the stiff operator of a stage (settling, pore filling of grains and of films, the φ_max
cap, friction with the drag and the contact pressure at the new speed, the dilatancy
relaxation; the sequence of numerics.mixture_stepper.update_stack) keeps every thickness ≥ 0, 0 ≤ φ^s ≤ φ_max where a
mixture is present, the effective stress p_c ≥ 0 with p_e ≤ the buoyant overburden, and each
phase's volume to round-off; and a run of random states keeps them at every output time."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from graflow.numerics import mixture_params as P
from graflow.numerics.mixture_sources import (bed_pressure, buoyant_weight, cap_packing,
                                              dilatancy_active, dilatancy_relaxation,
                                              fill_film_pores, layer_friction, mix_pure_layers,
                                              settle_dilute_mixture)
from graflow.schemas import parse_scene
from graflow.two_phase import parameters

GC = 9.81 * math.cos(math.radians(20.0))


def _params(diameter, law, k4):
    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 10},
        "fluid": {"viscosity": 1e-3, "manning_n": 0.01},
        "grains": {"diameter": diameter, "rheology": {"kind": "mu_i", "mu1": 0.4, "mu2": 0.7}},
        "mixture": {"k4": k4, "rheology": ({"kind": "coulomb", "friction_angle": 30.0}
                                           if law == "coulomb" else {"kind": "mu_iv"})},
        "initial": {"mixture_layer": {"thickness": {"background": 0.01},
                                      "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 1.0}})
    return parameters(scene)


def _volumes(e, phi_g):
    return phi_g * e[0] + e[4], e[2] + e[6]


thick = st.one_of(st.just(0.0), st.floats(1e-6, 1e-3), st.floats(1e-3, 0.2))


@settings(max_examples=600, deadline=None)
@given(hg=thick, hf=thick, hm=thick, phi=st.floats(0.01, 0.9),
       ug=st.floats(-5, 5), uf=st.floats(-5, 5), us=st.floats(-5, 5), uw=st.floats(-5, 5),
       dt=st.sampled_from([1e-5, 1e-3, 1e-1, 1.0]), kappa=st.floats(-2.0, 2.0),
       diameter=st.sampled_from([1e-4, 2.5e-3, 8e-3]), law=st.sampled_from(["mu_iv", "coulomb"]),
       k4=st.sampled_from([0.0, 1.8]))
def test_stiff_operator_keeps_the_state_admissible(hg, hf, hm, phi, ug, uf, us, uw, dt, kappa,
                                                   diameter, law, k4):
    p = _params(diameter, law, k4)
    phi_g, phi_max, h_min = p[P.PHI_G], p[P.PHI_MAX], p[P.H_MIN]
    hs, hw = hm * phi, hm * (1.0 - phi)
    e = np.array([hg, hg * ug, hf, hf * uf, hs, hs * us, hw, hw * uw])
    grains0, fluid0 = _volumes(e, phi_g)
    settle_dilute_mixture(e, p[P.PHI_SETTLE], phi_g)
    mix_pure_layers(e, phi_g)
    fill_film_pores(e, p)
    cap_packing(e, p)
    layer_friction(e, dt, GC, kappa, buoyant_weight(e, GC, p), 0.0, 0.0, 0.0, p)
    dilatancy_relaxation(e, dt, GC, kappa, 0.0, p)
    assert np.isfinite(e).all(), e
    assert min(e[0], e[2], e[4], e[6]) >= 0.0, e
    grains, fluid = _volumes(e, phi_g)
    # both phases to round-off (a few ulp of the largest volume moved)
    assert abs(grains - grains0) <= 1e-13 * max(grains0, 1e-300) + 1e-300
    assert abs(fluid - fluid0) <= 1e-13 * max(fluid0, 1e-300) + 1e-300
    mixture = e[4] + e[6]
    if mixture > h_min and e[6] > 0.0:
        assert 0.0 <= e[4] / mixture <= phi_max * (1 + 1e-12), e
        pc, _, pe, p_extra = bed_pressure(e, GC, kappa, 0.0, p)
        assert pc >= 0.0
        # the excess pore pressure at most liquefies: p_e ≤ P0 + p_extra (round-off 1e-12);
        # a mixture that does not dilate (a film not thicker than a grain) has none, p_e = 0,
        # also where the curvature lifts it off its bed (P0 + p_extra < 0)
        overburden = buoyant_weight(e, GC, p) + p_extra
        if dilatancy_active(e, p):
            assert pe <= overburden + 1e-12 * max(abs(overburden), 1.0)
        else:
            # (p_c = P0 + p_extra ≥ 0: P0 as h^m φ^s here, as h^s in buoyant_weight, an ulp)
            assert pe == 0.0
            assert abs(pc - max(overburden, 0.0)) <= 1e-12 * max(abs(overburden), 1.0)


def test_run_of_a_dilating_and_a_compacting_column_stays_admissible():
    # dense and loose 0.1 mm columns, whose pore pressures are the largest of the Δt study:
    # φ^s ≤ φ_max, p_c ≥ 0 and p_e ≤ buoyant overburden at every output time
    for phi0 in (0.62, 0.5):
        scene = parse_scene({
            "domain": {"length": 0.4, "cells": 80, "left": "wall", "right": "wall"},
            "fluid": {"viscosity": 0.02},
            "grains": {"diameter": 1e-4, "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
            "initial": {"mixture_layer": {
                "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.04,
                                          "value": 0.06}]},
                "solid_volume_fraction": {"background": phi0}}},
            "numerics": {"end_time": 0.3, "output_interval": 0.01}})
        from graflow.solver import run

        r = run(scene)
        assert r.status == "completed"
        f = r.fields
        hm = f["mixture_layer_thickness"]
        phi = np.nan_to_num(f["mixture_layer_solid_volume_fraction"])
        present = hm > scene.numerics.h_min
        assert (phi[present] <= scene.mixture.max_volume_fraction * (1 + 1e-12)).all()
        assert (f["basal_particle_pressure"] >= 0.0).all()
        g = scene.numerics.gravity
        rho_s, rho_f = scene.grains.density, scene.fluid.density
        overburden = ((rho_s - rho_f) * hm * phi * g
                      + rho_s * scene.grains.volume_fraction * f["grain_layer_thickness"] * g)
        assert (f["basal_excess_pore_pressure"] <= overburden * (1 + 1e-9) + 1e-9).all()
