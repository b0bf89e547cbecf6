"""The campaign's resolution check and sensitivity reruns (graflow.campaign.resolution)."""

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
    report = (out / "report.md").read_text()
    assert "### Resolution check" in report and "### Sensitivity" in report
    assert "deeper reservoir" in report


def test_checks_can_be_switched_off(tmp_path):
    with registered(SensitiveDummy):
        out = run_campaign(["dummy-sensitive"], tmp_path / "c", data_dir=tmp_path / "data",
                           resolution_check=False)
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    assert not [r for r in rows if r["kind"] in ("resolution", "sensitivity")]
