"""Dimensional consistency: Froude similarity of whole runs, on both paths.

Every term of the model is dimensionally consistent (docs/model.md), so a run is unchanged
in form when its units change. Two similarities that keep every dimensionless group of the
model (Froude number, tanζ, δ, μ1, μ2, I, Iv, φ, K2, K3, K4, Manning's friction number)
are checked with factors λ = 4, whose square roots are exact in binary:

* **gravity** (a centrifuge at λ g, as Webb et al.'s columns): g → λ g, t → t/√λ,
  u → √λ u, lengths kept; the viscosity η → √λ η (the drag η/(ρ d²) Δu and Iv = η γ̇/p
  scale with it), Manning's n → n/√λ (g n² u²/h^{4/3} is an acceleration);
* **length** (a model λ times larger at the same g): x, h, d, h_min, the μ(I) length
  scale → λ times, t → √λ t, u → √λ u, η → λ^{3/2} η, n → λ^{1/6} n (not exact in
  binary: its rounding is the only error this scaling starts with).

A constant with a dimension buried in a kernel (a velocity, time or length threshold not
taken relative to the scene's own scales) or a term whose dimension is wrong breaks the
similarity at the size of that term; dimensionless coefficients it cannot see (a wrong
factor 2 keeps the dimensions). The runs take the same number of steps (the CFL time step
scales with them) and their fields agree to round-off. Tolerances: measured 0 (one medium,
both scalings, without Manning; 1.5e-14 with it under the length scaling) and 9.7e-13 …
2.3e-12 on two phases (the largest over the fields, each relative to its largest value; the
dilating mixture amplifies round-off, docs/two-phase.md Section 6); the test allows 1e-13
on one medium and 1e-10 on two phases. A hard-coded 3 mm floor in the shear thickness
(`physics.dilatancy.shear_thickness`, a mutation tried on a scratch tree) gives 1.0 under
the length scaling.

Scenes: a 0.1 m box released on a table bed from 25° to 5° with an outflow (one medium:
water with Manning, Coulomb and μ(I) grains, each face flux; 200 cells, t = 0.6 s); the dense and loose
saturated columns of `saturated_column_dense.yaml` (140 cells of 0.28 m, t = 0.5 s); and
each on an axisymmetric level domain, released as a disc (the hoop terms: measured 0 …
3.3e-15 on one medium, 7.5e-14 … 1.1e-12 on two phases).
"""

import json
import math
from functools import partial

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

from .conftest import saturated_column

LAM = 4.0
ROOT = math.sqrt(LAM)
TOL_ONE, TOL_TWO = 1e-13, 1e-10


def _one_medium(kind, gravity=1.0, length=1.0, cells=200, flux="central_upwind"):
    """The slope release at factors ``gravity`` (on g) and ``length`` (on lengths)."""
    n_factor = length ** (1 / 6) / math.sqrt(gravity)
    d = 1e-3 * length
    media = {
        "manning": {"fluid": {"manning_n": 0.03 * n_factor}},
        "coulomb": {"grains": {"diameter": d, "rheology": {"kind": "coulomb",
                                                           "friction_angle": 20.0}}},
        "mu_i": {"grains": {"diameter": d, "rheology": {
            "kind": "mu_i", "mu1": 0.381863, "mu2": 0.643468, "length_scale": 1e-3 * length}}},
    }[kind]
    layer = "fluid_layer" if kind == "manning" else "grain_layer"
    end = 0.6 * math.sqrt(length / gravity)
    return parse_scene({
        "domain": {"origin": -length, "length": 2.0 * length, "cells": cells, "left": "wall",
                   "right": "outflow"},
        "bed": {"kind": "table", "x": [-length, length], "inclination": [25.0, 5.0]},
        **media,
        "initial": {layer: {"thickness": {"background": 0.0, "shapes": [
            {"kind": "box", "start": -0.9 * length, "end": -0.5 * length,
             "value": 0.1 * length}]}}},
        "numerics": {"end_time": end, "output_times": [0.0, end / 2, end],
                     "gravity": 9.81 * gravity, "h_min": 1e-4 * length, "flux": flux}})


