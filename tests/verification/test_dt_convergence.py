"""Δt and grid convergence of saturated column collapses, on what a user reads (issue 11).

Columns of experiments/scenes/saturated_column_{dense,loose}.yaml (φ^s0 = 0.6 and 0.55,
φ^c = 0.585, 0.04 m × 0.06 m, η = 0.02 Pa s; the water variants η = 1e-3 Pa s) with grain
diameters from 0.1 to 8 mm, to t = 0.5 s at N = 140 (Δx = 5 mm), the default integrator
(`auto`: SSP-RK3 on the two-phase path). Distances are those of
graflow.tradeoff.convergence.distance: relative L1 of each phase's equivalent thickness over
every output time, the grain and fluid fronts (1 mm), the regime fractions. The runs and
their figures: ``python workflows/dt_convergence.py --columns-only`` (docs/two-phase.md,
Section 6).
"""

import importlib

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run
from graflow.tradeoff.convergence import distance

_study = importlib.import_module("dt_convergence")  # workflows/dt_convergence.py (tests/conftest.py)
COURANTS, REFERENCE_COURANT = _study.COURANTS, _study.REFERENCE_COURANT
column, with_numerics = _study.column, _study.with_numerics

pytestmark = pytest.mark.slow

COLUMNS = [(packing, d, visc) for packing in ("dense", "loose")
           for d, visc in ((1e-4, None), (5e-4, None), (2.5e-3, None), (8e-3, None),
                           (2.5e-3, 1e-3))]


#: a Δt error below this fraction of the N vs 2N distance is negligible (no order asserted)
NEGLIGIBLE = 0.05


def _id(c):
    return f"{c[0]}-d{c[1] * 1e3:g}mm" + ("-water" if c[2] else "")


@pytest.mark.parametrize("col", COLUMNS, ids=_id)
def test_two_phase_column_converges_in_dt(col, report):
    data = column(col[0], col[1], 140, 0.5, col[2])
    ref = run(parse_scene(with_numerics(data, REFERENCE_COURANT)))
    dist = {c: distance(run(parse_scene(with_numerics(data, c))), ref) for c in COURANTS}
    grid = distance(run(parse_scene(with_numerics(data, 0.4))),
                    run(parse_scene(with_numerics(data, 0.4, 280))))
    dx = 0.7 / 140
    name = _id(col)
    for key in ("grains_l1", "fluid_l1"):
        errors = [dist[c][key] for c in COURANTS]
        # observed order: least-squares slope of log error against log Courant
        order = float(np.polyfit(np.log(COURANTS), np.log(errors), 1)[0])
        report(f"dt_{name}_{key}", [float(f"{e:.3g}") for e in errors]
               + [f"order {order:.2f}", f"N vs 2N {grid[key]:.3g}"])
        # the floor for the order in Δt is 0.9 (the stiff sources are split at first
        # order; measured 1.0–1.8). Where every Δt error is below NEGLIGIBLE of the N vs 2N
        # distance it is not asserted: the dense 0.1 and 0.5 mm columns, 25–700 times below
        # their grid distance (0.1 mm: about 1e-4 at every Courant number, order 0.68; 0.5 mm:
        # 0.00097 … 0.00020, order 0.78, cause not measured; docs/two-phase.md,
        # Section 6, "Adopted (eighth session)")
        if max(errors) > NEGLIGIBLE * grid[key]:
            assert order >= 0.9, (key, errors, order)
        # Courant 0.2 is closer to the converged answer than N is to 2N at Courant 0.4
        assert dist[0.2][key] < grid[key], (key, dist[0.2][key], grid[key])
        # and so is Courant 0.4, the default (the criterion; measured 0.0015–0.50 of
        # the grid distance, docs/two-phase.md, Section 6)
        assert dist[0.4][key] < grid[key], (key, dist[0.4][key], grid[key])
    for key in ("grains_front", "fluid_front", "grains_front_body", "fluid_front_body"):
        # the fronts (1 mm; the farthest cell and the body's end) move at most 2 cells
        # between Courant 0.4 and the reference
        assert dist[0.4][key] <= 2 * dx + 1e-12, (key, dist[0.4][key])
    for key in ("regimes", "regimes_flow"):
        report(f"dt_{name}_{key}", [float(f"{dist[c][key]:.3g}") for c in COURANTS]
               + [f"N vs 2N {grid[key]:.3g}"])


@pytest.mark.parametrize("col", [("dense", 2.5e-3, 1e-3), ("loose", 1e-4, None)], ids=_id)
def test_two_phase_column_converges_in_dx(col, report):
    # N = 70, 140, 280, 560 against 1120 at Courant 0.4: the distance falls monotonically
    data = column(col[0], col[1], 70, 0.5, col[2])
    finest = run(parse_scene(with_numerics(data, 0.4, 1120)))
    levels = (70, 140, 280, 560)
    dist = [distance(run(parse_scene(with_numerics(data, 0.4, n))), finest) for n in levels]
    for key in ("grains_l1", "fluid_l1", "grains_front"):
        errors = [d[key] for d in dist]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        report(f"dx_{_id(col)}_{key}", [float(f"{e:.3g}") for e in errors]
               + [f"orders {', '.join(f'{o:.2f}' for o in orders)}"])
        assert all(b < a for a, b in zip(errors, errors[1:])), (key, errors)
    # first order is the rate at fronts and at the regime switches (measured 0.8–1.6)
    l1 = [d["grains_l1"] for d in dist]
    assert np.log2(l1[0] / l1[-1]) / 3 >= 0.8, l1
