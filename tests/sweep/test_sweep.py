"""graflow sweep: members equal direct runs bitwise, labelled, CF; designs; bad specs; blow-ups."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import graflow
from graflow.cli import app
from graflow.io import gauge_dataset
from graflow.schemas import Scene
from graflow.sweep.spec import SweepSpecError

from sweep_helpers import assert_same_data, base_scene, grid_spec, member_variables, write

runner = CliRunner()


@pytest.fixture(scope="module")
def grid_run(tmp_path_factory):
    """The 3 x 3 grid on the default engine (a local dask cluster, here of 2 workers)."""
    tmp = tmp_path_factory.mktemp("grid")
    spec = grid_spec(tmp)
    out = tmp / "grid.nc"
    res = runner.invoke(app, ["sweep", str(spec), "--output", str(out), "--workers", "2"])
    assert res.exit_code == 0, res.output
    return tmp, spec, out, res


def test_grid_members_equal_direct_runs_bitwise(grid_run):
    _tmp, _spec, out, res = grid_run
    assert "9 members: 9 completed; 9 run" in res.stdout
    ds = xr.open_dataset(out, decode_times=False)  # plain xarray opens it
    gauges = xr.open_dataset(out, group="gauges", decode_times=False)
    assert list(ds["courant"].values) == [0.2, 0.4, 0.8]
    assert np.allclose(ds["manning_n"].values, [0.0, 0.01, 0.02])
    assert ds["fluid_layer_thickness"].dims == ("courant", "manning_n", "time", "x")
    assert ds["courant"].attrs["units"] == "1" and "numerics.courant" in ds["courant"].attrs[
        "comment"]
    assert (ds["member_status"].values == 0).all()
    assert ds["member_status"].attrs["flag_meanings"] == "completed blew_up failed"
    assert (ds["member_wall_time"].values > 0).all()
    prov = json.loads(ds.attrs["graflow_provenance"])
    assert prov["members"] == 9 and prov["members_run"] == 9 and "git_commit" in prov
    for courant in ds["courant"].values:
        for n in ds["manning_n"].values:
            member = ds.sel(courant=courant, manning_n=n)
            scene = Scene.from_json(str(member["member_scene"].values))
            assert scene.numerics.courant == courant and scene.fluid.manning_n == n
            direct = graflow.simulate(scene)
            for name in direct.variables:
                assert np.array_equal(member[name].values, direct[name].values,
                                      equal_nan=True), (courant, n, name)
            from graflow import solver
            g = gauge_dataset(solver.run(scene))
            gm = gauges.sel(courant=courant, manning_n=n)
            for name in g.data_vars:
                assert np.array_equal(gm[name].values, g[name].values, equal_nan=True)


def _cchecker(path):
    checker = Path(sys.executable).with_name("cchecker.py")
    assert checker.is_file(), f"compliance-checker is required for the tests ({checker})"
    report = path.with_suffix(".cf.json")
    subprocess.run([sys.executable, str(checker), "--test", "cf:1.11", "-f", "json",
                    "-o", str(report), str(path)], check=False, capture_output=True,
                   timeout=300)
    result = json.loads(report.read_text())["cf:1.11"]
    failures = [m for r in result["high_priorities"] if r["value"][0] < r["value"][1]
                for m in r["msgs"]]
    return result["high_count"], failures


def test_grid_file_passes_the_cf_checker(grid_run, tmp_path):
    _tmp, _spec, out, _res = grid_run
    count, failures = _cchecker(out)
    assert count == 0, failures
    # the checker does not descend into groups: the gauges group as a root file
    from graflow.sweep.dataset import write_sweep

    gauges = xr.open_dataset(out, group="gauges", decode_times=False).load()
    flat = write_sweep(tmp_path / "gauges.nc",
                       gauges.assign_attrs(Conventions="CF-1.11", history="test"))
    count, failures = _cchecker(flat)
    assert count == 0, failures


def test_rerun_reads_every_member_from_the_store(grid_run, tmp_path):
    tmp, spec, out, _res = grid_run
    again = graflow.sweep.run_sweep(spec, out, workers=0)
    assert again.summary.ran == 0 and again.summary.reused == 9
    assert_same_data(again.dataset, xr.open_dataset(out, decode_times=False).load())


def test_python_api_in_process_equals_the_cluster(grid_run, tmp_path):
    _tmp, spec, out, _res = grid_run
    ds = graflow.sweep(spec, workers=0)  # no output: no store
    reference = xr.open_dataset(out, decode_times=False).load()
    for name in member_variables(reference):
        assert np.array_equal(ds[name].values, reference[name].values, equal_nan=True), name


def test_zip_and_latin_hypercube_have_a_member_dimension(tmp_path):
    write(tmp_path / "base.json", base_scene())
    zipped = {"base": "base.json", "design": "zip",
              "axes": {"numerics.courant": [0.2, 0.4], "fluid.manning_n": [0.01, 0.0]}}
    ds = graflow.sweep.run_sweep(write(tmp_path / "zip.json", zipped), workers=0).dataset
    assert ds["fluid_layer_thickness"].dims == ("member", "time", "x")
    assert list(ds["courant"].dims) == ["member"] and list(ds["courant"].values) == [0.2, 0.4]
    assert list(ds["manning_n"].values) == [0.01, 0.0]
    lhs = {"base": "base.json", "design": "latin_hypercube", "samples": 4, "seed": 3,
           "axes": {"numerics.courant": {"low": 0.2, "high": 0.6},
                    "fluid.manning_n": {"low": 0.0, "high": 0.02}}}
    plan = graflow.sweep.plan_sweep(write(tmp_path / "lhs.json", lhs))
    again = graflow.sweep.plan_sweep(tmp_path / "lhs.json")
    c = np.array([m.scene.numerics.courant for m in plan.members])
    assert np.array_equal(c, [m.scene.numerics.courant for m in again.members])  # seeded
    strata = np.floor((c - 0.2) / 0.1).astype(int)  # one sample per quarter of the range
    assert sorted(strata) == [0, 1, 2, 3]


def test_blown_up_member_is_recorded_and_the_others_complete(tmp_path):
    scene = base_scene()
    scene["numerics"] |= {"courant": 1.0, "time_integrator": "forward_euler",
                          "max_step_halvings": 0}
    write(tmp_path / "base.json", scene)
    spec = write(tmp_path / "blow.json", {
        "base": "base.json", "axes": {"initial.fluid_layer.velocity.background": [0.0, 50.0]}})
    out = tmp_path / "blow.nc"
    res = runner.invoke(app, ["sweep", str(spec), "-o", str(out), "-w", "0", "-q"])
    assert res.exit_code == 3, res.output
    assert "member 1: run stopped at t =" in res.stderr and "1 blew up" in res.stderr
    ds = xr.open_dataset(out, decode_times=False)
    assert list(ds["member_status"].values) == [0, 1]
    assert ds["member_diagnostic"].values[0] == ""
    assert "fluid_layer_thickness" in ds["member_diagnostic"].values[1]
    h = ds["fluid_layer_thickness"].values
    assert np.isfinite(h[0]).all() and np.isnan(h[1, -1]).all()  # aligned on the times
    assert np.isfinite(h[1, 0]).all()  # kept up to the last good state
    # a member that raises is recorded too (failed), and --retry-failed reruns those
    from graflow import solver
    from graflow.sweep.store import Store

    store = Store(graflow.sweep.default_store(out))
    assert len(store.keys()) == 2
    again = graflow.sweep.run_sweep(spec, out, workers=0, retry_failed=True)
    assert again.summary.ran == 1 and again.summary.reused == 1
    real = solver.run

    def raising(scene, progress=None, **kw):
        if scene.initial.fluid_layer.velocity.background > 1:
            raise RuntimeError("boom")
        return real(scene, progress=progress, **kw)

    solver.run = raising
    try:
        failed = graflow.sweep.run_sweep(spec, tmp_path / "other.nc", workers=0)
    finally:
        solver.run = real
    assert list(failed.dataset["member_status"].values) == [0, 2]
    assert failed.dataset["member_diagnostic"].values[1] == "RuntimeError: boom"
    assert "fluid_layer_thickness" in failed.dataset  # the completed member's fields


@pytest.mark.parametrize("axes, expected", [
    ({"numerics.courant": [0.5, 1.5]}, ["member 1 (courant=1.5): numerics.courant:"]),
    ({"fluid.manning": [0.0, 0.1]}, ["member 0 (manning=0.0): fluid.manning: unknown field",
                                     "member 1 (manning=0.1): fluid.manning: unknown field"]),
    ({"domain.cells": [20, 30.5]}, ["member 1 (cells=30.5): domain.cells:"]),
    ({"numerics.courant": [0.5, 0.2, 0.4]}, ["axes.numerics.courant: values of a grid axis "
                                             "must be strictly increasing or decreasing"]),
])
def test_invalid_member_fails_the_whole_spec_with_exit_2(tmp_path, axes, expected):
    write(tmp_path / "base.json", base_scene())
    spec = write(tmp_path / "bad.json", {"base": "base.json", "axes": axes})
    res = runner.invoke(app, ["sweep", str(spec), "-w", "0"])
    assert res.exit_code == 2, res.output
    for text in expected:
        assert text in res.stderr, res.stderr
    assert "Traceback" not in res.output
    assert not (tmp_path / "bad.nc").exists() and not (tmp_path / "bad.store").exists()


@pytest.mark.parametrize("spec, expected", [
    ({"base": "base.json", "axes": {}}, "axes: Dictionary should have at least 1 item"),
    ({"base": "base.json", "axes": {"numerics.courant": [0.2]}, "desing": "grid"},
     "desing: unknown field"),
    ({"axes": {"numerics.courant": [0.2]}}, "base: give either base"),
    ({"base": "missing.json", "axes": {"numerics.courant": [0.2]}}, "scene file not found"),
    ({"base": "base.json", "design": "latin_hypercube",
      "axes": {"numerics.courant": [0.2]}}, "needs bounds low and high"),
])
def test_invalid_spec_exits_2(tmp_path, spec, expected):
    write(tmp_path / "base.json", base_scene())
    path = write(tmp_path / "bad.json", spec)
    res = runner.invoke(app, ["sweep", str(path), "-w", "0"])
    assert res.exit_code == 2, res.output
    assert expected in res.stderr and "Traceback" not in res.output


def test_duplicate_keys_in_a_yaml_spec_are_refused(tmp_path):
    write(tmp_path / "base.json", base_scene())
    path = tmp_path / "dup.yaml"
    path.write_text("base: base.json\naxes:\n  numerics.courant: [0.2]\n"
                    "axes:\n  fluid.manning_n: [0.0]\n")
    with pytest.raises(SweepSpecError, match="duplicate key"):
        graflow.sweep.plan_sweep(path)


def test_schema_sweep_prints_the_spec_schema():
    res = runner.invoke(app, ["schema", "--sweep"])
    assert res.exit_code == 0
    schema = json.loads(res.stdout)
    assert {"axes", "base", "case", "design", "seed"} <= set(schema["properties"])


def test_members_on_different_grids_and_a_metric(tmp_path):
    write(tmp_path / "base.json", base_scene())
    (tmp_path / "front.csv").write_text("t,x\n0.0,0.9\n0.02,0.95\n0.04,0.96\n")
    write(tmp_path / "front.meta.json", {
        "source": "made up", "figure": "none", "quantity": "front_position",
        "x_units": "s", "y_units": "m", "frame": "bed",
        "digitisation_uncertainty": {"x": 0.001, "y": 0.01}})
    spec = write(tmp_path / "cells.json", {
        "base": "base.json", "design": "zip",
        "axes": {"domain.cells": [20, 30], "numerics.courant": [0.3, 0.4]},
        "metric": {"kind": "front_error", "curve": "front.csv"}})
    ds = graflow.sweep(spec, tmp_path / "cells.nc", workers=0)
    assert ds.sizes["cell"] == 30 and ds["x"].dims == ("member", "cell")
    assert np.isnan(ds["x"].values[0, 20:]).all() and np.isfinite(ds["x"].values[1]).all()
    for member in (0, 1):
        scene = Scene.from_json(str(ds["member_scene"].values[member]))
        direct = graflow.simulate(scene)
        n = scene.domain.cells
        h = ds["fluid_layer_thickness"].isel(member=member, cell=slice(0, n)).values
        assert np.array_equal(h, direct["fluid_layer_thickness"].values)
        from graflow.comparison import front_error, load_curve

        expected = front_error(direct, load_curve(tmp_path / "front.csv"))["rms"]
        assert ds["metric_front_error"].values[member] == expected
    assert ds["metric_front_error"].attrs["units"] == "m"


def test_store_keys_follow_the_scene_the_version_and_the_solver_source(monkeypatch):
    from graflow.sweep import store

    a, b = (graflow.schemas.parse_scene(base_scene(cells=n)) for n in (30, 31))
    assert store.member_key(a) == store.member_key(
        graflow.schemas.parse_scene(base_scene(cells=30)))
    assert store.member_key(a) != store.member_key(b)
    before = store.member_key(a)
    monkeypatch.setattr(store, "__version__", "0.0.0-other")
    assert store.member_key(a) != before
    monkeypatch.undo()
    store.source_fingerprint.cache_clear()
    monkeypatch.setattr(store, "source_fingerprint", lambda: "edited solver")
    assert store.member_key(a) != before


def test_unreachable_scheduler_exits_2(tmp_path):
    import dask

    spec = grid_spec(tmp_path)
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        res = runner.invoke(app, ["sweep", str(spec), "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code == 2, res.output
    assert "cannot reach the dask scheduler at 'tcp://127.0.0.1:9'" in res.stderr
    assert "Traceback" not in res.output


def test_member_warnings_are_printed_grouped_and_recorded(tmp_path):
    # h_min = 0.02 m is 2 % of the 1 m deep release (docs/numerics.md, "The dry threshold"):
    # the two members with it share one warning line; the two at the default have none
    write(tmp_path / "base.json", base_scene())
    spec = write(tmp_path / "hmin.json", {
        "base": "base.json", "axes": {"numerics.h_min": [1e-4, 0.02],
                                      "numerics.courant": [0.2, 0.4]}})
    plan = graflow.sweep.plan_sweep(spec)
    assert [m.index for m in plan.members if m.scene.numerics.h_min == 0.02] == [2, 3]
    warnings = graflow.sweep.member_warnings(plan)
    assert len(warnings) == 1, warnings
    assert warnings[0].startswith("members 2-3: numerics.h_min = 0.02 m is 2 % of the "
                                  "deepest initial flow (1 m)"), warnings
    out = tmp_path / "hmin.nc"
    res = runner.invoke(app, ["sweep", str(spec), "-o", str(out), "-w", "0", "-q"])
    assert res.exit_code == 0, res.output
    assert f"warning: {warnings[0]}" in res.stderr
    ds = xr.open_dataset(out, decode_times=False)
    assert ds.attrs["graflow_warnings"] == warnings[0]


def test_members_text_writes_ranges():
    from graflow.sweep import _members_text

    assert _members_text([3]) == "member 3"
    assert _members_text([0, 1, 2, 3, 7, 9, 10]) == "members 0-3, 7, 9-10"
