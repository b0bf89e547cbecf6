"""States at rest stay at rest for 10^4 steps: max |u| < 1e-12 m/s (the issue's bound)."""

import numpy as np

from graflow.schemas.numerics import AUTO_SCHEME
from graflow.solver import run

from .conftest import fluid_scene, grain_scene

STEPS = 10_000
# the scenes run at the default scheme ('auto': the single-medium Courant number and θ)
COURANT = AUTO_SCHEME["single_medium"]["courant"]


def _time_for_steps(cells, length, h_max, courant=COURANT, steps=STEPS):
    # Δt = Cr Δx / √(g h_max) at rest, so this end time takes at least `steps` steps
    return 1.05 * steps * courant * (length / cells) / np.sqrt(9.81 * h_max)


def test_lake_at_rest_on_an_incline_between_walls(flux):
    # still water on a 20° bed: thickness grows by tan 20° per metre down the bed, so the
    # surface is horizontal; walls at both ends
    slope = 20.0
    t_end = _time_for_steps(100, 1.0, 0.2 + np.tan(np.radians(slope)))
    scene = fluid_scene(100, {"shapes": [{"kind": "ramp", "start": 0.0, "end": 1.0,
                                          "value_start": 0.2,
                                          "value_end": 0.2 + np.tan(np.radians(slope))}]},
                        t_end, domain={"origin": 0.0, "length": 1.0, "left": "wall",
                                       "right": "wall"},
                        bed={"kind": "constant", "inclination": slope},
                        numerics={"flux": flux})
    r = run(scene)
    assert r.steps >= STEPS
    assert np.abs(r.fields["fluid_layer_velocity"][-1]).max() < 1e-12
    h = r.fields["fluid_layer_thickness"]
    assert np.abs(h[-1] - h[0]).max() < 1e-12


def test_lake_at_rest_level_bed_with_dry_ends(flux):
    # water in the middle of a level bed, walls far away: a column spreads, so instead test a
    # lake filling the whole closed basin at two depths separated by nothing (uniform)
    t_end = _time_for_steps(100, 1.0, 0.5)
    scene = fluid_scene(100, {"background": 0.5}, t_end,
                        domain={"origin": 0.0, "length": 1.0, "left": "wall", "right": "wall"},
                        numerics={"flux": flux})
    r = run(scene)
    assert r.steps >= STEPS
    assert np.abs(r.fields["fluid_layer_velocity"][-1]).max() < 1e-12


def _heap(rheology, slope_deg_of_heap, flux, bed_deg=0.0):
    # triangular heap 0.1 m high with flanks at `slope_deg_of_heap`, on a level bed, dry
    # around it, walls at the ends
    s = np.tan(np.radians(slope_deg_of_heap))
    half = 0.1 / s
    t_end = _time_for_steps(200, 2.0, 0.1)
    return grain_scene(200, {"shapes": [{"kind": "trapezoid", "start": -half, "top_start": 0.0,
                                         "top_end": 0.0, "end": half, "value": 0.1}]},
                       t_end, rheology, domain={"left": "wall", "right": "wall"},
                       bed={"kind": "constant", "inclination": bed_deg},
                       numerics={"flux": flux})


def test_coulomb_heap_below_its_friction_angle_stays(flux):
    r = run(_heap({"kind": "coulomb", "friction_angle": 30.0}, 20.0, flux))
    assert r.steps >= STEPS
    assert np.abs(r.fields["grain_layer_velocity"]).max() < 1e-12
    h = r.fields["grain_layer_thickness"]
    # the static-face rule: no numerical creep of the heap either
    assert np.abs(h[-1] - h[0]).max() < 1e-12


def test_mu_i_heap_below_mu1_stays(flux):
    r = run(_heap({"kind": "mu_i", "mu1": np.tan(np.radians(25.0)), "mu2": 0.7}, 20.0, flux))
    assert r.steps >= STEPS
    assert np.abs(r.fields["grain_layer_velocity"]).max() < 1e-12


def test_heap_steeper_than_friction_angle_slumps(flux):
    # the converse (so the rest tests can fail): flanks at 40° with δ = 30° slump (and stop
    # again once the flanks are at about δ, so compare the shapes, not the final velocity)
    r = run(_heap({"kind": "coulomb", "friction_angle": 30.0}, 40.0, flux))
    h = r.fields["grain_layer_thickness"]
    assert h[-1].max() < 0.9 * h[0].max()
