"""Reports that decide: resolution and sensitivity rows against a stated tolerance (✔/✘),
front changes rounded to what the grids resolve, missing values written "missing"."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import ClassVar

import numpy as np
import pytest
import xarray as xr

from graflow.campaign.report import case_section
from graflow.campaign.resolution import (RUNOUT_FRACTION, front_text, resolution_rows,
                                         sensitivity_rows, time_step_rows, tolerance)


def _run(cells: int, fronts: tuple[float, float], length: float = 4.0) -> xr.Dataset:
    """A fluid layer 0.1 m deep up to ``fronts[0]`` at t = 0 and ``fronts[1]`` at the end."""
    dx = length / cells
    x = (np.arange(cells) + 0.5) * dx
    h = np.array([np.where(x < f, 0.1, 0.0) for f in fronts])
    return xr.Dataset({"fluid_layer_thickness": (("time", "x"), h)},
                      coords={"x": x, "time": [0.0, 1.0]})


def test_front_changes_are_rounded_to_quarter_cells_and_judged_against_the_runout():
    base = _run(40, (1.0, 3.0))  # dx 0.1 m: last wet centre 2.95 m; run-out 2.0 m
    fine = _run(80, (1.0, 3.05))  # dx 0.05 m: last wet centre 3.025 m -> moves 0.75 cells
    row, = resolution_rows("c", SimpleNamespace(), {"r": base}, {"r": fine})
    assert row["front_change"] == "0.075 m (0.75 cells)"
    assert row["value"] == pytest.approx(0.075)
    assert row["tolerance_m"] == pytest.approx(RUNOUT_FRACTION * 2.0)  # 0.1 m
    assert row["passed"] is True and row["status"] == "ok"
    assert "✔ within the tolerance 0.100 m (5% of the run-out 2.0 m)" in row["detail"]
    assert "no measurement error to compare with" in row["detail"]
    far = _run(80, (1.0, 3.3))
    row, = resolution_rows("c", SimpleNamespace(), {"r": base}, {"r": far})
    assert row["front_change"] == "0.325 m (3.25 cells)"
    assert row["passed"] is False and row["status"] == "failed"
    assert "✘ beyond" in row["detail"]


def test_a_change_equal_to_the_tolerance_passes_whatever_its_last_bit():
    # 55 cells of run-out, 5 % of it = 2.75 cells, and a change of 2.75 cells: equal in exact
    # arithmetic; the two are computed from different cell centres and differ by round-off
    # (the slow drum's row, 0.08549386257815975 m against 0.0854938625781597 m)
    dx = 0.031088677301148997
    for start in (10, 20, 30, 40):
        base = _run(400, (start * dx, (start + 55) * dx), length=400 * dx)
        fine = _run(800, (start * dx, (start + 57.75) * dx), length=400 * dx)
        row, = resolution_rows("c", SimpleNamespace(), {"r": base}, {"r": fine})
        assert row["front_change"].endswith("(2.75 cells)")
        assert abs(row["value"] - row["tolerance_m"]) < 1e-12 * dx
        assert row["passed"] is True, row["detail"]
    # the next change the two grids resolve, half a cell more, is beyond it
    fine = _run(800, (start * dx, (start + 58) * dx), length=400 * dx)
    row, = resolution_rows("c", SimpleNamespace(), {"r": base}, {"r": fine})
    assert row["front_change"].endswith("(3.25 cells)") and row["passed"] is False


def test_the_measurement_uncertainty_is_the_tolerance_where_the_case_states_one():
    class Measured:
        def measurement_uncertainties(self, results):
            return {"r": 0.4}

        def measurement_errors(self, results):
            return {"r": 0.5}

    base, far = _run(40, (1.0, 3.0)), _run(80, (1.0, 3.3))
    row, = resolution_rows("c", Measured(), {"r": base}, {"r": far})
    assert row["tolerance_m"] == 0.4 and row["passed"] is True
    assert "measurement uncertainty of the front" in row["tolerance_source"]
    assert "error against the measurements 0.5 m" in row["detail"]
    rows = sensitivity_rows("c", {"r": base}, {"wetter": {"r": _run(40, (1.0, 3.5))}},
                            case=Measured())
    assert rows[0]["front_change"] == "0.5 m (5 cells)" and rows[0]["passed"] is False


def test_tolerance_is_at_least_one_cell_and_falls_back_to_the_domain_length():
    tol, source = tolerance(_run(40, (1.0, 1.2)))  # 5 % of 0.2 m = 1 cm < dx = 0.1 m
    assert tol == pytest.approx(0.1) and "raised to one cell" in source
    wet = _run(40, (9.0, 9.0))  # wet from end to end: the front does not travel
    tol, source = tolerance(wet)
    assert tol == pytest.approx(RUNOUT_FRACTION * 4.0) and "domain length" in source


def test_sensitivity_changes_on_one_grid_are_whole_cells_and_missing_fronts_missing():
    base = _run(40, (1.0, 3.0))
    rows = sensitivity_rows("c", {"r": base, "dry": _run(40, (-1.0, -1.0))},
                            {"choice": {"r": _run(40, (1.0, 3.3)), "dry": _run(40, (-1, -1))}},
                            {"other": ["r"]} | {"choice": []})
    by = {(r["metric"], r["run"]): r for r in rows}
    assert by[("choice", "r")]["front_change"] == "0.3 m (3 cells)"
    assert by[("choice", "r")]["passed"] is False and by[("choice", "r")]["status"] == "ok"
    missing = by[("choice", "dry")]
    assert missing["front_change"] == "missing" and missing["value"] is None
    assert missing["passed"] is None and missing["status"] == "missing"
    assert "nan" not in missing["detail"]
    assert front_text(float("nan"), 0.1, 1) == "missing"
    assert front_text(0.1, 0.1, 1) == "0.1 m (1 cell)"


class _Case:
    title: ClassVar[str] = "a case"
    reference: ClassVar[str] = "someone (2020)"
    cells = 40


def _section(rows) -> str:
    scene = SimpleNamespace(domain=SimpleNamespace(cells=40, dx=0.1))
    entry = {"name": "c", "case": _Case(), "cells_override": False, "scenes": {"r": scene},
             "runs": {"r": {"steps": 10, "wall_time_s": 0.5, "status": "completed",
                            "paths": ["fluid_layer"]}},
             "data": {"present": ["f.csv"], "missing": [], "note": "", "curves": []},
             "plots": {"r": []}}
    return case_section(entry, rows, Path("/tmp"), Path("/tmp"))


def test_report_tables_mark_each_row_and_write_missing_values_as_missing():
    base = _run(40, (1.0, 3.0))
    rows = resolution_rows("c", SimpleNamespace(), {"r": base}, {"r": _run(80, (1.0, 3.3))})
    rows += sensitivity_rows("c", {"r": base}, {"choice": {"r": _run(40, (1.0, 3.0))},
                                                "unused": {}}, {"unused": ["r"]})
    rows += [
        {"case": "c", "run": None, "kind": "signature", "metric": "fronts", "status": "failed",
         "passed": False, "value": None, "detail": "RMS fluid front nan cm, grain 3.1 cm",
         "description": ""},
        {"case": "c", "run": "r", "kind": "comparison", "metric": "rms:f", "status": "ok",
         "passed": None, "value": float("nan"), "units": "m", "detail": "rms = nan"},
        {"case": "c", "run": "r", "kind": "comparison", "metric": "rms:g", "status": "missing",
         "passed": None, "value": None, "units": "m", "detail": "file not found"},
        {"case": "c", "run": "r", "kind": "conservation", "metric": "grain_volume_change",
         "status": "ok", "passed": None, "value": float("nan"), "detail": ""},
    ]
    text = _section(rows)
    assert "nan" not in text.lower().replace("financ", "")
    assert "RMS fluid front missing, grain 3.1 cm" in text
    assert "| r | rms:f | ok | missing | rms = missing |" in text
    assert "| r | rms:g | missing | missing | file not found |" in text
    assert "| r | missing | — |" in text  # conservation: NaN missing, no fluid row: —
    assert "| r | 0.325 m (3.25 cells) | 0.100 | ✘ |" in text
    assert "| choice | r | 0.0 m (0 cells) | choice: front moves 0.0 m (0 cells)" in text
    assert "| 0.100 | ✔ |" in text
    assert ("| unused | r | — | unused: leaves this run's scene unchanged (not run) "
            "| — | — |") in text
    assert "5% of the run's run-out" in text and "measurement uncertainty" in text


def _profile(cells: int, length: float, parts: list[tuple[float, float, float]]) -> tuple:
    """Cell centres and a profile: ``parts`` of (start, end, thickness) [m]."""
    x = (np.arange(cells) + 0.5) * length / cells
    h = np.zeros(cells)
    for a, b, depth in parts:
        h[(x >= a) & (x < b)] = depth
    return x, h


def test_the_front_is_the_end_of_the_body_not_of_a_residue_film():
    from graflow.campaign.resolution import body_front, farthest_front
    # a body 0.1 m deep to 2 m, and beyond it a film that crosses 1 mm in patches
    x, h = _profile(400, 4.0, [(0.0, 2.0, 0.1), (2.0, 3.6, 8e-4), (2.5, 2.55, 1.2e-3),
                                (3.3, 3.34, 1.5e-3)])
    assert farthest_front(x, h) == pytest.approx(3.335)
    assert body_front(x, h) == pytest.approx(1.995)
    # a detached surge holding a share of the flow (here 5 %) still counts
    x, h = _profile(400, 4.0, [(0.0, 2.0, 0.1), (3.0, 3.5, 0.02)])
    assert body_front(x, h) == pytest.approx(3.495)
    # no flow thicker than 1 mm: no front
    x, h = _profile(40, 4.0, [(0.0, 2.0, 5e-4)])
    assert np.isnan(body_front(x, h)) and np.isnan(farthest_front(x, h))


def test_a_residue_that_moves_does_not_fail_the_resolution_check():
    def run(cells, patch_at):
        x, h = _profile(cells, 4.0, [(0.0, 2.0, 0.1), (2.0, 3.6, 8e-4),
                                     (patch_at, patch_at + 0.1, 1.5e-3)])
        h0 = np.where(x < 1.0, 0.1, 0.0)
        return xr.Dataset({"fluid_layer_thickness": (("time", "x"), np.array([h0, h]))},
                          coords={"x": x, "time": [0.0, 1.0]})
    row, = resolution_rows("c", SimpleNamespace(), {"r": run(40, 2.6)}, {"r": run(80, 3.3)})
    assert row["value"] == pytest.approx(0.025) and row["passed"] is True
    # the residue's own move is reported beside it
    assert "the farthest cell above 1 mm, body or not, moves 0.725 m (7.25 cells)" in row["detail"]


def test_time_step_rows_judge_whole_cells_and_set_the_change_beside_the_grid_change():
    base = _run(40, (1.0, 3.0))  # dx 0.1 m, run-out 2.0 m: tolerance 0.1 m (one cell)
    base.attrs |= {"graflow_courant": 0.4, "graflow_steps": 100}
    halved = _run(40, (1.0, 3.1))  # one cell further: within
    halved.attrs |= {"graflow_courant": 0.2, "graflow_steps": 200}
    fine = _run(80, (1.0, 3.3))
    row, = time_step_rows("c", SimpleNamespace(), {"r": base}, {"r": halved}, {"r": fine})
    assert row["kind"] == "time_step" and row["front_change"] == "0.1 m (1 cell)"
    assert row["passed"] is True and row["status"] == "ok"
    assert row["detail"].startswith("from Courant 0.4 to 0.2 (100 to 200 steps) on 40 cells")
    # mean |Δh| over 40 cells: one cell of 0.1 m (Cr/2) against three (2N, averaged onto N)
    assert "mean |Δh| 0.0025 m" in row["detail"]
    assert "between N and 2N cells is 0.0075 m (the time-step change is 0.33 times it)" in (
        row["detail"])
    far = _run(40, (1.0, 3.3))  # three cells: beyond, and a convergence check fails
    row, = time_step_rows("c", SimpleNamespace(), {"r": base}, {"r": far})
    assert row["front_change"] == "0.3 m (3 cells)"
    assert row["passed"] is False and row["status"] == "failed"
    assert "between N and 2N" not in row["detail"]  # no resolution check to compare with
    assert time_step_rows("c", SimpleNamespace(), {"r": base}, {}) == []
