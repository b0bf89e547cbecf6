"""Axisymmetric geometry (domain.geometry = 'axisymmetric', x = r): a level lake stays at
rest, volume ∫ h 2πr dr is conserved exactly (also at 28 g), and the axisymmetric dam break
(the Webb et al. 2024 pure-water cylinder: r0 = 0.054 m, h0 = 0.05 m) converges under
refinement towards a converged reference (N = 3200, at 28 g N = 1600; no closed form)."""

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

R0, H0, LENGTH, T = 0.054, 0.05, 0.3, 0.15


def _cylinder(cells, flux="central_upwind", **media):
    data = {"domain": {"length": LENGTH, "cells": cells, "left": "wall", "right": "wall",
                       "geometry": "axisymmetric"},
            "numerics": {"end_time": T, "output_interval": 0.05, "flux": flux}}
    data.update(media) if media else data.update(
        {"fluid": {}, "initial": {"fluid_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": 0.0, "end": R0, "value": H0}]}}}})
    return parse_scene(data)


def test_level_lake_stays_at_rest(flux):
    scene = parse_scene({"domain": {"length": 1.0, "cells": 100, "left": "wall", "right": "wall",
                                    "geometry": "axisymmetric"},
                         "fluid": {}, "initial": {"fluid_layer": {"thickness": {"background": 0.3}}},
                         "numerics": {"end_time": 2.0, "flux": flux}})
    r = run(scene)
    assert np.abs(r.fields["fluid_layer_velocity"]).max() < 1e-12


def test_volume_is_conserved_in_the_plane_of_revolution(flux):
    r = run(_cylinder(300, flux))
    h = r.fields["fluid_layer_thickness"]
    dr = r.x[1] - r.x[0]
    vol = (h * 2 * np.pi * r.x).sum(axis=1) * dr
    assert np.abs(vol / vol[0] - 1).max() < 1e-12
    assert abs(vol[0] - np.pi * R0**2 * H0) < 0.02 * vol[0]  # the cells' staircase of r0


def test_two_phase_axisymmetric_conserves_both_phases():
    scene = _cylinder(300, fluid={}, grains={"diameter": 4e-3, "rheology": {
        "kind": "mu_i", "mu1": 0.4, "mu2": 0.6}}, initial={"mixture_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": R0, "value": H0}]},
            "solid_volume_fraction": {"background": 0.6}}})
    r = run(scene)
    f = r.fields
    dr = r.x[1] - r.x[0]
    w = 2 * np.pi * r.x * dr
    hm, phi = f["mixture_layer_thickness"], f["mixture_layer_solid_volume_fraction"]
    grains = ((0.6 * f["grain_layer_thickness"] + hm * phi) * w).sum(axis=1)
    fluid = ((f["fluid_layer_thickness"] + hm * (1 - phi)) * w).sum(axis=1)
    assert np.abs(grains / grains[0] - 1).max() < 1e-12
    assert np.abs(fluid / fluid[0] - 1).max() < 1e-12


@pytest.mark.slow
def test_axisymmetric_dam_break_converges(flux, report):
    ref = run(_cylinder(3200, flux)).fields["fluid_layer_thickness"][-1]
    errors = []
    cells = (100, 200, 400, 800)
    for n in cells:
        r = run(_cylinder(n, flux))
        h = r.fields["fluid_layer_thickness"][-1]
        coarse = ref.reshape(n, -1).mean(axis=1)
        dr = LENGTH / n
        errors.append(float(np.sum(np.abs(h - coarse) * 2 * np.pi * r.x) * dr))
    order = -np.polyfit(np.log(cells), np.log(errors), 1)[0]
    report(f"axisymmetric_dam_break_{flux}_L1_errors_m3", [float(f"{e:.3g}") for e in errors])
    report(f"axisymmetric_dam_break_{flux}_observed_order", round(float(order), 3))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert order > 0.8  # a dry front: first order, as the plane Ritter problem
    # the radial spreading thins the flow: h at the axis falls below the plane dam break's
    # 4 h0/9 ... and the front is behind the plane 2 c0 t
    r = run(_cylinder(400, flux))
    h = r.fields["fluid_layer_thickness"][-1]
    assert r.x[h > 1e-4].max() < R0 + 2 * np.sqrt(9.81 * H0) * T


