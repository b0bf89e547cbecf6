"""Rest states on beds whose inclination varies (issue 11, part 5; docs/stability.md,
"Well-balanced on any bed").

Tolerances:
* max |ū| < 1e-12 m s-1 and |h − h0| < 1e-12 m after ≥ 10⁴ steps: the issue's bound. The
  scheme is exactly balanced for these states (graflow.numerics.well_balance), so what is
  left is round-off: the face pressures ½ (E + B_f)² and the source g sinζ h agree to a few
  ulp of g h ≈ 2 m s-2, which moves ū by ~1e-16 m s-1 per step; measured ≤ 2e-15 m s-1.
* The shoreline: the same bound, for the same reason (the partially flooded cell's momentum
  balance ½ g cosζ_f (2 t Δx h)/Δx = g sinζ h is exact with t = g sinζ / g cosζ_f).
  Before this work the same states reached 6.4e-2 / 3.7e-2 m s-1 (10° slope, N = 100 / 200)
  and 4.2e-2 / 7.8e-2 m s-1 (5° → 15° arc) within 2 s.
"""

import numpy as np
import pytest

from graflow.grid import Grid1D
from graflow.numerics.well_balance import lake_at_rest
from graflow.schemas import parse_scene
from graflow.schemas.numerics import AUTO_SCHEME
from graflow.solver import run

from .conftest import saturated_column

STEPS = 10_000
# the scenes run at the default scheme ('auto': the single-medium Courant number and θ)
COURANT = AUTO_SCHEME["single_medium"]["courant"]
TOL = 1e-12  # the bound; see the module notes for why round-off stays below it

BEDS = {
    # 0° → 10° through a circular arc of radius 1.5 m centred at x = 0.5 m (arc 0.26 m long)
    "arc": {"kind": "segments", "segments": [{"end": 0.5, "inclination": 0.0},
                                             {"inclination": 10.0}], "arc_radius": 1.5},
    # 0° → 10° linearly between x = 0.3 and 0.7 m (κ = −0.44 m-1 there)
    "table": {"kind": "table", "x": [0.3, 0.7], "inclination": [0.0, 10.0]},
}


def _scene(cells, bed, thickness, end_time, medium="fluid", rheology=None, extra=None):
    data = {"domain": {"origin": 0.0, "length": 1.0, "cells": cells, "left": "wall",
                       "right": "wall"},
            "bed": bed, "numerics": {"end_time": end_time}, "initial": {}}
    if medium == "fluid":
        data["fluid"] = {}
        data["initial"]["fluid_layer"] = {"thickness": thickness}
    else:
        data["grains"] = {"diameter": 1e-3, "rheology": rheology}
        data["initial"]["grain_layer"] = {"thickness": thickness}
    for key, value in (extra or {}).items():
        data.setdefault(key, {}).update(value)
    return data


def _table(x, h):
    return {"table": {"x": [float(v) for v in x], "values": [float(v) for v in h]}}


def _time_for_steps(cells, h_max, steps=STEPS, courant=COURANT):
    # Δt = Cr Δx / √(g h_max) at rest (g cosζ ≤ g), so this end time takes ≥ `steps` steps
    return 1.05 * steps * courant / cells / np.sqrt(9.81 * h_max)


def _lake(cells, bed, h_deep=0.2):
    grid = Grid1D.from_scene(parse_scene(_scene(cells, bed, {"background": 0.1}, 1.0)))
    h = lake_at_rest(grid, h_deep, cells - 1)
    return grid, h


@pytest.mark.parametrize("bed", sorted(BEDS))
def test_lake_at_rest_over_a_varying_bed(bed, flux, report):
    cells = 100
    grid, h0 = _lake(cells, BEDS[bed])
    assert h0.min() > 0.0  # fully wet: the interior balance alone
    r = run(parse_scene(_scene(cells, BEDS[bed], _table(grid.x, h0),
                               _time_for_steps(cells, h0.max()),
                               extra={"numerics": {"flux": flux}})))
    assert r.steps >= STEPS
    u = np.abs(r.fields["fluid_layer_velocity"]).max()
    dh = np.abs(r.fields["fluid_layer_thickness"][-1] - h0).max()
    report(f"lake_at_rest_{bed}_{flux}_max_u", float(u))
    assert u < TOL
    assert dh < TOL


