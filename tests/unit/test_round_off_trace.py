"""workflows/round_off_trace.py: on a well-posed run (a short saturated column without
dilatancy) a Courant number moved by 1e-12 moves the answer smoothly, at round-off, with no
jump; the jump detection itself reports what it found where growth is counted as a jump."""

import importlib

import numpy as np

_tool = importlib.import_module("round_off_trace")  # workflows/round_off_trace.py (tests/conftest.py)


def _column():
    data = _tool._dtc.column("dense", 1e-3, 40, 0.05)
    data["mixture"]["dilatancy"] = False
    return data


def test_a_well_posed_column_has_no_jump():
    out = _tool.trace(_column(), courant=0.1, eps=1e-12, t_end=0.05, ratio=10.0)
    assert out["steps"] > 20
    assert out["jumps"] == []
    # the 0.06 m column moves by round-off (measured 1e-17 … 1e-16 m), far below 1 nm
    assert out["final_difference"] < 1e-12, out["final_difference"]


def test_the_detection_reports_the_cell_and_where():
    # a ratio barely above 1 counts ordinary growth as jumps: each carries its cell, the
    # states before the step and the face-flux test
    out = _tool.trace(_column(), courant=0.1, eps=1e-3, t_end=0.05, ratio=1.0 + 1e-9)
    assert out["jumps"], out
    jump = out["jumps"][0]
    assert jump["ratio"] > 1.0 and jump["difference"] > jump["difference_before"]
    assert 0 <= jump["cell"] < 40 and np.isfinite(jump["x"])
    assert len(jump["states_before"]) == 2 and len(jump["states_before"][0]) == 3
    assert isinstance(jump["at_a_face"], bool)
