"""Long run (issue 5, item 5), CI size: the Leonardi et al. (2015) rotating drum over more
than 2·10^4 steps keeps the volume of both phases to 1e-10 relative.

The full 10^6-step run is ``workflows/long_run_drum.py`` (docs/stability.md). Here the same
scene (experiments/leonardi_2015_drum.py) runs at 150 cells for 330 s, past the ~300 s it
takes to reach its steady state (slow drum) or its statistically steady surging (fast drum):
about 2.4·10^4 and 2.5·10^4 steps (72 and 77 steps per simulated second), 1.5–2 s each.
"""

import numpy as np
import pytest

from graflow.experiments.leonardi_2015_drum import LeonardiDrum
from graflow.solver import run

from .test_two_phase import _volumes

BOUND = 1e-10  # the issue's: round-off alone gives ~1e-15 here (docs/stability.md)
MIN_STEPS = 20_000


def _drum(speed, cells=150, end_time=330.0, outputs=330):
    scene = LeonardiDrum(cells=cells, end_time=end_time).runs()[speed]
    data = scene.model_dump(mode="json", exclude_none=True)
    data["numerics"].update(output_interval=end_time / outputs, max_steps=10 * MIN_STEPS)
    return type(scene).model_validate(data)


@pytest.mark.parametrize("speed", ["slow", "fast"])
def test_drum_keeps_both_phases_over_2e4_steps(speed, report):
    scene = _drum(speed)
    r = run(scene)
    assert r.status == "completed", r.failure and r.failure.message
    assert r.steps >= MIN_STEPS, r.steps
    grains, fluid = _volumes(r, scene.grains.volume_fraction)
    drift_g = np.abs(grains / grains[0] - 1).max()
    drift_f = np.abs(fluid / fluid[0] - 1).max()
    report(f"drum_{speed}_steps", r.steps)
    report(f"drum_{speed}_max_relative_drift_grains_fluid", [float(f"{drift_g:.3g}"),
                                                            float(f"{drift_f:.3g}")])
    assert drift_g < BOUND and drift_f < BOUND
    for name, value in r.fields.items():
        assert np.isfinite(value).all(), name
