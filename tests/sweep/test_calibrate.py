"""graflow calibrate: recovers known parameters from synthetic measurements made by graflow
itself (two parameters, noise added), within the uncertainty it reports."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from graflow import solver
from graflow.cli import app
from graflow.io import gauge_dataset
from graflow.schemas import parse_scene
from graflow.sweep.spec import _set_path

from sweep_helpers import base_scene, write

runner = CliRunner()
TRUTH = {"fluid.manning_n": 0.03, "initial.fluid_layer.thickness.shapes.0.value": 0.6}
NOISE = 0.003  # m


def _measure(tmp, base: dict, run: str, x: float, rng) -> None:
    scene = json.loads(json.dumps(base))
    scene["gauges"]["stations"][0]["x"] = x
    for path, value in TRUTH.items():
        _set_path(scene, path, value)
    gauges = gauge_dataset(solver.run(parse_scene(scene)))
    t = gauges["gauge_time"].values
    h = gauges["fluid_layer_thickness"].values[0] + rng.normal(0.0, NOISE, t.size)
    (tmp / f"{run}.csv").write_text(
        "t,h\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, h)))
    write(tmp / f"{run}.meta.json", {
        "source": "graflow itself, Gaussian noise", "figure": "none",
        "quantity": "gauge_flow_height", "x_units": "s", "y_units": "m",
        "station": "downstream", "digitisation_uncertainty": {"y": NOISE}})


def test_calibration_recovers_synthetic_parameters(tmp_path):
    base = base_scene(cells=40, end_time=0.4, interval=0.1)
    base["gauges"]["interval"] = 0.005
    write(tmp_path / "base.json", base)
    rng = np.random.default_rng(1)
    _measure(tmp_path, base, "near", 0.3, rng)
    _measure(tmp_path, base, "far", 0.7, rng)
    spec = write(tmp_path / "cal.json", {
        "base": "base.json",
        "runs": {"near": {"gauges.stations.0.x": 0.3}, "far": {"gauges.stations.0.x": 0.7}},
        "parameters": {"fluid.manning_n": {"low": 0.0, "high": 0.08},
                       "initial.fluid_layer.thickness.shapes.0.value":
                           {"low": 0.3, "high": 0.9}},
        "measurements": [{"run": "near", "curve": "near.csv", "kind": "gauge_error"},
                         {"run": "far", "curve": "far.csv", "kind": "gauge_error"}]})
    out = tmp_path / "cal"
    res = runner.invoke(app, ["calibrate", str(spec), "--out", str(out), "-w", "0", "-q",
                              "--fit-runs", "near", "--test-runs", "far"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "calibration.json").read_text())
    assert summary["fit_runs"] == ["near"] and summary["test"]["runs"] == ["far"]
    for path, true in TRUTH.items():
        fitted = summary["parameters"][path]
        assert fitted["low"] <= true <= fitted["high"], (path, fitted)
        assert abs(fitted["value"] - true) <= fitted["uncertainty"], (path, fitted)
        assert fitted["uncertainty"] < 0.5 * (fitted["bounds"][1] - fitted["bounds"][0])
    assert summary["fit"]["rms"] < 1.5 * NOISE
    assert summary["test"]["rms"] < 1.5 * NOISE  # the held-out run, not fitted
    report = (out / "report.md").read_text()
    assert "Held-out runs far (not fitted)" in report and "fluid.manning_n" in report
    assert len(list(out.glob("objective_*.png"))) == 2
    # resumable like a sweep: a rerun reads every run back from the store
    again = runner.invoke(app, ["calibrate", str(spec), "--out", str(out), "-w", "0", "-q",
                                "--fit-runs", "near", "--test-runs", "far"])
    assert again.exit_code == 0
    assert json.loads((out / "calibration.json").read_text())["provenance"]["members_run"] == 0


def test_calibration_spec_errors_exit_2(tmp_path):
    write(tmp_path / "base.json", base_scene())
    spec = write(tmp_path / "cal.json", {
        "base": "base.json", "parameters": {"fluid.manning_n": {"low": 0.1, "high": 0.0}},
        "measurements": [{"run": "base", "curve": "none.csv", "kind": "gauge_error"}]})
    res = runner.invoke(app, ["calibrate", str(spec), "-w", "0"])
    assert res.exit_code == 2 and "parameters.fluid.manning_n: low must be < high" in res.stderr
    assert "Traceback" not in res.output
