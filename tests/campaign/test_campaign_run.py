"""graflow.campaign.run_campaign on the dummy case: every file, metrics, report, determinism."""

from __future__ import annotations

import csv
import json
import re
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import DUMMY, DummyDamBreak, graflow_commit, registered

import graflow
from graflow.campaign import CaseBuildError, UnknownExperimentError, run_campaign
from graflow.io import open_run
from graflow.schemas import parse_scene

RUNS = ("deep", "shallow")


def _rows(out: Path) -> list[dict]:
    return json.loads((out / "metrics.json").read_text(encoding="utf-8"))["rows"]


def _find(rows, **match):
    return [r for r in rows if all(r.get(k) == v for k, v in match.items())]


def test_writes_every_file(campaign_dir):
    out = campaign_dir
    for name in ("config.json", "provenance.json", "metrics.json", "metrics.csv", "report.md"):
        assert (out / name).is_file(), name
    for run in RUNS:
        ds, gauges = open_run(out / "runs" / DUMMY / f"{run}.nc")
        assert ds.sizes == {"time": 6, "x": 50}
        assert gauges is not None and "downstream" in gauges["station_name"].values
        plots = {p.name for p in (out / "plots" / DUMMY / run).iterdir()}
        # profile_times (0, 0.03, 0.05, 9): 9 s lies beyond the run's last output time
        assert plots == {"profile_000.png", "profile_003.png", "profile_005.png",
                         "profiles_overview.png", "gauge_heights.png"}
    leftovers = [p for p in out.rglob("*") if ".tmp" in p.name]
    assert leftovers == []  # atomic writes leave no temporary file


def test_config_is_canonical_and_complete(campaign_dir):
    text = (campaign_dir / "config.json").read_text(encoding="utf-8")
    config = json.loads(text)
    assert text == json.dumps(config, sort_keys=True, indent=2, ensure_ascii=False) + "\n"
    entry = config["cases"][DUMMY]
    case = DummyDamBreak()
    assert entry["model"] == case.model_dump(mode="json") == {"cells": 50,
                                                              "upstream_depth": 1.0}
    assert set(entry["runs"]) == set(RUNS)
    for run, scene in case.runs().items():
        assert entry["runs"][run] == scene.model_dump(mode="json")
        assert parse_scene(entry["runs"][run]) == scene  # the full scene: it rebuilds the run
    assert entry["reference"] == DummyDamBreak.reference
    assert config["cells_override"] is None


def test_provenance(campaign_dir):
    prov = json.loads((campaign_dir / "provenance.json").read_text(encoding="utf-8"))
    assert prov["graflow_version"] == graflow.__version__
    # the campaign ran inside an unrelated git repository (campaign_dir): graflow's commit
    assert prov["git_commit"] == graflow_commit()
    assert prov["graflow_source"] == str(Path(graflow.__file__).resolve().parent)
    report = (campaign_dir / "report.md").read_text(encoding="utf-8")
    if prov["git_commit"] is not None:
        assert prov["graflow_origin"] == "git checkout"
        assert f"commit `{prov['git_commit']}`" in report
    else:
        assert prov["graflow_origin"].startswith("no git") and "no git" in report
    assert prov["versions"]["numpy"] == np.__version__
    assert prov["versions"]["xarray"] == xr.__version__
    assert set(prov["versions"]) == {"numpy", "numba", "xarray", "netCDF4", "pydantic",
                                     "python"}
    assert prov["platform"] and prov["cpu_count"] >= 1
    start, end = (datetime.fromisoformat(prov[k]) for k in ("start", "end"))
    assert start.utcoffset().total_seconds() == 0 and start <= end
    for run in RUNS:
        info = prov["runs"][DUMMY][run]
        ds, _ = open_run(campaign_dir / info["file"])
        assert info["steps"] == ds.attrs["graflow_steps"] > 0
        assert info["status"] == "completed" and info["paths"] == ["pure_fluid"]
        assert info["wall_time_s"] > 0


