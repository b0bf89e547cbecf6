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
    spec = write(tmp_path / "cal2.json", {
        "base": "base.json",
        "parameters": {"fluid.manning_n": {"low": 0.0, "high": 0.1, "runs": ["nope"]}},
        "measurements": [{"run": "base", "kind": "case_fronts"},
                         {"run": "base", "kind": "gauge_error"}]})
    res = runner.invoke(app, ["calibrate", str(spec), "-w", "0"])
    assert res.exit_code == 2, res.output
    for text in ("parameters.fluid.manning_n.runs: nope not among the runs (base)",
                 "case_fronts needs a case", "gauge_error of run base needs a curve"):
        assert text in " ".join(res.stderr.split()), res.stderr
    assert "Traceback" not in res.output


def test_case_fronts_counts_every_scored_frame_and_a_vanished_front_at_its_travel():
    import math

    from graflow.sweep.calibrate import MeasurementSpec, _Problem

    class Case:  # the scores of Webb2024.scores for a run with both fronts
        def scores(self, run, ds):
            return {"fluid": {"status": "ok", "rms": 0.02, "n_scored": 10, "n_vanished": 2,
                              "travel": 0.1, "rms_rel": 0.2},
                    "grain": {"status": "ok", "rms": 0.01, "n_scored": 10, "n_vanished": 0,
                              "travel": 0.05, "rms_rel": 0.2}, "lead": None}

    problem = _Problem.__new__(_Problem)
    problem.case = Case()
    detail = []
    sse, n = problem._case_fronts(MeasurementSpec(run="r", kind="case_fronts"), None, detail)
    assert n == 22 and math.isclose(sse, 10 * 0.02 ** 2 + 2 * 0.1 ** 2 + 10 * 0.01 ** 2)
    assert [d["phase"] for d in detail] == ["fluid", "grain"] and detail[0]["vanished"] == 2
    only = problem._case_fronts(MeasurementSpec(run="r", kind="case_fronts",
                                                phases=["grain"]), None, None)
    assert only == (10 * 0.01 ** 2, 10)


SYNTHETIC = {
    "title": "synthetic", "fit_runs": ["20210816_04g_010w_050_050_001"],
    "spec": {"case": {"name": "webb-2024", "cells": 200}},
    "fit": {"rms": 0.0195, "points": 268, "scores": [
        {"run": "20210816_04g_010w_050_050_001", "kind": "case_fronts", "phase": "fluid",
         "rms": 0.018, "points": 134}]},
    "parameters": {"fluid.manning_n": {"value": 0.0996, "low": 0.0995, "high": 0.1,
                                       "uncertainty": 0.0004, "region_reaches_a_bound": True,
                                       "bounds": [0.0, 0.1]}},
    "test": {"runs": ["20210816_08g_010w_050_050_001"], "rms": 0.0218, "points": 370,
             "scores": [{"run": "20210816_08g_010w_050_050_001", "kind": "case_fronts",
                         "phase": "fluid", "rms": 0.0076, "points": 185}]},
    "defaults": {"values": {"fluid.manning_n": 0.01},
                 "fit": {"rms": 0.0623, "scores": [
                     {"run": "20210816_04g_010w_050_050_001", "phase": "fluid",
                      "rms": 0.0787}]},
                 "test": {"rms": 0.0368, "scores": [
                     {"run": "20210816_08g_010w_050_050_001", "phase": "fluid",
                      "rms": 0.0486}]}},
}


def test_the_webb_report_shows_a_calibration_result_apart_from_the_defaults(tmp_path,
                                                                            monkeypatch):
    from graflow.experiments import webb_2024

    path = write(tmp_path / "calibration.json", SYNTHETIC)
    lines = webb_2024.calibration_lines(path)
    text = "\n".join(lines)
    assert lines[0] == "### Calibration (fitted values; not used above)"
    assert "**unfitted defaults**" in text and "not the case's defaults" in text
    assert "| `fluid.manning_n` | 0.01 | 0.0996 ± 0.0004 | [0.0995, 0.1] (reaches a bound) " \
           "| [0, 0.1] |" in text
    assert "| 20210816_04g_010w_050_050_001 | fit | fluid | 7.87 | 1.8 |" in text
    assert "| 20210816_08g_010w_050_050_001 | held out | fluid | 4.86 | 0.76 |" in text
    assert "of the held-out runs: 3.68 cm with the defaults, 2.18 cm fitted" in text
    assert "(200 cells)" in text and "runs not used for the fit: " \
           "20210816_08g_010w_050_050_001" in text
    assert webb_2024.calibration_lines(tmp_path / "none.json") == []
    # the case's report section ends with it when the result is there
    monkeypatch.setattr(webb_2024, "calibration_file", lambda: path)
    section = webb_2024.Webb2024().report_sections({"name": "webb-2024", "runs": {}}, [],
                                                   tmp_path)
    assert section[0] == "### Fronts against the measurements"
    assert section[-len(lines):] == lines
    # the shipped result is the one the case reports by default
    shipped = webb_2024.calibration_file()
    assert shipped.is_file() and webb_2024.calibration_lines(shipped)[0] == lines[0]
