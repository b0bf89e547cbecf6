"""The two-phase, two-layer model: degeneracy to the single-medium paths, uniform layers
against an ODE oracle of graflow's own closures, conservation through every regime and
transition, and the regime transitions the paper describes."""

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.two_phase import run_two_phase

from .conftest import fluid_scene, grain_scene
from .mixture_ode import UniformMixture

WATER = {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.0}
GRAINS = {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
          "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}}


# --- degeneracy -------------------------------------------------------------------------

@pytest.mark.parametrize("case", ["fluid", "coulomb", "mu_i"])
def test_one_medium_through_the_two_phase_path_equals_the_single_path(case):
    # tolerance 1e-12 (the issue's): the same operations in another order round differently
    if case == "fluid":
        scene = fluid_scene(200, {"background": 0.1, "shapes": [
            {"kind": "box", "start": -1, "end": 0, "value": 0.9}]}, 0.15,
            fluid={"manning_n": 0.02}, bed={"kind": "constant", "inclination": 5.0},
            numerics={"output_interval": 0.05})
    else:
        rheo = ({"kind": "coulomb", "friction_angle": 25.0} if case == "coulomb"
                else {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64})
        scene = grain_scene(200, {"shapes": [{"kind": "box", "start": -1, "end": 0,
                                              "value": 0.2}]}, 0.5, rheo,
                            bed={"kind": "constant", "inclination": 30.0},
                            domain={"left": "wall"}, numerics={"output_interval": 0.1})
    single, stacked = _run(scene), run_two_phase(scene)
    assert single.steps == stacked.steps
    for name, value in single.fields.items():
        scale = max(np.abs(value).max(), 1.0)
        assert np.abs(stacked.fields[name] - value).max() <= 1e-12 * scale, name


def _run(scene):
    """run() that insists on completion: a failed run keeps its last good state, which can
    pass conservation and shape checks by accident (it hid a NaN in the pore-filling test)."""
    result = run(scene)
    assert result.status == "completed", result.failure
    return result


def test_mixture_alone_equals_mixture_with_empty_upper_layers():
    base = {"domain": {"length": 0.7, "cells": 140, "left": "wall", "right": "wall"},
            "fluid": WATER, "grains": GRAINS,
            "initial": {"mixture_layer": {
                "thickness": {"shapes": [{"kind": "box", "start": 0, "end": 0.1,
                                          "value": 0.06}]},
                "solid_volume_fraction": {"background": 0.6}}},
            "numerics": {"end_time": 0.3, "output_interval": 0.1}}
    with_layers = {**base, "initial": {**base["initial"],
                                       "grain_layer": {"thickness": {"background": 0.0}},
                                       "fluid_layer": {"thickness": {"background": 0.0}}}}
    a, b = _run(parse_scene(base)), _run(parse_scene(with_layers))
    for name in a.fields:
        np.testing.assert_array_equal(a.fields[name], b.fields[name])


# --- uniform layers against the ODE oracle -------------------------------------------------

def _uniform(phi, length, end=0.5, slope=20.0):
    return parse_scene({
        "domain": {"length": length, "cells": 4, "left": "periodic", "right": "periodic"},
        "bed": {"kind": "constant", "inclination": slope}, "fluid": WATER, "grains": GRAINS,
        # the oracle integrates the printed equations: no slip regularisation (the free
        # water layer of the loose case slips faster than the internal wave speed)
        "mixture": {"slip_limit": False},
        "initial": {"mixture_layer": {"thickness": {"background": 0.05},
                                      "solid_volume_fraction": {"background": phi}}},
        "numerics": {"end_time": end, "output_times": list(np.linspace(0, end, 6))}})


ODE = UniformMixture(20.0, 2650.0, 1000.0, 1e-3, 1e-3, 0.6, 0.585, 25.0, 4.09, 1.8,
                     0.32, 0.7, 0.005)
LENGTHS = (0.00125, 0.000625, 0.0003125)  # Δt ∝ Δx: about 4e3, 8e3, 1.6e4 steps


def _series(result):
    f = result.fields
    return {"us": f["mixture_layer_grain_velocity"][:, 0],
            "uf": f["mixture_layer_fluid_velocity"][:, 0],
            "phi": f["mixture_layer_solid_volume_fraction"][:, 0],
            "hg": f["grain_layer_thickness"][:, 0], "hpf": f["fluid_layer_thickness"][:, 0],
            "pe": f["basal_excess_pore_pressure"][:, 0]}


def _oracle(phi, times):
    y = ODE.solve(np.array([0, 0, 0, 0, 0.05 * phi, 0, 0.05 * (1 - phi), 0.0]), times)
    hm = y[4] + y[6]
    return {"us": y[5] / y[4], "uf": y[7] / y[6], "phi": y[4] / hm, "hg": y[0], "hpf": y[2]}


@pytest.mark.slow
@pytest.mark.parametrize("phi0", [0.62, 0.55])
def test_uniform_layer_matches_ode_of_own_closures(phi0, report):
    # The splitting is first order in Δt (observed below); Richardson extrapolation of the
    # two finest runs removes that term, and the extrapolated solution must agree with the
    # unsplit ODE to 1e-6 (velocities in m/s, thicknesses in m, φ^s).
    runs = [_series(_run(_uniform(phi0, length))) for length in LENGTHS]
    times = _run(_uniform(phi0, LENGTHS[0])).times
    exact = _oracle(phi0, times)
    for key in ("us", "uf", "phi", "hg", "hpf"):
        errors = [np.abs(r[key] - exact[key]).max() for r in runs]
        extrapolated = 2 * runs[2][key] - runs[1][key]
        err = np.abs(extrapolated - exact[key]).max()
        report(f"uniform_phi{phi0}_{key}_errors", [float(f"{e:.3g}") for e in errors]
               + [float(f"{err:.2g}")])
        assert err < 1e-6, (key, errors, err)
        # first order: each halving of Δt cuts an error that is still first-order dominated
        # to about a half (≤ 0.6); an error already below 1e-7, a tenth of the accuracy
        # asked of the extrapolation, may be dominated by higher-order terms and only has to
        # shrink (with drag and basal friction solved together the φ error of the loose
        # layer is ~1e-7 and halves only from the second refinement on: 0.63, 0.55)
        for coarse, fine in zip(errors, errors[1:]):
            if coarse > 1e-7:
                assert fine < 0.6 * coarse, (key, errors)
            elif coarse > 1e-9:
                assert fine < coarse, (key, errors)


def test_dense_layer_dilates_and_loose_layer_compacts():
    dense, loose = (_series(_run(_uniform(phi, 0.01))) for phi in (0.62, 0.55))
    # dense (φ^s0 > φ^c = 0.585): negative excess pore pressure, grains rise into a pure
    # grain layer, delayed start (slower than the loose layer), φ^s decreases
    assert dense["pe"][1] < 0 and dense["hg"][-1] > 1e-3 and dense["hpf"].max() == 0
    assert dense["phi"][-1] < 0.62
    # loose: positive excess pore pressure at first, accelerates at once, expels water
    # (no grain layer: at most round-off, 6e-18 m, where the compacted layer's φ* drifts
    # with its speed and the relaxation meets it)
    assert loose["pe"][1] > 0 and loose["hpf"][-1] > 1e-3 and loose["hg"].max() < 1e-15
    assert loose["phi"][1] > 0.55
    assert loose["us"][1] > 2 * dense["us"][1]


def test_drag_relaxation_does_not_depend_on_the_courant_number():
    # fine grains (d = 0.1 mm: drag relaxation time ~ 0.03 ms, 1000 times below Δt) start with
    # the fluid 1 m/s faster than the grains on a level bed: the exact drag step gives the
    # same relaxed state at Cr = 0.05 and Cr = 0.5
    def scene(cr):
        return parse_scene({
            "domain": {"length": 0.04, "cells": 4, "left": "periodic", "right": "periodic"},
            "fluid": WATER, "grains": {**GRAINS, "diameter": 1e-4},
            "mixture": {"dilatancy": False},
            "initial": {"mixture_layer": {"thickness": {"background": 0.05},
                                          "solid_volume_fraction": {"background": 0.585},
                                          "grain_velocity": {"background": 1.0},
                                          "fluid_velocity": {"background": 2.0}}},
            "numerics": {"end_time": 0.01, "courant": cr, "output_times": [0, 0.001, 0.01]}})
    a, b = (_run(scene(cr)).fields for cr in (0.05, 0.5))
    us_a, uf_a = a["mixture_layer_grain_velocity"][-1, 0], a["mixture_layer_fluid_velocity"][-1, 0]
    us_b, uf_b = b["mixture_layer_grain_velocity"][-1, 0], b["mixture_layer_fluid_velocity"][-1, 0]
    # relaxed from 1 m/s to the slip the grains' basal friction sustains against the drag,
    # a/λ (a: the friction's deceleration of the grains; 5.6e-5 m/s here). Drag and friction
    # are one backward-Euler step, whose fixed point is that slip at any Δt: the same at both
    # Courant numbers (measured 5.64670e-5 / 5.64676e-5 m/s; 1e-3 relative allows for the
    # slow change of a as the grains decelerate). With drag and friction split, the slip was
    # of order μ g Δt instead (1e-4 to 3e-3 m/s, issue 4)
    slip_a, slip_b = uf_a - us_a, uf_b - us_b
    assert 0.0 < slip_a < 1e-4 and abs(slip_b - slip_a) < 1e-3 * slip_a
    # momentum exchange exact: the common velocity (ρs φ us + ρf φf uf)/(ρs φ + ρf φf) = 1.21,
    # less the basal friction over 0.01 s, the same at both Courant numbers (measured 1.1e-6
    # relative apart; 1e-5 allows for the first-order splitting of gravity and friction)
    assert abs(us_a - us_b) < 1e-5 * us_a


# --- conservation and transitions ---------------------------------------------------------

def _volumes(result, phi_g=0.6):
    f = result.fields
    dx = result.x[1] - result.x[0]
    hm, phi = f["mixture_layer_thickness"], f["mixture_layer_solid_volume_fraction"]
    grains = (phi_g * f["grain_layer_thickness"] + hm * phi).sum(axis=1) * dx
    fluid = (f["fluid_layer_thickness"] + hm * (1 - phi)).sum(axis=1) * dx
    return grains, fluid


def _column(phi, **extra):
    data = {"domain": {"length": 0.7, "cells": 280, "left": "wall", "right": "wall"},
            "fluid": {**WATER, "viscosity": 1e-3}, "grains": GRAINS,
            "initial": {"mixture_layer": {
                "thickness": {"shapes": [{"kind": "box", "start": 0, "end": 0.04,
                                          "value": 0.06}]},
                "solid_volume_fraction": {"background": phi}}},
            "numerics": {"end_time": 0.6, "output_interval": 0.05}}
    data.update(extra)
    return parse_scene(data)


REGIME = {"empty": 0, "pure_grains": 1, "pure_fluid": 2, "saturated_mixture": 3,
          "under_saturated": 4, "over_saturated": 5}


@pytest.mark.parametrize("phi", [0.62, 0.55])
def test_column_collapse_conserves_both_phases(phi):
    r = _run(_column(phi))
    grains, fluid = _volumes(r)
    assert np.abs(grains / grains[0] - 1).max() < 1e-12
    assert np.abs(fluid / fluid[0] - 1).max() < 1e-12


def test_dense_column_forms_a_pure_grain_upper_layer():
    r = _run(_column(0.62))
    assert (r.fields["flow_regime"] == REGIME["under_saturated"]).any()
    assert r.fields["grain_layer_thickness"].max() > 1e-3


def test_loose_column_forms_a_water_layer():
    r = _run(_column(0.55))
    assert (r.fields["flow_regime"] == REGIME["over_saturated"]).any()
    assert r.fields["fluid_layer_thickness"].max() > 1e-4


def test_water_reaching_dry_grains_fills_their_pores():
    # water released onto a dry granular deposit: conserved, and the pores fill (mixture)
    data = {"domain": {"length": 1.0, "cells": 200, "left": "wall", "right": "wall"},
            "fluid": WATER, "grains": {**GRAINS, "rheology": {"kind": "coulomb",
                                                            "friction_angle": 35.0}},
            "initial": {"fluid_layer": {"thickness": {"shapes": [
                            {"kind": "box", "start": 0.0, "end": 0.2, "value": 0.1}]}},
                        "grain_layer": {"thickness": {"shapes": [
                            {"kind": "box", "start": 0.5, "end": 0.8, "value": 0.02}]}}},
            "numerics": {"end_time": 1.0, "output_interval": 0.1}}
    r = _run(parse_scene(data))
    assert r.status == "completed", r.failure
    grains, fluid = _volumes(r)
    assert np.abs(grains / grains[0] - 1).max() < 1e-12
    assert np.abs(fluid / fluid[0] - 1).max() < 1e-12
    assert r.fields["mixture_layer_thickness"][-1].max() > 1e-3
    assert (r.fields["flow_regime"][-1] >= REGIME["saturated_mixture"]).any()


def test_water_drains_from_a_resting_deposit_and_runs_ahead():
    # a saturated deposit at φ^c on a 10° bed, its grains held by Coulomb friction (40°,
    # three times what the buoyant weight needs); its box-shaped front slumps a little, the
    # water seeps out of it and runs ahead as pure fluid
    data = {"domain": {"length": 1.0, "cells": 200, "left": "wall", "right": "outflow"},
            "bed": {"kind": "constant", "inclination": 10.0},
            "fluid": WATER, "grains": {**GRAINS, "diameter": 4e-3},
            "mixture": {"rheology": {"kind": "coulomb", "friction_angle": 40.0}},
            "initial": {"mixture_layer": {
                "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.3,
                                          "value": 0.05}]},
                "solid_volume_fraction": {"background": 0.585}}},
            "numerics": {"end_time": 1.0, "output_interval": 0.5}}
    r = _run(parse_scene(data))
    f = r.fields
    grains, fluid = _volumes(r)
    # both phases exact (round-off) until the water reaches the outlet at about 0.5 s; a
    # sub-grain film of grains that the water carries then leaves through it (graflow 0.1
    # settled that film at once into a pure-grain layer and re-saturated it, issue 11's
    # "settles and refills"): 1.1e-4 of the grains at t = 1 s (N = 200), below 1e-3
    assert abs(grains[1] / grains[0] - 1) < 1e-12
    assert 0.0 <= 1.0 - grains[-1] / grains[0] < 1e-3
    deposit_front = r.x[f["mixture_layer_thickness"][-1] > 1e-3].max()
    water_front = r.x[f["fluid_layer_thickness"][-1] > 1e-4].max()
    assert water_front > deposit_front + 0.3
    # ahead of the deposit most of the water is free water: the mixture there is a film of
    # grains the water carries, a tenth of a grain diameter thick on average (graflow 0.1
    # settled it into pure grains at once: 99 % free water, 84 pure-fluid cells; now 88 %,
    # the film under the water makes those cells over-saturated). 0.8: the share that says
    # "mostly free water" with margin for the film
    ahead = r.x > deposit_front
    hm, hf = f["mixture_layer_thickness"][-1], f["fluid_layer_thickness"][-1]
    phi = np.nan_to_num(f["mixture_layer_solid_volume_fraction"][-1])
    free = hf[ahead].sum() / (hf[ahead].sum() + (hm * (1 - phi))[ahead].sum())
    assert free > 0.8, free
    assert (hm * phi)[ahead].mean() < 0.1 * 4e-3
    # the grains stay: 99 % of the grain volume within 0.3 m of the initial front
    dx = r.x[1] - r.x[0]
    g = 0.6 * f["grain_layer_thickness"][-1] + (f["mixture_layer_thickness"][-1]
                                                 * f["mixture_layer_solid_volume_fraction"][-1])
    assert g[r.x < 0.6].sum() * dx > 0.99 * grains[-1]


