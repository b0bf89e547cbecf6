"""graflow.tradeoff.convergence: the measures of the Δt and grid studies on hand-built
results whose answers are known by counting cells."""

from types import SimpleNamespace

import numpy as np
import pytest

from graflow.tradeoff.convergence import distance, fronts, regime_fractions

PHI_G = 0.6
H_MIN = 1e-4


def _result(regimes, hg, hm, hf, phi):
    """Two output times (the first, t = 0, is left out of the distances) of four cells."""
    x = np.array([0.5, 1.5, 2.5, 3.5])
    rows = lambda v: np.array([v, v], float)  # noqa: E731 - the same state at both times
    fields = {"flow_regime": rows(regimes), "grain_layer_thickness": rows(hg),
              "mixture_layer_thickness": rows(hm), "fluid_layer_thickness": rows(hf),
              "mixture_layer_solid_volume_fraction": rows(phi)}
    scene = SimpleNamespace(grains=SimpleNamespace(volume_fraction=PHI_G))
    return SimpleNamespace(x=x, times=np.array([0.0, 1.0]), fields=fields, scene=scene)


# cell 0: under-saturated flow (1 cm of grains over 2 cm of mixture); cell 1: a residue of
# 0.15 mm of grains over 0.2 mm of mixture (under-saturated: both above h_min); cell 2:
# saturated mixture 1 cm; cell 3: empty (regime codes of graflow.variables.FLOW_REGIMES)
FLOW = _result([4, 4, 3, 0], [1e-2, 1.5e-4, 0.0, 0.0], [2e-2, 2e-4, 1e-2, 0.0],
               [0.0, 0.0, 0.0, 0.0], [0.55, 0.55, 0.55, np.nan])
# the same, but the residue's grain layer just below h_min: saturated
FLIPPED = _result([4, 3, 3, 0], [1e-2, 0.9e-4, 0.0, 0.0], [2e-2, 2e-4, 1e-2, 0.0],
                  [0.0, 0.0, 0.0, 0.0], [0.55, 0.55, 0.55, np.nan])


def test_regime_fractions_count_the_wet_cells_or_the_cells_of_the_flow():
    wet = regime_fractions(FLOW)[1]
    assert wet[4] == pytest.approx(2 / 3) and wet[3] == pytest.approx(1 / 3)
    # the residue's equivalent thickness (0.6 · 0.15 + 0.55 · 0.2 mm of grains) is below the
    # 1 mm of the fronts: it is not a cell of the flow
    flow = regime_fractions(FLOW, 1e-3)[1]
    assert flow[4] == pytest.approx(1 / 2) and flow[3] == pytest.approx(1 / 2)
    assert flow[0] == wet[0] == 0.0


def test_a_residue_that_changes_regime_moves_the_wet_fractions_only():
    d = distance(FLIPPED, FLOW)
    assert d["regimes"] == pytest.approx(1 / 3)  # one of three wet cells changed regime
    assert d["regimes_flow"] == 0.0
    # the residue changes neither front (1 mm), and the grain profile by the 0.06 mm of
    # grains layer it lost, φ^g 0.06 mm over the 22.7 mm of grains of the three cells
    assert d["grains_front"] == d["fluid_front"] == 0.0
    assert d["grains_l1"] == pytest.approx(PHI_G * 0.6e-4 / 22.7e-3)
    assert fronts(FLOW)["grains"][1] == 2.5


def _grains_only(hg):
    """Two output times of a grain layer ``hg`` on cells 1 m wide (no mixture, no fluid)."""
    n = len(hg)
    return _result([2 if h > 0 else 0 for h in hg], hg, [0.0] * n, [0.0] * n, [np.nan] * n)


def test_the_body_front_leaves_out_a_residue_patch_that_the_farthest_front_counts():
    # a 20 cm grain layer on cells 0-1 (12 cm of grains each), a film of 0.5 mm (0.3 mm of
    # grains) on cells 2-5 with a 2 mm patch (1.2 mm of grains, 0.5 % of them) on cell 4:
    # the farthest front is cell 4, the body's end cell 1
    with_patch = _grains_only([0.2, 0.2, 5e-4, 5e-4, 2e-3, 5e-4])
    without = _grains_only([0.2, 0.2, 5e-4, 5e-4, 5e-4, 5e-4])
    with_patch.x = without.x = np.arange(6) + 0.5
    assert fronts(with_patch)["grains"][1] == 4.5
    assert fronts(with_patch, body=True)["grains"][1] == 1.5
    d = distance(with_patch, without)
    assert d["grains_front"] == pytest.approx(3.0)  # 4.5 against 1.5
    assert d["grains_front_body"] == 0.0
    # a detached stretch holding 2.6 % of the grains (6.3 mm of them) counts
    surge = _grains_only([0.2, 0.2, 0.0, 0.0, 0.0105, 0.0])
    surge.x = np.arange(6) + 0.5
    assert fronts(surge, body=True)["grains"][1] == 4.5
