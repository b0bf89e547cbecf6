"""Mangeney et al. (2000): Coulomb dam break on an incline steeper than the friction angle.

Slope θ = 35°, δ = 25°, h0 = 0.2 m: the reservoir slides with u = m t and the solution is the
Ritter fan in the frame accelerating with m = g (sinθ − cosθ tanδ); front at
x0 + 2 c0 t + m t²/2. First order in L1 is expected (discontinuous derivative at the fan
edges and the dry front; same argument as for Ritter).
"""

import numpy as np
import pytest

from graflow.solver import run

from .conftest import grain_scene
from .exact import mangeney, observed_orders

H0, SLOPE, DELTA, T = 0.2, 35.0, 25.0, 0.5
COULOMB = {"kind": "coulomb", "friction_angle": DELTA}
RESOLUTIONS = (200, 400, 800, 1600)


def _run(n, flux):
    scene = grain_scene(n, {"shapes": [{"kind": "box", "start": -2.0, "end": 0.0, "value": H0}]},
                        T, COULOMB, domain={"origin": -2.0, "length": 4.0},
                        bed={"kind": "constant", "inclination": SLOPE},
                        numerics={"flux": flux})
    return run(scene)


@pytest.mark.slow
def test_mangeney_l1_falls_under_refinement(flux, report):
    errors, fronts = [], []
    h_min = 1e-4
    for n in RESOLUTIONS:
        r = _run(n, flux)
        h = r.fields["grain_layer_thickness"][-1]
        h_ex, _ = mangeney(r.x, T, H0, SLOPE, DELTA)
        errors.append(np.sum(np.abs(h - h_ex)) * 4.0 / n)
        fronts.append(r.x[h > 1e-3].max())
    _, fit = observed_orders(RESOLUTIONS, errors)
    x_ex = np.linspace(-2, 2, 400001)
    h_ex, _ = mangeney(x_ex, T, H0, SLOPE, DELTA)
    front_ex = x_ex[h_ex > 1e-3].max()
    report(f"mangeney_{flux}_L1_errors", [float(f"{e:.4g}") for e in errors])
    report(f"mangeney_{flux}_observed_order", float(f"{fit:.3f}"))
    report(f"mangeney_{flux}_front_h>1mm", [float(f"{f:.4f}") for f in fronts] + [round(front_ex, 4)])
    assert all(e1 < e0 for e0, e1 in zip(errors, errors[1:])), errors
    assert fit >= 0.8, errors
    front_errors = np.abs(np.array(fronts) - front_ex)
    # the 1 mm contour sits on the front's thin tail and converges, but not monotonically
    # since the edge velocities are kept within their neighbours' (single_layer.reconstruct):
    # 0.058, 0.0032, 0.0107, 0.0070 m (central-upwind) and 0.018, 0.037, 0.0057, 0.0070 m
    # (low dissipation) at N = 200 … 1600 (2026-12-25, with the friction time of
    # stepper.friction_time; before it 0.098, 0.043, 0.0057, 0.0095 and 0.078, 0.013,
    # 0.011, 0.0095 m); the two finest must be at most half the coarsest on average and the
    # finest within 8 cells (0.02 m)
    assert front_errors[-2:].mean() <= 0.5 * front_errors[0], fronts
    assert front_errors[-1] < 8 * 4.0 / RESOLUTIONS[-1] + h_min, fronts


def test_reservoir_slides_with_u_equal_m_t(flux):
    # behind the fan the exact velocity is m t; the splitting is exact for constant forces,
    # so the difference is round-off (tolerance 1e-12 of m t)
    r = _run(400, flux)
    u = r.fields["grain_layer_velocity"][-1]
    m = 9.81 * (np.sin(np.radians(SLOPE)) - np.cos(np.radians(SLOPE)) * np.tan(np.radians(DELTA)))
    upstream = r.x < -1.5
    assert np.allclose(u[upstream], m * T, rtol=1e-12, atol=0.0)