@pytest.mark.parametrize("h_min", [1e-4, 1e-2])
def test_a_mixture_film_below_h_min_keeps_its_basal_friction(h_min):
    # 5 mm of saturated mixture on 10°, Coulomb 30°: the friction of the grains' buoyant
    # weight, (ρs − ρf) φs g cosζ tan30° = 543 φs·g cosζ... per unit volume, exceeds the pull on
    # the grains, so they stay at rest whether the layer is thicker than h_min or not (before
    # the fix a film below h_min slid frictionless: 1.70 m/s = g sin10° · 1 s at h_min = 1e-2)
    scene = parse_scene({
        "domain": {"length": 0.04, "cells": 4, "left": "periodic", "right": "periodic"},
        "bed": {"kind": "constant", "inclination": 10.0},
        "fluid": {**WATER, "manning_n": 0.0}, "grains": GRAINS,
        "mixture": {"dilatancy": False,
                    "rheology": {"kind": "coulomb", "friction_angle": 30.0}},
        "initial": {"mixture_layer": {"thickness": {"background": 0.005},
                                      "solid_volume_fraction": {"background": 0.585}}},
        "numerics": {"end_time": 1.0, "h_min": h_min}})
    r = run(scene)
    assert r.status == "completed"
    hs = (r.fields["mixture_layer_thickness"] * r.fields["mixture_layer_solid_volume_fraction"])
    assert np.abs(r.fields["mixture_layer_grain_velocity"][-1]).max() == 0.0, hs[-1]
    # the pore water only seeps through the resting grains (Darcy, mm s-1 to cm s-1 for
    # d = 1 mm), far from the free slide
    assert np.abs(r.fields["mixture_layer_fluid_velocity"][-1]).max() < 0.05
