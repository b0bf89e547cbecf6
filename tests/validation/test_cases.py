"""Each experiment case at a coarse resolution: every run completes, conserves both phases
(1e-12 relative; outflow boundaries: until the flow reaches them) and the paper's signatures
come out as recorded below. A signature the model does not reproduce is recorded as False
with the reason, never dropped."""

import numpy as np
import pytest

from experiments import REGISTRY
from experiments.common import volumes
from graflow.io import to_dataset
from graflow.solver import run

COARSE = {"taylor-noonan-2022-dry": 400, "taylor-noonan-2022-saturated": 400,
          "he-2022-dry": 300, "he-2022-immersed-fine": 300, "he-2022-immersed-coarse": 300,
          "ceccato-2020": 175, "webb-2024": 200, "leonardi-2015-drum": 120}

EXPECTED = {
    "dry_deposit_at_rest": True,
    "saturated_runs_further": True,
    "front_pure_grains_or_under_saturated": True,
    # not reproduced: the model extrudes no free water at the tail of the saturated deposit
    # (the paper's Fig. 10 shows "a very small amount"); reported in the case's report
    "water_leaves_front_and_tail": False,
    "dry_column_comes_to_rest": True,
    "coarse_collapses_faster": True,
    "fine_pure_grain_front_over_dilating_mixture": True,
    "water_flows_out_ahead": True,
    "pure_grain_layer_over_mixture": True,
    "thin_water_outflow_leads_the_front": True,
    # Webb et al. (2024), real measurements: the model's water spreads too fast (pure water:
    # 2.4 cm RMS front error) and runs ahead of the grains as free water, while in the
    # experiments it stays with them (fluid-front RMS 6–7 cm); the grain fronts are within
    # 3 cm RMS (final grain front within 1 cm): reported, not hidden
    "water_fronts_match": False, "beads_4mm_fronts_match": False,
    "beads_8mm_fronts_match": False,
    "beads_4mm_fluid_front_leads": True, "beads_8mm_fluid_front_leads": True,
    # the drum at the coarse test resolution (120 cells): both drums are steady by 400 s
    # (since issue 4's joint drag–friction step and wall-relative shear rate; the fast one
    # kept surging before), the slow one with an over-saturated front and an under-saturated
    # rear; the fast drum's front is over-saturated with a little under-saturated mixture and
    # its middle under-saturated, not over-saturated (Fig. 11b): not reproduced. Its profile
    # is longer and thinner (also at the case's 400 cells)
    "slow_steady": True, "slow_regimes": True, "fast_steady": True,
    "fast_regimes": False, "fast_longer_and_thinner": True,
}


@pytest.mark.parametrize("name", sorted(COARSE))
def test_case_runs_conserves_and_shows_its_signatures(name):
    case = REGISTRY[name](cells=COARSE[name])
    results = {}
    for run_name, scene in case.runs().items():
        r = run(scene)
        assert r.status == "completed", r.failure
        ds = to_dataset(r)
        results[run_name] = ds
        phi_g = scene.grains.volume_fraction if scene.grains else 0.6
        grains, fluid = volumes(ds, phi_g, scene.domain.geometry == "axisymmetric")
        closed = scene.domain.right == "wall"
        k = len(grains) if closed else 2  # outflow end: before the flow reaches it
        if grains[0] > 0:
            assert np.abs(grains[:k] / grains[0] - 1).max() < 1e-12
        if fluid[0] > 0:
            assert np.abs(fluid[:k] / fluid[0] - 1).max() < 1e-12
    for sig in case.signatures(results):
        assert sig.name in EXPECTED, sig.name
        assert sig.passed is EXPECTED[sig.name], (sig.name, sig.detail)