@pytest.mark.parametrize("bed", sorted(BEDS))
@pytest.mark.parametrize("cells", [100, 200])
def test_shoreline_lake_over_a_slope(bed, cells, flux, report):
    # the lake against the downhill wall, the uphill part dry: the shoreline lies inside a
    # cell (a partially flooded cell) on the 10° part of the bed
    grid, h0 = _lake(cells, BEDS[bed], h_deep=0.05)
    wet = h0 > 0.0
    assert 0 < wet.sum() < cells and 0.0 < h0[wet].min() < 0.5 * grid.dx * np.tan(np.radians(10))
    r = run(parse_scene(_scene(cells, BEDS[bed], _table(grid.x, h0),
                               _time_for_steps(cells, h0.max()),
                               extra={"numerics": {"flux": flux}})))
    assert r.steps >= STEPS
    u = np.abs(r.fields["fluid_layer_velocity"]).max()
    report(f"shoreline_{bed}_N{cells}_{flux}_max_u", float(u))
    assert u < TOL
    assert np.abs(r.fields["fluid_layer_thickness"][-1] - h0).max() < TOL


def _heap(cells, bed, rheology, flank_deg=15.0, height=0.05, centre=0.5,
          flux="central_upwind"):
    # a triangular heap on the curved part of the bed, dry around it
    half = height / np.tan(np.radians(flank_deg))
    shape = {"shapes": [{"kind": "trapezoid", "start": centre - half, "top_start": centre,
                         "top_end": centre, "end": centre + half, "value": height}]}
    t_end = _time_for_steps(cells, height)
    return _scene(cells, bed, shape, t_end, medium="grains", rheology=rheology,
                  extra={"numerics": {"flux": flux}})


@pytest.mark.parametrize("bed", sorted(BEDS))
@pytest.mark.parametrize("rheology", [{"kind": "coulomb", "friction_angle": 30.0},
                                      {"kind": "mu_i", "mu1": float(np.tan(np.radians(30.0))),
                                       "mu2": 0.7}], ids=["coulomb", "mu_i"])
def test_heap_below_its_friction_angle_over_a_varying_bed(bed, rheology, flux):
    # flanks of 15° on a bed of 0–10°: the steepest flank is 25° against the horizontal of
    # the bed-following frame, below δ = 30°; the stopping rule holds every cell exactly
    r = run(parse_scene(_heap(100, BEDS[bed], rheology, flux=flux)))
    assert r.steps >= STEPS
    assert np.abs(r.fields["grain_layer_velocity"]).max() < TOL
    h = r.fields["grain_layer_thickness"]
    assert np.abs(h[-1] - h[0]).max() < TOL


def test_heap_steeper_than_its_friction_angle_slumps_over_a_varying_bed(flux):
    # the converse, so that the test above can fail: 40° flanks, δ = 30°
    r = run(parse_scene(_heap(100, BEDS["arc"], {"kind": "coulomb", "friction_angle": 30.0},
                              flank_deg=40.0, flux=flux)))
    h = r.fields["grain_layer_thickness"]
    assert h[-1].max() < 0.9 * h[0].max()


def test_two_phase_heap_of_grains_over_a_varying_bed():
    # the two-phase path (grains and an empty fluid layer): the grain pair has static faces
    # and the same stopping rule, so a heap below its friction angle stays
    data = _heap(100, BEDS["table"], {"kind": "coulomb", "friction_angle": 30.0})
    data["fluid"] = {}
    data["initial"]["fluid_layer"] = {"thickness": {"background": 0.0}}
    r = run(parse_scene(data))
    assert r.paths == ("two_phase",)
    assert r.steps >= STEPS
    assert np.abs(r.fields["grain_layer_velocity"]).max() < TOL
    h = r.fields["grain_layer_thickness"]
    assert np.abs(h[-1] - h[0]).max() < TOL


