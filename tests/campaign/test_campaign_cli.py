"""``graflow experiment`` through typer's CliRunner."""

from __future__ import annotations

import json

from typing import ClassVar

from conftest import DUMMY, DummyDamBreak, registered, write_gauge_curve
from typer.testing import CliRunner

from graflow import kernel_cache
from graflow.cli import app
from graflow.io import open_run

runner = CliRunner()


def comparison_available() -> bool:
    from graflow.campaign.metrics import comparison_module

    return comparison_module() is not None


def test_help():
    res = runner.invoke(app, ["experiment", "--help"])
    assert res.exit_code == 0, res.output
    for option in ("--out", "--cells", "--data-dir", "--quiet", "--list"):
        assert option in res.output


def test_list(dummy_case):
    res = runner.invoke(app, ["experiment", "--list"])
    assert res.exit_code == 0, res.output
    line = next(li for li in res.output.splitlines() if li.startswith(DUMMY + "\t"))
    assert DummyDamBreak.title in line and DummyDamBreak.reference in line
    assert "aliases:" in res.output
    assert f"dummies\t{DUMMY}" in res.output


def test_unknown_name_exits_2_and_writes_nothing(dummy_case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["experiment", DUMMY, "no-such-case"])
    assert res.exit_code == 2, res.output
    assert "no-such-case" in res.output and DUMMY in res.output and "dummies" in res.output
    assert list(tmp_path.iterdir()) == []


def test_bad_cells_exits_2_and_writes_nothing(dummy_case, tmp_path):
    res = runner.invoke(app, ["experiment", DUMMY, "--cells", "3", "--out",
                              str(tmp_path / "c"), "--quiet"])
    assert res.exit_code == 2, res.output
    assert "cells" in res.output
    assert not (tmp_path / "c").exists()


def test_no_name_exits_2(dummy_case):
    res = runner.invoke(app, ["experiment"])
    assert res.exit_code == 2 and DUMMY in res.output


def test_end_to_end_alias_default_out(dummy_case, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GRAFLOW_DATA_DIR", str(tmp_path / "data"))
    write_gauge_curve(tmp_path / "data")  # no --data-dir: $GRAFLOW_DATA_DIR
    res = runner.invoke(app, ["experiment", "dummies", "--cells", "20"])
    assert res.exit_code == 0, res.output
    out = tmp_path / "campaigns" / "dummies"
    assert f"wrote {out.relative_to(tmp_path)}" in res.output
    ds, _ = open_run(out / "runs" / DUMMY / "deep.nc")
    assert ds.sizes["x"] == 20
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    comp = [r for r in rows if r["kind"] == "comparison"]
    assert comp and all(r["status"] != "missing" for r in comp)  # the data were found
    report = (out / "report.md").read_text()
    assert "no measured data" not in report
    if comparison_available():
        score, = comp
        assert score["status"] == "ok" and score["value"] > 0
        assert "gauge_error:gauge_downstream" in report


def test_end_to_end_out_and_quiet(dummy_case, tmp_path):
    out = tmp_path / "c"
    res = runner.invoke(app, ["experiment", DUMMY, "--out", str(out), "--quiet",
                              "--data-dir", str(tmp_path / "nodata")])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""  # no progress
    assert res.stdout == f"wrote {out} (report: {out / 'report.md'})\n"  # the summary stays
    for name in ("config.json", "provenance.json", "metrics.json", "metrics.csv", "report.md"):
        assert (out / name).is_file()
    assert "no measured data" in (out / "report.md").read_text()


def test_failed_run_exits_3(dummy_case, tmp_path, monkeypatch):
    import graflow.solver as solver

    def broken(scene, progress=None, **kw):
        raise RuntimeError("max_steps reached")

    monkeypatch.setattr(solver, "run", broken)
    res = runner.invoke(app, ["experiment", DUMMY, "--out", str(tmp_path / "c"), "--quiet"])
    assert res.exit_code == 3, res.output
    assert f"{DUMMY}/deep" in res.output and (tmp_path / "c" / "report.md").is_file()


class BracketedDummy(DummyDamBreak):
    """The dummy with sensitivities whose labels hold square brackets, like the real cases'
    ``dry[bend radius 0.25 m]`` and ``saturated[uniform 1 m headbox]``."""

    name: ClassVar[str] = "dummy-bracketed"

    def sensitivities(self) -> dict[str, dict]:
        return {"bend radius 0.25 m": {"upstream_depth": 0.9},
                "uniform 1 m headbox": {"upstream_depth": 0.8}}


def test_progress_shows_bracketed_labels_and_the_plots(tmp_path, monkeypatch):
    monkeypatch.setattr(kernel_cache, "will_compile", lambda scenes: True)
    out = tmp_path / "c"
    with registered(BracketedDummy):
        res = runner.invoke(app, ["experiment", BracketedDummy.name, "--cells", "20",
                                  "--out", str(out), "--data-dir", str(tmp_path)],
                            env={"COLUMNS": "250"})
    assert res.exit_code == 0, res.output
    err = res.stderr
    name = BracketedDummy.name
    for label in (f"{name}/deep", f"{name}/shallow@2x", f"{name}/deep[bend radius 0.25 m]",
                  f"{name}/shallow[uniform 1 m headbox]", f"{name}/plots"):
        assert label in err, label
    assert "2/2" in err  # the plots, counted
    assert "t = 0.05 / 0.05 s" in err and "left" in err  # the runs, in the shared style
    assert err.startswith(kernel_cache.MESSAGE)  # the notice, before any bar
    assert kernel_cache.MESSAGE not in res.stdout
    assert res.stdout == f"wrote {out} (report: {out / 'report.md'})\n"


class PartlyApplicableDummy(DummyDamBreak):
    """A sensitivity that acts on the shallow run only (as the Manning n of the
    Taylor-Noonan case, which a dry run does not have)."""

    name: ClassVar[str] = "dummy-partly"
    shallow_factor: float = 0.5

    def runs(self) -> dict:
        return {"deep": self._scene(self.upstream_depth),
                "shallow": self._scene(self.shallow_factor * self.upstream_depth)}

    def sensitivities(self) -> dict[str, dict]:
        return {"shallow 0.4": {"shallow_factor": 0.4}}


def test_a_sensitivity_that_leaves_a_run_unchanged_is_not_run(tmp_path):
    out = tmp_path / "c"
    with registered(PartlyApplicableDummy):
        res = runner.invoke(app, ["experiment", PartlyApplicableDummy.name, "--cells", "20",
                                  "--out", str(out), "--data-dir", str(tmp_path)],
                            env={"COLUMNS": "250"})
    assert res.exit_code == 0, res.output
    name = PartlyApplicableDummy.name
    assert f"{name}/shallow[shallow 0.4]" in res.stderr
    assert f"{name}/deep[shallow 0.4]" not in res.stderr  # not run
    import json

    rows = [r for r in json.loads((out / "metrics.json").read_text())["rows"]
            if r["kind"] == "sensitivity"]
    by_run = {r["run"]: r for r in rows}
    assert by_run["deep"]["status"] == "not applicable" and by_run["deep"]["value"] is None
    assert by_run["shallow"]["status"] == "ok" and by_run["shallow"]["value"] is not None
    report_md = (out / "report.md").read_text()
    assert "| shallow 0.4 | deep | — | shallow 0.4: leaves this run's scene unchanged" in report_md
