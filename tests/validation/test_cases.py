"""Each experiment case at a coarse resolution: every run completes, conserves both phases
(1e-12 relative; outflow boundaries: until the flow reaches them) and the paper's signatures
come out as recorded below. A signature the model does not reproduce is recorded as False
with the reason, never dropped."""

import numpy as np
import pytest

from graflow.experiments import REGISTRY
from graflow.experiments.common import volumes
from graflow.io import to_dataset
from graflow.solver import run

COARSE = {"taylor-noonan-2022-dry": 400, "taylor-noonan-2022-saturated": 400,
          "he-2022-dry": 300, "he-2022-immersed-fine": 300, "he-2022-immersed-coarse": 300,
          "ceccato-2020": 175, "webb-2024": 200, "leonardi-2015-drum": 120}

EXPECTED = {
    "dry_deposit_at_rest": True,
    "saturated_runs_further": True,
    # not reproduced as strictly as the paper states it: the front is pure grains or
    # under-saturated while it runs down the chute (7 of 10 run-out output times at 400
    # cells, 5 of 11 at the case's 1650), then water released by the compacting body
    # overtakes it on the run-out pad (over-saturated front from 3 s); at t = 2 s the front
    # cell is under-saturated at 400 cells, pure grains (as in Fig. 10) at 1650
    "front_pure_grains_or_under_saturated": False,
    "mainly_under_saturated_at_2s": True,
    # not reproduced: at t = 6 s the model has free water at the deposit's front but none at
    # its tail (the paper's Fig. 10 shows "a very small amount"); reported in the report
    "water_leaves_front_and_tail": False,
    "dry_column_comes_to_rest": True,
    # reproduced at the test's 300 cells since the friction time of the stages is weighted
    # by the stage input's thickness (stepper.friction_time, 2026-12-25): at t = 0.25 s the
    # coarse front is at 0.478 m, the fine one at 0.474 m (before: both at 0.474 m); at the
    # case's 600 cells 0.487 against 0.483 m (0.485 against 0.483 m before)
    "coarse_collapses_faster": True,
    "fine_pure_grain_front_over_dilating_mixture": True,
    "water_flows_out_ahead": True,
    "pure_grain_layer_over_mixture": True,
    # not reproduced at "most" output times: free water leads the grain front in the later
    # half of the collapse and at the deposit (Fig. 4c), 13 of 26 output times (MOST: more
    # than half)
    "thin_water_outflow_leads_the_front": False,
    # Webb et al. (2024), real measurements, scored over the whole record against both
    # cameras (docs/cases.md): the pure water is within a quarter of its travel (RMS 2.4 cm
    # of 15.7 cm at 200 cells); with beads the model's fronts run too far (fluid RMS 0.46
    # and 0.91 of the travel for 8 and 4 mm, grains 0.25 and 0.48): reported, not hidden;
    # the fluid front leads the grains at 99 % of the frames, as measured
    "20210816_00g_010w_050_050_001_fronts_match": True,
    "20210816_04g_010w_050_050_001_fronts_match": False,
    "20210816_08g_010w_050_050_001_fronts_match": False,
    "20210816_04g_010w_050_050_001_fluid_front_leads": True,
    "20210816_08g_010w_050_050_001_fluid_front_leads": True,
    # the drum at the coarse test resolution (120 cells): both drums are steady by 400 s
    # (since issue 4's joint drag–friction step and wall-relative shear rate; the fast one
    # kept surging before), the slow one with an over-saturated front and an under-saturated
    # rear; the fast drum's front is over-saturated with a little under-saturated mixture and
    # its middle under-saturated, not over-saturated (Fig. 11b): not reproduced. Its profile
    # is longer but not thinner (issue 11's closures and Manning n = 0.027 for the viscous
    # fluid): 6.32 against 6.01 m long, 0.588 against 0.577 m thick at 120 cells; 7.93
    # against 6.28 m, 0.589 against 0.533 m at the case's 400 cells (2026-12-25): not
    # reproduced
    "slow_steady": True, "slow_regimes": True, "fast_steady": True,
    "fast_regimes": False, "fast_longer_and_thinner": False,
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
        # round-off: 1e-12, or half an ulp (1.1e-16) per step of the transfers between the
        # grain layer (stored per unit φ^g) and the mixture over long runs (the drum:
        # 1.3e-12 after the 23 400 steps of its 400 s at 120 cells, 5.6e-17 per step)
        tol = max(1e-12, 1.1e-16 * r.steps)
        if grains[0] > 0:
            assert np.abs(grains[:k] / grains[0] - 1).max() < tol
        if fluid[0] > 0:
            assert np.abs(fluid[:k] / fluid[0] - 1).max() < tol
    for sig in case.signatures(results):
        assert sig.name in EXPECTED, sig.name
        assert sig.passed is EXPECTED[sig.name], (sig.name, sig.detail)


# --- case parameters against the model paper (issue 11, part 6; docs/cases.md) -------------

def _scenes(name, **over):
    return REGISTRY[name](cells=REGISTRY[name].model_fields["cells"].default, **over).runs()


def test_manning_n_grows_with_the_fluid_viscosity():
    """Section 2.8 (after Eq. 87): n in Chertock et al.'s 0.01–0.1, larger for a more viscous
    fluid. graflow: water 0.01, otherwise 0.01 √(ν/ν_water) (docs/cases.md)."""
    fluids = {}
    for name in REGISTRY:
        for scene in _scenes(name).values():
            if scene.fluid is not None:
                f = scene.fluid
                fluids[(name, f.viscosity / f.density)] = f.manning_n
    for (name, nu), n in fluids.items():
        assert 0.01 <= n <= 0.1, (name, n)
        assert n == pytest.approx(round(0.01 * np.sqrt(nu / 1e-6), 3), abs=1e-12), (name, nu, n)
    by_nu = sorted(fluids.items(), key=lambda kv: kv[0][1])
    assert all(a[1] <= b[1] for a, b in zip(by_nu, by_nu[1:])), by_nu


def test_ceccato_grain_density_is_table_2s():
    """Table 2: ρ^s* = 2650 kg m-3 (the text of Section 4.1 says 2626: a sensitivity run)."""
    case = REGISTRY["ceccato-2020"](cells=175)
    assert case.runs()["saturated"].grains.density == 2650.0
    assert {"grain_density": 2626.0} in case.sensitivities().values()


def test_he_friction_angles_per_bead_size():
    """Section 4.2: μ1 = tan 24.57° for the fine beads (measured 24.8–26.0°, the paper's value
    after Meng et al. 2022), μ1 within the measured 29.8–31.0° for the coarse beads, μ2 =
    tan 36.5° for both."""
    deg = lambda mu: np.degrees(np.arctan(mu))
    fine = _scenes("he-2022-immersed-fine")
    coarse = _scenes("he-2022-immersed-coarse")["immersed"]
    dry = _scenes("he-2022-dry")["dry"]
    for scene in (fine["immersed"], dry):
        assert scene.grains.diameter == 0.84e-3
        assert deg(scene.grains.rheology.mu1) == pytest.approx(24.57)
    for scene in (coarse, fine["coarse_reference"]):
        assert scene.grains.diameter == 6.02e-3
        assert 29.8 <= deg(scene.grains.rheology.mu1) <= 31.0
    for scene in (coarse, dry, *fine.values()):
        assert deg(scene.grains.rheology.mu2) == pytest.approx(36.5)