@pytest.mark.parametrize("bed", ["arc", "table"])
def test_two_phase_lake_at_rest_over_a_varying_bed(bed):
    # through the two-phase path the fluid layer is reconstructed with the same rest-profile
    # edges (multilayer.reconstruct_stack); before: 6.7e-5 (arc) / 4.0e-5 m/s (table)
    cells = 100
    grid, h0 = _lake(cells, BEDS[bed])
    data = _scene(cells, BEDS[bed], _table(grid.x, h0), _time_for_steps(cells, h0.max(),
                                                                        steps=2000))
    data["grains"] = {"diameter": 1e-3, "rheology": {"kind": "coulomb", "friction_angle": 30}}
    data["initial"]["grain_layer"] = {"thickness": {"background": 0.0}}
    r = run(parse_scene(data))
    assert r.paths == ("two_phase",)
    assert np.abs(r.fields["fluid_layer_velocity"]).max() < TOL


def _submerged_heap(cells, shape, end_time=0.05):
    """A saturated mixture (φ^s 0.6, the dense column's closures) at rest under a lake whose
    free surface is level at 5 cm: a triangular heap 3 cm high with 8° flanks (below its
    friction angle, atan μ1 = 17.7°; kinks at the crest and the toes) or a smooth bump on a
    5 mm mixture bed, level bed, walls; the mixture's largest speed at ``end_time``."""
    length = 0.7
    x = (np.arange(cells) + 0.5) * length / cells
    if shape == "triangle":
        hm = np.clip(0.03 - np.abs(x - 0.35) * np.tan(np.radians(8.0)), 0.0, None)
    else:
        hm = 0.005 + 0.02 * np.exp(-((x - 0.35) / 0.08) ** 2)
    d = saturated_column(0.0, length, cells, 0.3, 0.4, end_time=end_time, times=1)
    d["initial"]["mixture_layer"]["thickness"] = _table(x, hm)
    d["initial"]["fluid_layer"] = {"thickness": _table(x, np.clip(0.05 - hm, 0.0, None))}
    r = run(parse_scene(d))
    assert r.status == "completed"
    return max(float(np.nanmax(np.abs(values[-1]))) for name, values in r.fields.items()
               if name.endswith("_velocity"))


@pytest.mark.xfail(strict=True, reason=(
    "issue 11, item 5: a lake at rest over a resting mixture is not balanced exactly; it "
    "moves where the mixture's profile has a kink (1.4e-3 m/s at N = 200 after 0.05 s), "
    "and the fluid pair's diffusion taken on the stack's top instead of its own thickness "
    "does not change that (tried); docs/two-phase.md Section 7"))
def test_lake_at_rest_over_a_resting_mixture_heap():
    assert _submerged_heap(200, "triangle") < TOL


@pytest.mark.parametrize(("shape", "min_order"), [("triangle", 0.9), ("bump", 1.7)])
def test_lake_over_a_resting_mixture_tends_to_rest_with_the_grid(shape, min_order, report):
    # what holds today (the xfail above): the spurious speeds are a truncation error, first
    # order at the kinks of the triangular heap (measured 3.4e-3, 1.4e-3, 6.3e-4 m/s at
    # N = 100, 200, 400: orders 1.26, 1.17), second order over the smooth bump (1.5e-3,
    # 3.8e-4, 8.7e-5: 2.01, 2.13)
    speeds = [_submerged_heap(n, shape) for n in (100, 200, 400)]
    orders = [float(np.log2(a / b)) for a, b in zip(speeds, speeds[1:])]
    report(f"submerged_{shape}_max_u", [float(f"{v:.2g}") for v in speeds])
    report(f"submerged_{shape}_orders", [round(o, 2) for o in orders])
    assert min(orders) >= min_order, (speeds, orders)


def test_water_released_on_a_slope_drains_without_negative_thickness(flux):
    # a block of water on the 10° part with a dry uphill tail (shoreline cells and the
    # draining time step at work) at Cr 0.5 with no step halving: positivity must come from
    # the scheme itself; volume exact to round-off (walls)
    bed = BEDS["arc"]
    data = _scene(200, bed, {"shapes": [{"kind": "box", "start": 0.6, "end": 0.8,
                                         "value": 0.05}]}, 1.0,
                  extra={"numerics": {"courant": 0.5, "max_step_halvings": 0,
                                      "output_interval": 0.05, "flux": flux}})
    data["fluid"] = {"manning_n": 0.02}
    r = run(parse_scene(data))
    assert r.status == "completed"
    h = r.fields["fluid_layer_thickness"]
    assert h.min() >= 0.0
    vol = h.sum(axis=1)
    assert np.abs(vol / vol[0] - 1.0).max() < 1e-12
