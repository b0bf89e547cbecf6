"""graflow run --resume: a run killed midway and resumed gives, bitwise, the file of an
uninterrupted run (single medium and two-phase, with gauges; from an output time or from a
wall-clock checkpoint); a file of another scene is refused (exit 2).

The killed runs are real ``graflow run`` processes forked from a warm server
(_run_server.py); the checks of the command's other answers run in this process.
"""

from __future__ import annotations

import contextlib
import copy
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
from typer.testing import CliRunner

from _run_server import RunServer
from graflow import solver
from graflow.cli import EXIT_BAD_INPUT, app
from graflow.controller import RunHooks, RunInterrupted
from graflow.io import netcdf
from graflow.schemas import parse_scene

runner = CliRunner()

SINGLE = {
    "title": "resume test dam break",
    "domain": {"origin": -1.0, "length": 2.0, "cells": 400, "left": "wall", "right": "wall"},
    "fluid": {"density": 1000.0, "manning_n": 0.01},
    "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
        {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]}}},
    "numerics": {"end_time": 1.0, "output_interval": 0.02},
    "gauges": {"interval": 0.005, "stations": [{"name": "down", "x": 0.5},
                                               {"name": "up", "x": -0.5}]},
}

#: a saturated column under a pure-grain cap, in a shallow pool (all three layers)
TWO_PHASE = {
    "title": "resume test immersed column",
    "domain": {"length": 0.7, "cells": 150, "left": "wall", "right": "wall"},
    "fluid": {"density": 1000.0, "viscosity": 0.02, "manning_n": 0.01},
    "grains": {"diameter": 2.5e-3, "density": 2650.0, "volume_fraction": 0.6,
               "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
    "mixture": {"rheology": {"kind": "mu_iv", "mu1": 0.32, "mu2": 0.7, "i0": 0.005}},
    "initial": {
        "mixture_layer": {"thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.04,
                                                    "value": 0.06}]},
                          "solid_volume_fraction": {"background": 0.6}},
        "grain_layer": {"thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.04,
                                                  "value": 0.01}]}},
        "fluid_layer": {"thickness": {"background": 0.02}}},
    "numerics": {"end_time": 0.3, "output_interval": 0.01},
    "gauges": {"interval": 0.002, "stations": [{"name": "a", "x": 0.05}, {"name": "b", "x": 0.2}]},
}

#: attributes that say when and for how long a run ran (wall clock): not compared
WALL_CLOCK = {"history", "graflow_wall_time_s"}


def assert_same_file(a: Path, b: Path) -> None:
    """Every variable (values, dtype, attributes) and global attribute of both groups
    equal, but the wall-clock ones."""
    with netCDF4.Dataset(a) as na, netCDF4.Dataset(b) as nb:
        assert set(na.groups) == set(nb.groups)
        for ga, gb in [(na, nb)] + [(na.groups[g], nb.groups[g]) for g in na.groups]:
            assert set(ga.variables) == set(gb.variables)
            assert {k: ga.getncattr(k) for k in ga.ncattrs() if k not in WALL_CLOCK} == \
                   {k: gb.getncattr(k) for k in gb.ncattrs() if k not in WALL_CLOCK}
            for name, va in ga.variables.items():
                vb = gb.variables[name]
                assert va.dtype == vb.dtype and va.dimensions == vb.dimensions, name
                assert {k: repr(va.getncattr(k)) for k in va.ncattrs()} == \
                       {k: repr(vb.getncattr(k)) for k in vb.ncattrs()}, name
                va.set_auto_mask(False)
                vb.set_auto_mask(False)
                xa, xb = va[...], vb[...]
                if va.dtype == str or np.asarray(xa).dtype.kind in "OUS":
                    assert list(np.ravel(xa)) == list(np.ravel(xb)), name
                else:  # bitwise: the bytes of the values
                    assert np.asarray(xa).tobytes() == np.asarray(xb).tobytes(), name


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    directory = tmp_path_factory.mktemp("resume")
    scenes = {}
    for name, content in (("single", SINGLE), ("two_phase", TWO_PHASE)):
        scenes[name] = directory / f"{name}.yaml"
        scenes[name].write_text(yaml.safe_dump(content))
    srv = RunServer(list(scenes.values()), directory)
    try:
        refs = {}
        for name, scene in scenes.items():
            refs[name] = directory / f"{name}-ref.nc"
            code, err = srv.run(["run", scene, "-o", refs[name], "-q"])
            assert code == 0, err
        yield srv, directory, scenes, refs
    finally:
        srv.close()


