"""graflow run writes as it goes: a run killed with SIGKILL at any moment leaves a file that
opens with xarray and holds exactly the output times committed before the kill, with the
values of an uninterrupted run.

The runs are real ``graflow run`` processes, forked from a warm server
(tests/cli/_run_server.py) so that the kills do not each pay for the imports.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import random
import signal
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

from graflow.io import netcdf

_spec = importlib.util.spec_from_file_location(
    "_graflow_run_server", Path(__file__).resolve().parents[1] / "cli" / "_run_server.py")
_run_server = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_run_server)

#: a wet dam break between walls: about 50 output times in a second or two of wall time
SCENE = {
    "title": "kill test dam break",
    "domain": {"origin": -1.0, "length": 2.0, "cells": 500, "left": "wall", "right": "wall"},
    "fluid": {"density": 1000.0, "manning_n": 0.0},
    "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
        {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]}}},
    "numerics": {"end_time": 1.0, "output_interval": 0.02},
    "gauges": {"interval": 0.005, "stations": [{"name": "down", "x": 0.5},
                                               {"name": "up", "x": -0.5}]},
}
KILLS = 21


def _values(ds: xr.Dataset) -> dict[str, np.ndarray]:
    return {str(n): v.values for n, v in ds.variables.items()}


@pytest.fixture(scope="module")
def setting(tmp_path_factory):
    directory = tmp_path_factory.mktemp("kills")
    scene = directory / "scene.yaml"
    scene.write_text(yaml.safe_dump(SCENE))
    server = _run_server.RunServer([scene], directory)
    try:
        code, err = server.run(["run", scene, "-o", directory / "ref.nc", "-q"])
        assert code == 0, err
        with xr.open_dataset(directory / "ref.nc", decode_times=False) as ref:
            yield server, scene, directory, ref.load()
    finally:
        server.close()


def _check_partial(path: Path, ref: xr.Dataset) -> int:
    """The file at ``path`` against the uninterrupted run's; returns its output times."""
    info = netcdf.inspect_run(path)
    assert info is not None
    with xr.open_dataset(path, decode_times=False) as ds:
        n = ds.sizes["time"]
        assert 1 <= n <= ref.sizes["time"]
        if info.status == "completed":
            assert n == ref.sizes["time"]
            for name in ref.variables:
                np.testing.assert_array_equal(ds[name].values, ref[name].values, err_msg=name)
            return n
        assert info.status == "running"
        extra = {n_ for n_ in ds.variables if n_.startswith(("restart_", "checkpoint_"))}
        assert set(ds.variables) - extra == set(ref.variables)
        np.testing.assert_array_equal(ds["time"].values, ref["time"].values[:n])
        for name, var in ref.variables.items():
            expected = var.values[:n] if "time" in var.dims else var.values
            np.testing.assert_array_equal(ds[name].values, expected, err_msg=name)
            assert ds[name].attrs == var.attrs, name
        # the committed records hold the steps and gauge samples of their output times
        steps = ds["restart_steps"].values
        assert (np.diff(steps) > 0).all() and steps[0] == 0
    return n


def _records(path: Path) -> int:
    with contextlib.suppress(OSError, KeyError):
        if path.exists():
            with netCDF4.Dataset(path) as nc:
                return len(nc.dimensions["time"])
    return 0


def test_sigkill_at_random_points_leaves_the_completed_output_times(setting):
    server, scene, directory, ref = setting
    rng = random.Random(14)
    planned = ref.sizes["time"]
    # seeded kill points: after a random number of committed output times (0: at a random
    # moment of the start), plus up to 20 ms, so that the kills land all along the run
    # whatever the machine's load; the last ones during the final write
    points = [(0, rng.uniform(0.0, 0.2))]
    points += [(rng.randint(1, planned - 1), rng.uniform(0.0, 0.02)) for _ in range(KILLS - 4)]
    points += [(planned, rng.uniform(0.0, 0.3)) for _ in range(3)]
    seen = []
    for k, (records, delay) in enumerate(points):
        out = directory / f"kill{k}.nc"
        child = server.start(["run", scene, "-o", out, "-q"])
        deadline = time.monotonic() + 60
        while _records(out) < records and time.monotonic() < deadline:
            time.sleep(0.002)
        time.sleep(delay)
        with contextlib.suppress(ProcessLookupError):  # it may have completed
            os.kill(child["pid"], signal.SIGKILL)
        code, _ = server.wait()
        assert code in (-signal.SIGKILL, 0)
        if not out.exists():  # killed before the first output time was committed
            seen.append(0)
            continue
        seen.append(_check_partial(out, ref))  # it opens, whenever the kill came
        assert seen[-1] >= records
    print("kills: output times held", seen)
    midway = [n for n in seen if 1 < n < planned]
    assert len(midway) >= KILLS // 2, seen
    assert len(set(midway)) >= KILLS // 4, seen
