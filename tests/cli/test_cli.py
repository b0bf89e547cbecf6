"""graflow.cli: every command through typer's CliRunner (solver faked where it runs)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from PIL import Image
from typer.testing import CliRunner

import graflow.schemas
import graflow.solver
from graflow._version import __version__
from graflow.cli import app
from graflow.io import open_run, to_datasets, write_netcdf
from graflow.variables import VARIABLES


def _load_io_fixtures():
    # synthetic RunResults live in tests/io/test_cf.py (no shared conftest yet)
    spec = importlib.util.spec_from_file_location(
        "_graflow_io_fixtures", Path(__file__).resolve().parents[1] / "io" / "test_cf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


fixtures = _load_io_fixtures()
runner = CliRunner()


@pytest.mark.parametrize("command", [[], ["run"], ["plot"], ["schema"], ["variables"],
                                     ["experiment"], ["tradeoff"]])
def test_help(command):
    res = runner.invoke(app, [*command, "--help"])
    assert res.exit_code == 0, res.output
    assert "Usage" in res.output


def test_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"graflow {__version__}"


def test_schema_prints_json_schema():
    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output) == graflow.schemas.scene_json_schema()


def test_variables_lists_the_table():
    res = runner.invoke(app, ["variables"])
    assert res.exit_code == 0, res.output
    for name in VARIABLES:
        assert name in res.output


def test_variables_markdown_is_the_docs_page():
    res = runner.invoke(app, ["variables", "--markdown"])
    assert res.exit_code == 0
    doc = Path(__file__).resolve().parents[2] / "docs" / "output-format.md"
    assert res.output == doc.read_text(encoding="utf-8")


@pytest.mark.parametrize("content", ["title: [unclosed", "title: x\nno_such_section: 1\n",
                                     None])
def test_bad_scene_exits_2_and_writes_nothing(tmp_path, content, monkeypatch):
    scene = tmp_path / "bad.yaml"
    if content is not None:
        scene.write_text(content)

    def must_not_run(*a, **k):
        raise AssertionError("the solver must not run for a bad scene")

    monkeypatch.setattr(graflow.solver, "run", must_not_run)
    before = set(tmp_path.iterdir())
    res = runner.invoke(app, ["run", str(scene), "--output", str(tmp_path / "out.nc")])
    assert res.exit_code == 2, res.output
    assert "error" in res.stderr
    assert set(tmp_path.iterdir()) == before


@pytest.fixture
def fake_run(monkeypatch):
    """Fake load_scene + solver.run; returns the dict of results handed out."""
    state = {"failed": False, "calls": []}

    def load_scene(path):
        return fixtures.StandInScene()

    def run(scene, progress=None):
        for k in range(5):
            progress(0.25 * k, 1.0, 10 * k)
        state["calls"].append(scene)
        return fixtures.synthetic_result(failed=state["failed"])

    monkeypatch.setattr(graflow.schemas, "load_scene", load_scene)
    monkeypatch.setattr(graflow.solver, "run", run)
    return state


def test_run_writes_the_netcdf(tmp_path, fake_run):
    scene = tmp_path / "scene.yaml"
    scene.write_text("title: ok\n")
    res = runner.invoke(app, ["run", str(scene)])  # default output: scene.nc
    assert res.exit_code == 0, res.output
    main, gauges = open_run(tmp_path / "scene.nc")
    assert main.attrs["graflow_status"] == "completed" and gauges is not None
    assert "wrote" in res.output


def test_run_quiet_prints_only_the_summary(tmp_path, fake_run):
    scene = tmp_path / "scene.yaml"
    scene.write_text("title: ok\n")
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "o.nc"), "--quiet"])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""  # no progress, no notice
    line, = res.stdout.splitlines()
    assert line.startswith(f"wrote {tmp_path / 'o.nc'} (") and "steps" in line
    assert (tmp_path / "o.nc").is_file()


def test_failed_run_writes_the_file_and_exits_3(tmp_path, fake_run):
    fake_run["failed"] = True
    scene = tmp_path / "scene.yaml"
    scene.write_text("title: ok\n")
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "o.nc"), "-q"])
    assert res.exit_code == 3, res.output
    main, _ = open_run(tmp_path / "o.nc")
    assert main.attrs["graflow_status"] == "failed"
    assert main.attrs["graflow_failure"] in res.stderr


def test_run_into_missing_directory_exits_2(tmp_path, fake_run):
    scene = tmp_path / "scene.yaml"
    scene.write_text("title: ok\n")
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "no" / "o.nc")])
    assert res.exit_code == 2 and "does not exist" in res.stderr
    assert fake_run["calls"] == []


def test_plot_writes_pngs_and_gif(tmp_path):
    path = write_netcdf(tmp_path / "run.nc",
                        *to_datasets(fixtures.synthetic_result(nt=4)))
    res = runner.invoke(app, ["plot", str(path), "--out-dir", str(tmp_path / "p"),
                              "--animate"])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in (tmp_path / "p").iterdir())
    assert names == ["profile_000.png", "profile_001.png", "profile_002.png",
                     "profile_003.png", "profiles_overview.png", "run.gif"]
    with Image.open(tmp_path / "p" / "run.gif") as im:
        assert im.n_frames == 4


def test_plot_default_out_dir(tmp_path):
    path = write_netcdf(tmp_path / "run.nc",
                        *to_datasets(fixtures.synthetic_result(nt=2, gauges=False)))
    res = runner.invoke(app, ["plot", str(path)])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "run_plots" / "profiles_overview.png").is_file()


@pytest.mark.parametrize("content", [None, b"garbage"])
def test_plot_bad_file_exits_2(tmp_path, content):
    path = tmp_path / "x.nc"
    if content is not None:
        path.write_bytes(content)
    res = runner.invoke(app, ["plot", str(path)])
    assert res.exit_code == 2, res.output
    assert "error" in res.stderr