def _kill_after(srv: RunServer, argv: list, out: Path, records: int,
                checkpoint: bool = False) -> int:
    """Start ``graflow ARGV`` and SIGKILL it once ``out`` holds ``records`` output times (or,
    with ``checkpoint``, a checkpoint after them); returns the records the file holds."""
    child = srv.start(argv)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError, KeyError, IndexError):
            if out.exists():
                with netCDF4.Dataset(out) as nc:
                    n = len(nc.dimensions["time"])
                    ready = n >= records
                    if checkpoint:
                        slot = int(nc["checkpoint_valid"][...])
                        ready = n >= records and slot >= 0 and (
                            float(nc["checkpoint_time"][slot]) > float(nc["time"][n - 1]))
                if ready:
                    break
        time.sleep(0.003)
    os.kill(child["pid"], signal.SIGKILL)
    code, _ = srv.wait()
    assert code == -signal.SIGKILL, "the run ended before it was killed"
    return netcdf.inspect_run(out).times


@pytest.mark.parametrize("name", ["single", "two_phase"])
def test_resume_after_a_kill_is_bitwise_the_uninterrupted_run(server, name):
    srv, directory, scenes, refs = server
    out = directory / f"{name}-killed.nc"
    planned = netcdf.inspect_run(refs[name]).times
    rng = random.Random(f"resume-{name}")
    held = _kill_after(srv, ["run", scenes[name], "-o", out, "-q"], out,
                       rng.randint(2, planned // 2))
    assert 2 <= held < planned
    info = netcdf.inspect_run(out)
    assert info.status == "running" and info.incomplete
    if name == "two_phase":  # killed again while resumed, then resumed again
        held = _kill_after(srv, ["run", scenes[name], "-o", out, "-q", "--resume"], out,
                           rng.randint(held + 2, planned - 3))
        assert held < planned
    code, err = srv.run(["run", scenes[name], "-o", out, "-q", "--resume"])
    assert code == 0, err
    assert "resuming" in err and str(out) in err
    assert_same_file(out, refs[name])
    assert sorted(p.name for p in directory.glob(f".{out.name}*")) == []  # no temporary file


def test_resume_from_a_checkpoint_between_sparse_output_times(server):
    srv, directory, scenes, refs = server
    sparse = copy.deepcopy(SINGLE)
    sparse["numerics"]["output_interval"] = 1.0  # t = 0 and t = 1 only
    # 400 cells run the 1 s in about 0.03 s of wall time, shorter than a few checkpoint
    # intervals: the kill could land after t = 1 was written (a CI failure). 2000 cells take
    # about 0.5 s, many checkpoints before t = 1.
    sparse["domain"]["cells"] = 2000
    scene = directory / "sparse.yaml"
    scene.write_text(yaml.safe_dump(sparse))
    ref = directory / "sparse-ref.nc"
    code, err = srv.run(["run", scene, "-o", ref, "-q"])
    assert code == 0, err
    out = directory / "sparse.nc"
    _kill_after(srv, ["run", scene, "-o", out, "-q", "--checkpoint-interval", "0.02"], out, 1,
                checkpoint=True)
    with netCDF4.Dataset(out) as nc:
        assert len(nc.dimensions["time"]) == 1, "killed after the last output time"
        slot = int(nc["checkpoint_valid"][...])
        t_checkpoint = float(nc["checkpoint_time"][slot])
    assert 0.0 < t_checkpoint < 1.0
    code, err = srv.run(["run", scene, "-o", out, "-q", "--resume"])
    assert code == 0, err
    assert f"from t = {t_checkpoint:.6g} s" in err
    assert_same_file(out, ref)


# -- the command's other answers, in this process -------------------------------------------

def _interrupted_file(scene: dict, path: Path, records: int) -> None:
    """A working file as a run interrupted after ``records`` output times leaves it."""
    sc = parse_scene(scene)
    sink = netcdf.RunOutput(path, len(sc.numerics.output_time_array()))
    with contextlib.suppress(RunInterrupted):
        solver.run(sc, hooks=RunHooks(on_output=sink.record,
                                      should_stop=lambda: sink.records >= records))
    sink.close("interrupted")


@pytest.fixture
def small(tmp_path):
    scene = copy.deepcopy(SINGLE)
    scene["domain"]["cells"] = 60
    scene["numerics"]["end_time"] = 0.1
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    return scene, path


def test_resume_with_another_scene_exits_2_naming_the_field(tmp_path, small):
    scene, path = small
    out = tmp_path / "out.nc"
    _interrupted_file(scene, out, 2)
    before = out.read_bytes()
    changed = copy.deepcopy(scene)
    changed["numerics"]["end_time"] = 0.2
    path.write_text(yaml.safe_dump(changed))
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "--resume", "-q"])
    assert res.exit_code == EXIT_BAD_INPUT, res.output
    assert "another scene" in res.stderr and "numerics.end_time: 0.1 in the file, 0.2 given" \
        in res.stderr
    assert "Traceback" not in res.output
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "scene.yaml"]


