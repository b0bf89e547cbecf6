"""graflow.tradeoff.convergence: the measures of the Δt and grid studies on hand-built
results whose answers are known by counting cells."""

from types import SimpleNamespace

import numpy as np
import pytest

from graflow.tradeoff.convergence import distance, fronts, regime_fractions, richardson_errors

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


def _grain_profile(values):
    """A grain layer of thickness ``values`` [m] on cells 1 m wide at two output times."""
    return _grains_only(list(values))


EXACT = np.array([0.02, 0.03, 0.01, 0.005])
SHAPE_A = np.array([1.0, -0.5, 0.25, 0.1]) * 1e-3  # first-order error per unit Courant number
SHAPE_B = np.array([-0.3, 0.8, 0.2, -0.1]) * 1e-3  # second-order term


def test_richardson_changes_fall_at_second_order_for_a_smooth_error():
    # P(c) = exact + A c + B c²: the first-order extrapolations from (c, c/2) differ from the
    # exact answer by −B c²/2, so successive ones differ by 3/8 B c² and fall 4 times per level
    courants = [0.4, 0.2, 0.1, 0.05]
    runs = [_grain_profile(EXACT + SHAPE_A * c + SHAPE_B * c * c) for c in courants]
    ref = _grain_profile(EXACT)
    r = richardson_errors(runs, ref)["grains"]
    norm = PHI_G * EXACT.sum()
    b = PHI_G * np.abs(SHAPE_B).sum()
    assert r["against_reference"] == pytest.approx([b * c * c / 2 / norm
                                                    for c in (0.4, 0.2, 0.1)], rel=1e-9)
    assert r["changes"] == pytest.approx([b * 3 / 8 * c * c / norm for c in (0.4, 0.2)],
                                         rel=1e-9)
    assert r["changes"][0] / r["changes"][1] == pytest.approx(4.0)
    # the runs' own successive changes are A c/2 + 3/4 B c²: at c = 0.4 the second-order
    # term is large enough that their first ratio is 1.6, not 2 (an "order" of 0.69)
    expected = [PHI_G * np.abs(SHAPE_A * c / 2 + 0.75 * SHAPE_B * c * c).sum() / norm
                for c in (0.4, 0.2, 0.1)]
    assert r["run_changes"] == pytest.approx(expected, rel=1e-9)
    assert r["run_changes"][0] / r["run_changes"][1] < 1.7
    assert richardson_errors(runs, ref)["fluid"]["changes"] == [0.0, 0.0]  # no fluid at all


def test_richardson_changes_do_not_fall_where_the_answer_jumps_with_dt():
    # a first-order error plus a switch that two of the four time steps take (a cell's
    # content decided by whether some event falls inside a step): the extrapolations keep
    # the switch's size, so their changes do not fall with Δt
    courants = [0.4, 0.2, 0.1, 0.05]
    jump = np.array([0.0, 0.0, 2e-4, -2e-4])
    runs = [_grain_profile(EXACT + SHAPE_A * c + (jump if k % 2 else 0.0))
            for k, c in enumerate(courants)]
    r = richardson_errors(runs, _grain_profile(EXACT))["grains"]
    norm = PHI_G * EXACT.sum()
    # each extrapolation carries ±2 (or 1) times the jump: changes of 3 jumps' size, constant
    assert r["changes"] == pytest.approx([3 * PHI_G * 4e-4 / norm] * 2, rel=1e-9)
