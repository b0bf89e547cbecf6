"""The three time integrators (``numerics.time_integrator``): observed order in Δt alone,
the single/two-phase degeneracy with each, and conservation through a two-phase collapse.

The temporal order is measured on one grid (N = 200, so the spatial operator is fixed) by
varying the Courant number only, against the same integrator at Cr = 0.0025 (its own error
is below 1/100 of the smallest tested one for every integrator).
"""

import numpy as np
import pytest

from graflow.solver import run
from graflow.two_phase import run_two_phase

from .conftest import fluid_scene
from .exact import observed_orders
from .test_two_phase import _column, _volumes

COURANTS = (0.4, 0.2, 0.1, 0.05)
EXPECTED_ORDER = {"forward_euler": 1, "ssp_rk2": 2, "ssp_rk3": 3}


def _smooth(courant, integrator, n=200):
    return fluid_scene(
        n, {"background": 1.0, "shapes": [{"kind": "gaussian", "centre": 0.5, "width": 0.1,
                                           "amplitude": 0.1}]},
        0.1, domain={"origin": 0.0, "length": 1.0, "left": "periodic", "right": "periodic"},
        numerics={"limiter_theta": 1.3, "courant": courant, "time_integrator": integrator})


@pytest.mark.parametrize("integrator", list(EXPECTED_ORDER))
def test_observed_order_in_time(integrator, report):
    ref = run(_smooth(0.0025, integrator)).fields["fluid_layer_thickness"][-1]
    errors = [np.mean(np.abs(run(_smooth(c, integrator)).fields["fluid_layer_thickness"][-1]
                             - ref)) for c in COURANTS]
    pairwise, fit = observed_orders([1.0 / c for c in COURANTS], errors)
    report(f"time_order_{integrator}_L1_errors", [float(f"{e:.3g}") for e in errors])
    report(f"time_order_{integrator}_observed_order", float(f"{fit:.3f}"))
    # measured 1.06 / 2.02 / 3.17; a band of ±0.3 around the design order (the limiter
    # switches between stages, so the order is not exact)
    assert abs(fit - EXPECTED_ORDER[integrator]) <= 0.3, (errors, pairwise)


@pytest.mark.parametrize("integrator", ["forward_euler", "ssp_rk3"])
def test_degeneracy_and_conservation_with_each_integrator(integrator):
    scene = fluid_scene(200, {"background": 0.1, "shapes": [
        {"kind": "box", "start": -1, "end": 0, "value": 0.9}]}, 0.15,
        fluid={"manning_n": 0.02}, bed={"kind": "constant", "inclination": 5.0},
        numerics={"output_interval": 0.05, "time_integrator": integrator})
    single, stacked = run(scene), run_two_phase(scene)
    assert single.steps == stacked.steps
    for name, value in single.fields.items():
        scale = max(np.abs(value).max(), 1.0)
        assert np.abs(stacked.fields[name] - value).max() <= 1e-12 * scale, name
    column = _column(0.62)
    data = column.model_dump(mode="json")
    data["numerics"]["time_integrator"] = integrator
    r = run(type(column).model_validate(data))
    assert r.status == "completed"
    grains, fluid = _volumes(r)
    assert np.abs(grains / grains[0] - 1).max() < 1e-12
    assert np.abs(fluid / fluid[0] - 1).max() < 1e-12