# --- the same cylinder at 28 g (the Webb et al. centrifuge's highest level) -----------------

G28 = 275.448  # m s-2: N = 28.08, data/webb-2024/Experimental_Conditions.txt
T28 = T * np.sqrt(9.81 / G28)  # the 1 g end time on the fall time scale √(h0/g)


def _cylinder_28g(cells, flux):
    data = _cylinder(cells, flux).model_dump(mode="json")
    data["numerics"] |= {"gravity": G28, "end_time": T28, "output_interval": T28 / 3}
    return parse_scene(data)


def _with_numerics(scene, numerics):
    data = scene.model_dump(mode="json")
    data["numerics"] |= numerics
    return parse_scene(data)


def test_28g_dam_break_keeps_its_volume_and_is_the_1g_one_on_its_time_scale(flux):
    """Volume ∫ h 2πr dr to 1e-12 at 28 g; without bed friction the shallow-water equations
    hold h(r, t) at gravity g as h(r, t √(g/g1)) at g1, so the 28 g cylinder at T √(9.81/g)
    is the 1 g one at T."""
    r28 = run(_cylinder_28g(300, flux))
    h = r28.fields["fluid_layer_thickness"]
    dr = r28.x[1] - r28.x[0]
    vol = (h * 2 * np.pi * r28.x).sum(axis=1) * dr
    assert np.abs(vol / vol[0] - 1).max() < 1e-12
    # same steps, each Δt and speed scaled by √(g/g1) in floating point: round-off only
    # (measured 5.9e-17 m after 476 steps at 300 cells; 1e-12 m leaves room for other
    # platforms). Checked at a stated scheme, Cr 0.4, θ 1.3: at the single-medium default
    # (Cr 0.5, θ 2) the two runs also take the same steps (394) and agree to 1e-16 m until
    # the front thins to h_min, where the dry-cell threshold turns the round-off into
    # 2.5e-12 m (central-upwind) and 6.3e-12 m (low-dissipation) by T (at Cr 0.49, θ 2
    # 3.8e-10 m): a property of the wet/dry switch at h_min, not of the gravity scaling.
    pinned = {"courant": 0.4, "limiter_theta": 1.3}
    h28 = run(_with_numerics(_cylinder_28g(300, flux), pinned)).fields["fluid_layer_thickness"]
    h1 = run(_with_numerics(_cylinder(300, flux), pinned)).fields["fluid_layer_thickness"][-1]
    assert np.abs(h28[-1] - h1).max() < 1e-12


def test_28g_dam_break_converges_to_a_fine_reference(flux, report):
    """L1 error of h at T28 against N = 1600, falling with the resolution at first order or
    better (a dry front, as the plane Ritter problem)."""
    ref = run(_cylinder_28g(1600, flux)).fields["fluid_layer_thickness"][-1]
    cells = (100, 200, 400)
    errors = []
    for n in cells:
        r = run(_cylinder_28g(n, flux))
        coarse = ref.reshape(n, -1).mean(axis=1)
        errors.append(float(np.sum(np.abs(r.fields["fluid_layer_thickness"][-1] - coarse)
                                   * 2 * np.pi * r.x) * LENGTH / n))
    order = -np.polyfit(np.log(cells), np.log(errors), 1)[0]
    report(f"axisymmetric_dam_break_28g_{flux}_L1_errors_m3",
           [float(f"{e:.3g}") for e in errors])
    report(f"axisymmetric_dam_break_28g_{flux}_observed_order", round(float(order), 3))
    assert all(b < a for a, b in zip(errors, errors[1:]))
    assert order > 0.8  # first order at a dry front (the 1 g test's bound)