def test_resume_of_a_complete_file_does_nothing(tmp_path, small):
    _, path = small
    out = tmp_path / "out.nc"
    assert runner.invoke(app, ["run", str(path), "-o", str(out), "-q"]).exit_code == 0
    before = out.read_bytes()
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "--resume", "-q"])
    assert res.exit_code == 0 and "nothing to resume" in res.stdout
    assert out.read_bytes() == before


def test_resume_without_a_file_starts_from_zero(tmp_path, small):
    _, path = small
    out = tmp_path / "out.nc"
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "--resume", "-q"])
    assert res.exit_code == 0 and "starting from t = 0" in res.stderr
    assert netcdf.inspect_run(out).status == "completed"


def test_a_run_on_an_incomplete_file_says_so_and_replaces_it_when_it_completes(tmp_path, small):
    scene, path = small
    out = tmp_path / "out.nc"
    _interrupted_file(scene, out, 2)
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "-q"])
    assert res.exit_code == 0, res.output
    assert f"{out} holds an incomplete run (status interrupted, 2 of 6 output times" in res.stderr
    assert "--resume continues it" in res.stderr
    assert netcdf.inspect_run(out).status == "completed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "scene.yaml"]


def test_stale_temporary_files_are_removed_by_the_next_run(tmp_path, small):
    _, path = small
    out = tmp_path / "out.nc"
    stale = tmp_path / ".out.nc.999999999.abcd1234.tmp.nc"  # no such process
    stale.write_bytes(b"left by a killed run")
    live = tmp_path / f".out.nc.{os.getpid()}.abcd1234.tmp.nc"  # a run still writing
    live.write_bytes(b"being written")
    res = runner.invoke(app, ["run", str(path), "-o", str(out), "-q"])
    assert res.exit_code == 0, res.output
    assert not stale.exists() and live.exists()


def test_the_working_file_holds_the_state_for_resuming(tmp_path, small):
    scene, _ = small
    out = tmp_path / "out.nc"
    _interrupted_file(scene, out, 3)
    with xr.open_dataset(out, decode_times=False) as ds:
        assert ds.attrs["graflow_run_status"].strip() == "interrupted"
        assert ds.sizes["time"] == 3 and ds.sizes["restart_row"] == 2  # h and q
        assert ds.sizes["restart_cell"] == 60 + 4  # ghost cells included
        assert ds["restart_gauge_state"].shape == (2, 2, 21)
        assert "graflow_status" not in ds.attrs  # known only when the run ends


def test_scene_from_json_refuses_duplicate_keys_and_deep_nesting(small):
    """The scene JSON a file records (graflow_scene) parses as strictly as a scene file."""
    from graflow.schemas import Scene, SceneError

    scene = parse_scene(small[0])
    assert Scene.from_json(scene.to_json()) == scene
    doubled = scene.to_json().replace('"numerics":{', '"numerics":{"courant":0.3,', 1)
    with pytest.raises(SceneError, match="duplicate key 'courant'"):
        Scene.from_json(doubled)
    with pytest.raises(SceneError, match="nested deeper than 64 levels"):
        Scene.from_json("[" * 10**5 + "]" * 10**5)


def test_resume_of_a_file_another_run_is_writing_exits_2(tmp_path, small):
    scene, path = small
    out = tmp_path / "out.nc"
    _interrupted_file(scene, out, 2)
    writer = netcdf.RunFile.reopen(out)  # as a run still appending to it holds it
    try:
        res = runner.invoke(app, ["run", str(path), "-o", str(out), "--resume", "-q"])
    finally:
        writer.close("interrupted")
    assert res.exit_code == EXIT_BAD_INPUT, res.output
    assert "is being written by another process" in res.stderr
    assert netcdf.inspect_run(out).times == 2
