"""workflows/hyperbolicity_map.py on a short saturated column: what it reports per output time
is consistent (counts, the grid-scale growth rate π max|Im λ|/Δx, the state and the terms
its loss needs), hyperbolic at rest and not once the column collapses."""

import importlib
import math

from graflow.grid import Grid1D
from graflow.schemas import parse_scene
from graflow.solver import run

_tool = importlib.import_module("hyperbolicity_map")  # workflows/hyperbolicity_map.py (tests/conftest.py)


def test_the_report_is_consistent():
    data = _tool._rot._dtc.column("dense", 2.5e-3, 40, 0.05)
    scene = parse_scene(data)
    rows = _tool.hyperbolicity(run(scene), scene, 1e-3)
    dx = Grid1D.from_scene(scene).dx
    assert len(rows) >= 2
    # at t = 0 the column is a saturated mixture at rest: hyperbolic (real eigenvalues)
    assert rows[0]["cells"] > 0 and rows[0]["not_hyperbolic"] == 0
    # once it collapses, the frozen system is not hyperbolic in most of its cells (measured
    # 3 of 4 at 0.05 s; docs/two-phase.md, Section 6)
    assert any(r["not_hyperbolic"] for r in rows)
    for r in rows:
        assert 0 <= r["not_hyperbolic"] <= r["cells"]
        assert math.isclose(r["grid_scale_growth_rate"], math.pi * r["max_imag_speed"] / dx)
        if r["not_hyperbolic"]:
            assert r["max_imag_speed"] > 0.0 and set(r["needs"]) == {"phased", "layered"}
            assert len(r["state"]) == 8
