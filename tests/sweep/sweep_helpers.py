"""Tiny scenes and specs for the sweep tests (pure-fluid dam breaks of 30-50 cells)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def base_scene(cells: int = 30, end_time: float = 0.05, interval: float = 0.01) -> dict:
    return {
        "title": "sweep test dam break",
        "domain": {"origin": -1.0, "length": 2.0, "cells": cells,
                   "left": "wall", "right": "wall"},
        "fluid": {"manning_n": 0.0},
        "initial": {"fluid_layer": {
            "thickness": {"background": 0.1, "shapes": [
                {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]},
            "velocity": {"background": 0.0}}},
        "numerics": {"end_time": end_time, "output_interval": interval},
        "gauges": {"interval": interval / 2, "stations": [{"name": "downstream", "x": 0.5}]},
    }


def write(path: Path, data: dict) -> Path:
    path.write_text(json.dumps(data, indent=1))
    return path


GRID_AXES = {"numerics.courant": [0.2, 0.4, 0.8],
             "fluid.manning_n": {"start": 0.0, "stop": 0.02, "num": 3}}


def grid_spec(tmp: Path, **scene) -> Path:
    write(tmp / "base.json", base_scene(**scene))
    return write(tmp / "grid.json", {"title": "grid test", "base": "base.json",
                                     "axes": GRID_AXES})


def member_variables(ds):
    """The members' output variables (those the sweep did not add)."""
    return [v for v in ds.variables if not str(v).startswith("member")]


def assert_same_data(a, b):
    """Two sweep datasets hold the same data bitwise (wall times, history, provenance and
    the store keys' order aside)."""
    skip = {"member_wall_time"}
    assert sorted(a.variables) == sorted(b.variables)
    for name in a.variables:
        if name in skip:
            continue
        x, y = a[name].values, b[name].values
        if x.dtype.kind in "OUS" or y.dtype.kind in "OUS":
            assert x.astype(str).tolist() == y.astype(str).tolist(), name
            continue
        assert x.dtype == y.dtype, name
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert np.array_equal(x, y), name
        assert a[name].dims == b[name].dims, name