def test_metrics_rows_and_statuses(campaign_dir):
    rows = _rows(campaign_dir)
    passed, = _find(rows, kind="signature", metric="deep_is_deeper")
    assert passed["passed"] is True and passed["status"] == "passed"
    undecided, = _find(rows, kind="signature", metric="front_position")
    assert undecided["passed"] is None and undecided["status"] == "undecided"
    missing, = _find(rows, kind="comparison", metric="gauge:gauge_downstream.csv")
    assert missing["status"] == "missing" and missing["passed"] is None
    assert missing["run"] == "deep"
    assert _find(rows, kind="data", metric="measured_data")[0]["status"] == "missing"
    for run in RUNS:  # walls on both ends: the fluid volume is conserved to round-off
        fluid, = _find(rows, run=run, metric="fluid_volume_change")
        assert fluid["status"] == "ok" and abs(fluid["value"]) < 1e-12
        grain, = _find(rows, run=run, metric="grain_volume_change")
        assert grain["status"] == "n/a" and grain["value"] is None
    # the CSV holds the same rows
    with open(campaign_dir / "metrics.csv", newline="", encoding="utf-8") as f:
        table = list(csv.DictReader(f))
    assert len(table) == len(rows)
    assert [(r["case"], r["run"] or "", r["metric"], r["status"]) for r in rows] == \
        [(r["case"], r["run"], r["metric"], r["status"]) for r in table]
    assert table[rows.index(passed)]["passed"] == "true"


def test_report_mentions_everything(campaign_dir):
    text = (campaign_dir / "report.md").read_text(encoding="utf-8")
    assert DummyDamBreak.title in text and DummyDamBreak.reference in text
    assert "50 cells" in text
    assert re.search(r"✔ \*\*deep_is_deeper\*\*.*max depth deep", text)
    assert re.search(r"\? \*\*front_position\*\*.*no measured front position", text)
    assert "no measured data in " in text and f"{DUMMY}/README.md" in text
    for run in RUNS:
        assert re.search(rf"\| {run} \| \d+ \| [0-9.e-]+ \| completed \|", text)
    links = re.findall(r"\]\(([^)]+)\)", text)
    assert any(link.endswith("gauge_heights.png") for link in links)
    for link in links:  # every link is relative and resolves
        assert not Path(link).is_absolute()
        assert (campaign_dir / link).is_file(), link
    assert "Conservation" in text and "e-" in text.split("### Conservation")[1]


def test_second_campaign_has_identical_data(campaign_dir, tmp_path):
    other = tmp_path / "again"
    with registered():
        run_campaign([DUMMY], other, data_dir=tmp_path / "data")
    for run in RUNS:
        a, ga = open_run(campaign_dir / "runs" / DUMMY / f"{run}.nc")
        b, gb = open_run(other / "runs" / DUMMY / f"{run}.nc")
        xr.testing.assert_equal(a, b)
        xr.testing.assert_equal(ga, gb)
    configs = [json.loads((d / "config.json").read_text()) for d in (campaign_dir, other)]
    for c in configs:
        c.pop("data_dir")
    assert configs[0] == configs[1]
    # the same metrics (details name the data directory, which differs here)
    strip = [[{k: v for k, v in r.items() if k != "detail"} for r in _rows(d)]
             for d in (campaign_dir, other)]
    assert strip[0] == strip[1]


def test_cells_override(dummy_case, tmp_path):
    out = run_campaign([DUMMY], tmp_path / "c", cells=20, data_dir=tmp_path)
    config = json.loads((out / "config.json").read_text(encoding="utf-8"))
    assert config["cases"][DUMMY]["model"]["cells"] == 20 and config["cells_override"] == 20
    ds, _ = open_run(out / "runs" / DUMMY / "deep.nc")
    assert ds.sizes["x"] == 20
    assert "20 cells" in (out / "report.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("names, cells, error", [
    (["no-such-case"], None, UnknownExperimentError),
    ([DUMMY, "no-such-case"], None, UnknownExperimentError),
    ([DUMMY], 5, CaseBuildError),  # below the case's minimum resolution
    ([DUMMY, "dummy-broken"], None, CaseBuildError),  # a scene that does not validate
])
def test_bad_input_writes_nothing(dummy_case, tmp_path, names, cells, error):
    out = tmp_path / "nested" / "out"
    with pytest.raises(error) as info:
        run_campaign(names, out, cells=cells, data_dir=tmp_path)
    assert not (tmp_path / "nested").exists()
    if error is UnknownExperimentError:
        assert DUMMY in info.value.known and "dummies" in info.value.known
        assert DUMMY in str(info.value)