def _two_phase(phi_s0, gravity=1.0, length=1.0, cells=140):
    d = saturated_column(0.0, 0.28 * length, cells, 0.0, 0.04 * length, height=0.06 * length,
                         phi_s0=phi_s0, end_time=0.5 * math.sqrt(length / gravity),
                         gravity=9.81 * gravity, h_min=1e-4 * length)
    d["grains"]["diameter"] *= length
    d["grains"]["rheology"]["length_scale"] *= length
    d["fluid"]["viscosity"] *= length ** 1.5 * math.sqrt(gravity)
    d["fluid"]["manning_n"] *= length ** (1 / 6) / math.sqrt(gravity)
    return parse_scene(d)


def _axisymmetric(scene):
    """The same scene on an axisymmetric level domain (r from the axis, a wall there), the
    release a disc of 0.2 of the domain's radius: the hoop terms and the r-weights of the
    fluxes (dimension 1/r) are then in every update."""
    d = json.loads(scene.to_json())
    d["domain"].update(origin=0.0, geometry="axisymmetric", left="wall")
    d["bed"] = {"kind": "constant", "inclination": 0.0}
    for layer in ("grain_layer", "fluid_layer", "mixture_layer"):
        if d["initial"].get(layer):
            d["initial"][layer]["thickness"]["shapes"][0].update(
                start=0.0, end=0.2 * d["domain"]["length"])
    return parse_scene(d)


GEOMETRIES = {"plane": lambda scene: scene, "axisymmetric": _axisymmetric}


def _defect(base, scaled, length_factor, velocity_factor):
    """Largest relative difference of every field of ``scaled`` from ``base`` in its units."""
    assert base.status == scaled.status == "completed"
    assert base.steps == scaled.steps
    out = {}
    for name, values in base.fields.items():
        factors = {"_velocity": velocity_factor, "_thickness": length_factor,
                   "_pressure": velocity_factor ** 2}  # a pressure is ρ u² (Froude)
        factor = next((f for end, f in factors.items() if name.endswith(end)), 1.0)
        other = scaled.fields[name]
        scale = np.nanmax(np.abs(other))
        if scale > 0.0:
            out[name] = float(np.nanmax(np.abs(values * factor - other)) / scale)
    return out


def _similarity(build, geometry):
    """``{"gravity": defects, "length": defects}`` of the scene ``build(gravity=, length=)``
    on ``geometry``, each scaled run against the unscaled one (:func:`_defect`)."""
    shape = GEOMETRIES[geometry]
    base = run(shape(build()))
    return {"gravity": _defect(base, run(shape(build(gravity=LAM))), 1.0, ROOT),
            "length": _defect(base, run(shape(build(length=LAM))), LAM, ROOT)}


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("kind", ["manning", "coulomb", "mu_i"])
def test_one_medium_is_similar_under_gravity_and_length(kind, geometry, flux, report):
    for label, defects in _similarity(partial(_one_medium, kind, flux=flux), geometry).items():
        report(f"similarity_{kind}_{geometry}_{flux}_{label}",
               float(f"{max(defects.values()):.2g}"))
        assert max(defects.values()) <= TOL_ONE, (label, defects)


@pytest.mark.parametrize("geometry", sorted(GEOMETRIES))
@pytest.mark.parametrize("phi_s0", [0.6, 0.55], ids=["dense", "loose"])
def test_two_phases_are_similar_under_gravity_and_length(phi_s0, geometry, report):
    for label, defects in _similarity(partial(_two_phase, phi_s0), geometry).items():
        assert {"mixture_layer_thickness", "basal_excess_pore_pressure"} <= set(defects)
        report(f"similarity_two_phase_{phi_s0}_{geometry}_{label}",
               float(f"{max(defects.values()):.2g}"))
        assert max(defects.values()) <= TOL_TWO, (label, defects)
