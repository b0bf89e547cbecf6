"""The campaign's resolution and time-step checks and sensitivity reruns
(graflow.campaign.resolution)."""

import json
from typing import ClassVar

from graflow.campaign import run_campaign

from conftest import DummyDamBreak, registered


class SensitiveDummy(DummyDamBreak):
    name: ClassVar[str] = "dummy-sensitive"
    title: ClassVar[str] = "Dummy with a chosen value"

    def sensitivities(self):
        return {"deeper reservoir": {"upstream_depth": 1.2}, "same": {"upstream_depth": 1.0}}


def test_resolution_and_sensitivity_rows_and_report(tmp_path):
    with registered(SensitiveDummy):
        out = run_campaign(["dummy-sensitive"], tmp_path / "c", data_dir=tmp_path / "data")
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    res = [r for r in rows if r["kind"] == "resolution"]
    assert {r["run"] for r in res} == {"deep", "shallow"}
    assert all("from 50 to 100 cells" in r["detail"] for r in res)
    assert all("no measurement error" in r["detail"] for r in res)
    sens = {(r["metric"], r["run"]): r for r in rows if r["kind"] == "sensitivity"}
    # the same configuration leaves every scene unchanged: not run, "not applicable"; a
    # deeper reservoir changes the profile (the dummy's bed is wet everywhere, so its front
    # does not move)
    assert sens[("same", "deep")]["status"] == "not applicable"
    assert sens[("same", "deep")]["value"] is None
    assert "unchanged (not run)" in sens[("same", "deep")]["detail"]
    assert "mean |Δh| 0 m" not in sens[("deeper reservoir", "deep")]["detail"]
    # the dummy runs at the single-medium 'auto' Courant number 0.5; its rerun at 0.25
    steps = {r["run"]: r for r in rows if r["kind"] == "time_step"}
    assert set(steps) == {"deep", "shallow"}
    for r in steps.values():
        assert r["detail"].startswith("from Courant 0.5 to 0.25 (")
        assert "between N and 2N cells is" in r["detail"]
        assert r["status"] == "ok" and r["passed"] is True
    config = json.loads((out / "config.json").read_text())
    assert config["checks"] == {"resolution": True, "time_step": True}
    report = (out / "report.md").read_text()
    assert "### Resolution check" in report and "### Sensitivity" in report
    assert "### Time-step check" in report
    assert "deeper reservoir" in report


def test_checks_can_be_switched_off(tmp_path):
    with registered(SensitiveDummy):
        out = run_campaign(["dummy-sensitive"], tmp_path / "c", data_dir=tmp_path / "data",
                           resolution_check=False)
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    assert not [r for r in rows if r["kind"] in ("resolution", "sensitivity")]
    # the time-step check alone: no grid change to set it beside
    steps = [r for r in rows if r["kind"] == "time_step"]
    assert len(steps) == 2 and not any("between N and 2N" in r["detail"] for r in steps)
    with registered(SensitiveDummy):
        out = run_campaign(["dummy-sensitive"], tmp_path / "d", data_dir=tmp_path / "data",
                           resolution_check=False, time_step_check=False)
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    assert not [r for r in rows if r["kind"] in ("resolution", "sensitivity", "time_step")]
    assert "### Time-step check" not in (out / "report.md").read_text()
