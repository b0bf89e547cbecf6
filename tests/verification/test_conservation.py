"""Mass of each medium is conserved to 1e-12 relative in a closed domain (walls or periodic),
and the momentum of a frictionless fluid on a level periodic domain to round-off.

The scheme is in flux form and the wall faces carry no mass, so only round-off (and the
clipping of round-off negatives at drying fronts, −1e-9 h_min at most) can change the mass.
On a level bed without friction the momentum equation has no source either, and on a
periodic domain its flux differences telescope: Σ q changes by round-off only (measured
at most 2.0e-16 of Σ|q| over 755–875 steps, both fluxes; asked 1e-13).
"""

import numpy as np
import pytest

from graflow.solver import run

from .conftest import fluid_scene, grain_scene


def _mass(result, layer, phi=1.0):
    h = result.fields[f"{layer}_thickness"]
    dx = result.x[1] - result.x[0]
    return phi * h.sum(axis=1) * dx


@pytest.mark.parametrize("bounds", [("wall", "wall"), ("periodic", "periodic")])
def test_fluid_mass_closed_domain(bounds, flux):
    # a dam break onto a dry bed that reflects from the walls (or wraps around), with Manning
    scene = fluid_scene(300, {"shapes": [{"kind": "box", "start": -1, "end": -0.5,
                                          "value": 0.5}]}, 2.0,
                        domain={"left": bounds[0], "right": bounds[1]},
                        fluid={"manning_n": 0.02},
                        bed={"kind": "constant", "inclination": 3.0},
                        numerics={"output_interval": 0.25, "flux": flux})
    r = run(scene)
    m = _mass(r, "fluid_layer")
    assert np.abs(m / m[0] - 1).max() < 1e-12
    assert np.abs(r.fields["fluid_layer_velocity"][4]).max() > 0.1  # it did move


@pytest.mark.parametrize("rheology", [{"kind": "coulomb", "friction_angle": 20.0},
                                      {"kind": "mu_i", "mu1": 0.36, "mu2": 0.6}])
def test_grain_mass_closed_domain(rheology, flux):
    # grains released on a 30° bed run into the lower wall and come to rest there
    scene = grain_scene(300, {"shapes": [{"kind": "trapezoid", "start": -0.9, "top_start": -0.8,
                                          "top_end": -0.5, "end": -0.4, "value": 0.1}]}, 2.0,
                        rheology, domain={"left": "wall", "right": "wall"},
                        bed={"kind": "segments", "arc_radius": 0.3,
                             "segments": [{"end": 0.0, "inclination": 30.0},
                                          {"inclination": 0.0}]},
                        numerics={"output_interval": 0.25, "flux": flux})
    r = run(scene)
    m = _mass(r, "grain_layer", phi=0.6)
    assert np.abs(m / m[0] - 1).max() < 1e-12
    assert r.fields["grain_layer_thickness"][-1][r.x > 0].sum() > 0  # it reached the runout


@pytest.mark.parametrize("u0", [0.0, 0.3])
def test_frictionless_fluid_momentum_on_a_level_periodic_domain(u0, flux):
    scene = fluid_scene(200, {"background": 0.05, "shapes": [{"kind": "box", "start": -0.5,
                                                               "end": 0.5, "value": 0.2}]},
                        2.0, domain={"left": "periodic", "right": "periodic"},
                        fluid={"manning_n": 0.0}, velocity={"background": u0},
                        numerics={"output_interval": 0.5, "flux": flux})
    r = run(scene)
    h, u = r.fields["fluid_layer_thickness"], r.fields["fluid_layer_velocity"]
    assert h.min() >= 0.05 * 0.5  # wet everywhere: u = q/h exactly (h ≥ h_min)
    q = h * u
    total = q.sum(axis=1)
    assert np.abs(total - total[0]).max() <= 1e-13 * np.abs(q).sum(axis=1).max() + 1e-16
    assert np.abs(u[-1] - u0).max() > 0.05  # the waves did move