def test_failed_run_is_reported(dummy_case, tmp_path, monkeypatch):
    import graflow.solver as solver

    real = solver.run

    def flaky(scene, progress=None, **kw):
        if "0.5" in scene.title:  # the shallow run
            raise RuntimeError("numerics.max_steps reached")
        return real(scene, progress=progress, **kw)

    monkeypatch.setattr(solver, "run", flaky)
    out = run_campaign([DUMMY], tmp_path / "c", data_dir=tmp_path)
    prov = json.loads((out / "provenance.json").read_text(encoding="utf-8"))
    assert prov["runs"][DUMMY]["shallow"]["status"] == "error"
    assert prov["runs"][DUMMY]["deep"]["status"] == "completed"
    assert not (out / "runs" / DUMMY / "shallow.nc").exists()
    rows = _rows(out)
    assert _find(rows, run="shallow", kind="run")[0]["status"] == "error"
    # the signature needs both runs: its error is a row, not a crash
    assert _find(rows, kind="signature")[0]["status"] == "error"
    from graflow.campaign import failed_runs
    assert failed_runs(out) == [f"{DUMMY}/shallow"]


def test_gauge_output_error_keeps_the_main_output(dummy_case, tmp_path, monkeypatch):
    import graflow.io

    def broken(result):
        raise ValueError("gauge_fields have the wrong shape")

    monkeypatch.setattr(graflow.io, "gauge_dataset", broken)
    out = run_campaign([DUMMY], tmp_path / "c", data_dir=tmp_path)
    ds, gauges = open_run(out / "runs" / DUMMY / "deep.nc")
    assert gauges is None and ds.sizes["x"] == 50
    info = json.loads((out / "provenance.json").read_text())["runs"][DUMMY]["deep"]
    assert "wrong shape" in info["output_error"] and info["status"] == "completed"
    from graflow.campaign import failed_runs
    assert failed_runs(out) == [f"{DUMMY}/deep", f"{DUMMY}/shallow"]
    assert "wrong shape" in _find(_rows(out), run="deep", kind="run")[0]["detail"]
    # the gauge plot falls back to the output fields at the gauge's position
    assert (out / "plots" / DUMMY / "deep" / "gauge_heights.png").is_file()


def test_progress_callback_sees_every_run(dummy_case, tmp_path):
    seen, phases = set(), []
    run_campaign([DUMMY], tmp_path / "c", data_dir=tmp_path,
                 progress=lambda label, t, end, steps: seen.add((label, end)),
                 phase_progress=lambda label, done, total: phases.append((label, done, total)))
    assert seen >= {(f"{DUMMY}/deep", 0.05), (f"{DUMMY}/shallow", 0.05)}
    # the plots after the runs: announced before the first, counted after each
    assert phases == [(f"{DUMMY}/plots", k, 2) for k in range(3)]


class FailingDummy(DummyDamBreak):
    name = "dummy-failing"

    def signatures(self, results):
        from graflow.experiments.base import Signature

        return [Signature("impossible", "never holds", False, "measured 1, expected 2")]


def test_failed_signature_is_marked(tmp_path):
    with registered(FailingDummy):
        out = run_campaign(["dummy-failing"], tmp_path / "c", cells=20, data_dir=tmp_path)
    row, = _find(_rows(out), kind="signature")
    assert row["status"] == "failed" and row["passed"] is False
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "✘ **impossible** — never holds: measured 1, expected 2" in text
    assert "0 ✔, 1 ✘, 0 ?" in text
