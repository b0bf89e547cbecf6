"""The static-face rule of the two-phase fluxes (docs/two-phase.md, Section 4, "The divergence
term"; graflow.numerics.multilayer._pair_fluxes): a face where the mixture is at rest on both
sides (both phases' edge momenta exactly zero) carries no numerical diffusion of either phase,
so a column released from rest does not leak its pore fluid sideways at the wave speed in the
first stage. Before the rule covered the mixture fluid, that leak made a grain-free "mixture"
of about c Δt Δh/Δx in front of the column (4.8 mm at Courant 0.4 for the dense 0.5 mm column,
0.15 mm at Courant 0.0125), which settled into free water: the first-order Δt error of the dense
columns of tests/verification/test_dt_convergence.py (0.0285 at Courant 0.4 against 0.0011
with the rule)."""

import copy
import importlib

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

_study = importlib.import_module("dt_convergence")  # workflows/dt_convergence.py (tests/conftest.py)


def _one_euler_stage(packing, diameter, courant):
    # a column at rest, one forward-Euler step: end_time half the first Δt = Cr Δx/√(g h0)
    end = 0.5 * courant * (0.7 / 140) / np.sqrt(9.81 * 0.06)
    data = copy.deepcopy(_study.column(packing, diameter, 140, end))
    data["numerics"].update(courant=courant, time_integrator="forward_euler",
                            output_interval=end)
    result = run(parse_scene(data))
    assert result.steps == 1
    return {k: np.nan_to_num(np.asarray(v, float))[-1] for k, v in result.fields.items()}


@pytest.mark.parametrize("packing", ["dense", "loose"])
@pytest.mark.parametrize("courant", [0.05, 0.4])
def test_a_column_released_from_rest_keeps_its_pore_fluid(packing, courant):
    f = _one_euler_stage(packing, 5e-4, courant)
    hm = f["mixture_layer_thickness"]
    # no free water leaks from the column: without the rule 3.0e-4 m (dense) and 3.4e-4 m
    # (loose) at Courant 0.05, 2.4e-3 and 2.7e-3 m at 0.4 (∝ Δt); with it none from the dense
    # column and at most 4.6e-7 m from the loose one, which the compaction expels (Eq. 78)
    assert f["fluid_layer_thickness"].max() < 1e-6
    # no mass crosses a face in the first stage: nothing reaches the cells ahead of the
    # column (0.04 m = 8 cells); inside it only the dilatancy moves grains between layers
    assert np.all(hm[8:] == 0.0) and np.all(f["grain_layer_thickness"][8:] == 0.0)
    assert np.all(hm[:8] > 0.0)
    # both phases are conserved (round-off of 8 cells of 0.06 m)
    phi = f["mixture_layer_solid_volume_fraction"]
    phi0 = 0.6 if packing == "dense" else 0.55
    grains = (hm * phi).sum() + f["grain_layer_thickness"].sum() * phi0
    assert grains == pytest.approx(8 * 0.06 * phi0, rel=1e-13)
