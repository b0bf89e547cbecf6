"""graflow run checks the free space of the output directory before the first step (an
estimate from cells × output times × variables), and a full disk while the run writes is
an I/O exit with one line naming the path; an existing output is never touched."""

from __future__ import annotations

import shutil
from collections import namedtuple

import pytest
import yaml
from typer.testing import CliRunner

import graflow.solver
from graflow.cli import EXIT_IO, app
from graflow.io import netcdf
from test_resume import SINGLE

runner = CliRunner()
Usage = namedtuple("Usage", "total used free")


@pytest.fixture
def scene_file(tmp_path):
    scene = dict(SINGLE, domain=dict(SINGLE["domain"], cells=60),
                 numerics={"end_time": 0.1, "output_interval": 0.02})
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def test_too_little_free_space_exits_before_the_first_step(tmp_path, scene_file, monkeypatch):
    out = tmp_path / "out.nc"
    out.write_bytes(b"old")
    asked = []

    def disk_usage(path):
        asked.append(path)
        return Usage(10**9, 10**9 - 50_000, 50_000)

    def must_not_run(*args, **kwargs):
        raise AssertionError("the solver must not run")

    monkeypatch.setattr(shutil, "disk_usage", disk_usage)
    monkeypatch.setattr(graflow.solver, "run", must_not_run)
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q"])
    assert res.exit_code == EXIT_IO, res.output
    assert asked == [tmp_path]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.output
    assert f"not enough free space for {str(out)!r}" in lines[0]
    assert "0.05 MB free" in lines[0] and "cells × output times × variables" in lines[0]
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "scene.yaml"]


def test_enough_free_space_runs(tmp_path, scene_file, monkeypatch):
    monkeypatch.setattr(shutil, "disk_usage", lambda path: Usage(10**12, 0, 10**12))
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "out.nc"), "-q"])
    assert res.exit_code == 0, res.output


def test_a_full_disk_while_appending_keeps_the_committed_output_times(tmp_path, scene_file,
                                                                       monkeypatch):
    real = netcdf.RunFile.append

    def append(self, ds1, rec):
        if rec.index == 3:
            raise OSError(28, "No space left on device", str(self.path))
        real(self, ds1, rec)

    monkeypatch.setattr(netcdf.RunFile, "append", append)
    out = tmp_path / "out.nc"
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q"])
    assert res.exit_code == EXIT_IO, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.output
    assert f"cannot write output {str(out)!r}: No space left on device" in lines[0]
    assert "keeps 3 output times" in lines[0] and "--resume" in lines[0]
    info = netcdf.inspect_run(out)
    assert info.status == "failed" and info.times == 3
    monkeypatch.setattr(netcdf.RunFile, "append", real)  # space again: resume finishes it
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q", "--resume"])
    assert res.exit_code == 0, res.output
    assert netcdf.inspect_run(out).status == "completed"
