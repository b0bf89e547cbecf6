"""The webb-2024 case: every kind of run of data/webb-2024/Experimental_Conditions.txt builds
the scene of its row; the run selection; `graflow experiment webb-2024` on the shipped runs
writes its report with every front plot, and its scores are those graflow.comparison computes
from the campaign's NetCDF files and the measured records."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from graflow.experiments import REGISTRY
from graflow.experiments import webb_2024 as W
from graflow.comparison import fronts as F

TABLE = Path(__file__).resolve().parents[2] / "data" / "webb-2024" / "Experimental_Conditions.txt"

#: one run of each kind: 1 g water, 1 g glycerol, 1 g kaolin; 4.6, 14 and 28 g glycerol;
#: 4.6 g water; 14 and 28 g kaolin; the pure-fluid 00g runs (1 g water, whose row lists
#: H_p0 = 0.05 m with d_p = 0; 4.6 g water; 28 g glycerol; 4.6 g kaolin)
KINDS = ("20210816_08g_010w_050_050_001", "20210824_04g_012g_050_050_001",
         "20211126_08g_020k_050_050_001", "20210804_08g_050g_050_050_005",
         "20210623_08g_150g_050_050_015", "20210430_02g_300g_050_050_030",
         "20210914_06g_010w_050_050_005", "20211125_04g_010k_050_050_015",
         "20211126_08g_020k_050_050_030", "20210816_00g_010w_050_050_001",
         "20210915_00g_010w_000_050_005", "20210504_00g_300g_000_050_030",
         "20220412_00g_020k_000_050_005")


def _rows():
    """The table read independently of the case: code → column name → text."""
    lines = TABLE.read_text().splitlines()
    head = lines[0].split()
    return {c[0]: dict(zip(head, c)) for c in (line.split() for line in lines[1:]) if c}


def test_every_kind_of_run_builds_the_scene_of_its_row():
    rows = _rows()
    assert len(rows) == 65
    levels = {round(float(r["N"]), 1) for r in rows.values()}
    assert levels == {1.0, 4.6, 14.0, 28.1}
    covered = {(round(float(rows[c]["N"]), 1), rows[c]["IF"], float(rows[c]["d_p"]) > 0)
               for c in KINDS}
    assert {n for n, _, _ in covered} == levels and {f for _, f, _ in covered} == {"w", "g", "k"}
    case = REGISTRY["webb-2024"](run_codes=KINDS)
    scenes = case.runs()
    assert list(scenes) == list(KINDS)
    for code, scene in scenes.items():
        row = {k: (v if k in ("TestCode", "IF") else float(v)) for k, v in rows[code].items()}
        assert scene.numerics.gravity == row["G"], code  # N g as the table gives it
        assert scene.domain.geometry == "axisymmetric" and scene.domain.left == "wall"
        assert scene.fluid.density == row["rho_f"] and scene.fluid.viscosity == row["mu_f"]
        nu = row["mu_f"] / row["rho_f"]
        assert scene.fluid.manning_n == min(round(0.01 * math.sqrt(nu / 1e-6), 3), 0.1)
        init = scene.initial
        if row["d_p"] == 0:  # 00g: fluid alone, H_f0 deep over r0
            assert scene.grains is None and init.mixture_layer is None
            (box,) = init.fluid_layer.thickness.shapes
            assert (box.start, box.end, box.value) == (0.0, row["r_0"], row["H_f0"])
        else:
            g = scene.grains
            assert (g.diameter, g.density, g.volume_fraction) == (
                row["d_p"], row["rho_p"], row["phi_p"])
            (box,) = init.mixture_layer.thickness.shapes
            assert (box.start, box.end, box.value) == (0.0, row["r_0"], row["H_p0"])
            assert init.mixture_layer.solid_volume_fraction.background == row["phi_p"]
            assert row["H_f0"] == row["H_p0"] and init.fluid_layer is None  # just saturated
        assert ("Newtonian" in scene.description) == (row["IF"] == "k")
        record = W.load_record(code)
        if record is None:  # no record shipped: 0.8 s scaled with the fall time √(H/G)
            assert scene.numerics.end_time == pytest.approx(0.8 * math.sqrt(9.81 / row["G"]),
                                                            abs=1e-4)
        else:  # the whole record and two frames more
            assert scene.numerics.end_time >= record["fluid"].time[-1] + 1 / W.FPS


def test_the_glycerol_of_157_mPa_s_keeps_n_within_chertocks_range():
    scene = REGISTRY["webb-2024"](run_codes=("20220411_08g_1500g_050_050_005",)).runs()
    assert next(iter(scene.values())).fluid.manning_n == 0.1  # the rule gives 0.113


def test_run_selection():
    assert sorted(W.select()) == sorted(W.SHIPPED)  # the shipped records by default
    assert len(W.select(["all"])) == 65
    assert W.select(gravity=[28], bead_mm=[8], fluids=["kaolin"]) == [
        "20211125_08g_010k_050_050_030", "20211126_08g_020k_050_050_030"]
    assert all("_00g_" in c for c in W.select(bead_mm=[0]))
    assert len(W.select(bead_mm=[0])) == 9  # the table's 00g rows
    with pytest.raises(ValueError, match="unknown"):
        W.select(["20990101_08g_010w_050_050_001"])
    with pytest.raises(ValueError, match="no Webb"):
        REGISTRY["webb-2024"](gravity_levels=(50.0,)).runs()


def test_campaign_report_plots_and_scores_agree_with_the_netcdf_files(tmp_path):
    """`graflow experiment webb-2024 --cells 100` on the shipped runs (with the resolution
    check and the open-parameter sensitivities)."""
    from graflow.cli import app

    out = tmp_path / "campaign"
    result = CliRunner().invoke(app, ["experiment", "webb-2024", "--cells", "100", "-q",
                                      "--out", str(out)])
    assert result.exit_code == 0, result.output
    report = (out / "report.md").read_text()
    rows = json.loads((out / "metrics.json").read_text())["rows"]
    case = REGISTRY["webb-2024"](cells=100)
    for name in ("Fronts against the measurements", "Summary by gravity, bead size and fluid",
                 "Fluid leads the grains", "Release delay", "front definition",
                 "values the experiments leave open", "Release:", "Front criteria:"):
        assert name in report, name
    plots = out / "plots" / "webb-2024"
    assert (plots / "front_errors.png").is_file()
    assert "(plots/webb-2024/front_errors.png)" in report
    for code in W.SHIPPED:
        for png in ("fronts.png", "release_delay.png"):
            assert (plots / code / png).stat().st_size > 10_000, (code, png)
            assert f"(plots/webb-2024/{code}/{png})" in report
        c = W.conditions()[code]
        record = F.load_runout(W.DATA / f"{code}.txt", 240.0)
        with xr.open_dataset(out / "runs" / "webb-2024" / f"{code}.nc") as ds:
            ds.load()
        t = F.times(ds)
        if c.has_grains:
            rp = F.grain_front(ds, 0.25 * c.diameter, c.packing)
            rf = F.fluid_front(ds, 0.25 * c.diameter, edge=rp)
            model = {"fluid": rf, "grain": rp}
        else:
            model = {"fluid": F.fluid_front(ds, 1e-3)}
        mine = {r["metric"]: r for r in rows if r["case"] == "webb-2024" and r["run"] == code}
        for phase, r in model.items():
            s = F.score_front(t, r, record[phase], c.r0)
            assert s["status"] == "ok" and s["n_scored"] == s["n_measured"]
            assert s["n_uncovered"] == 0  # the run covers the whole record
            row = mine[f"{phase}_front_rms"]
            # the campaign scored the in-memory dataset; the file holds the same float64
            # fields, its times rounded to the microsecond (TIME_TOLERANCE snaps them)
            assert row["value"] == pytest.approx(s["rms"], rel=1e-12, abs=1e-12), (code, phase)
            for key in ("rms_rel", "final_error", "final_rel", "uncertainty_rms"):
                assert mine[f"{phase}_front_{key}"]["value"] == pytest.approx(
                    s[key], rel=1e-12, abs=1e-12), (code, phase, key)
            for k, rms in enumerate(s["rms_camera"], start=1):
                assert mine[f"{phase}_front_rms_camera{k}"]["value"] == pytest.approx(
                    rms, rel=1e-12, abs=1e-12)
            assert f"{s['rms'] * 100:.3g}" in report
        if c.has_grains:
            lead = F.lead_agreement(t, model["fluid"], model["grain"], record["fluid"],
                                    record["grain"])
            assert mine["fluid_lead_sign_fraction"]["value"] == pytest.approx(lead["fraction"])
        # the case's own scores of the file's dataset are the same
        assert case.scores(code, ds)["fluid"]["rms"] == pytest.approx(
            mine["fluid_front_rms"]["value"], rel=1e-12)
    sens = [r for r in rows if r["case"] == "webb-2024" and r["kind"] == "score_sensitivity"]
    labels = {r["metric"].rsplit(":", 1)[0] for r in sens}
    assert labels == set(case.sensitivities())  # every open value's effect on the scores
    delays = [r for r in rows if r["case"] == "webb-2024" and r["kind"] == "release_delay"]
    assert len(delays) == len(W.DELAYS) * 5  # 3 runs: 2 + 2 + 1 phases
    vol = [r for r in rows if r["kind"] == "axisymmetric_conservation"]
    # ∫ h 2πr dr: round-off (model volume conserved to 1e-12, tests/verification)
    assert len(vol) == 5 and max(abs(r["value"]) for r in vol) < 1e-12
    assert np.isfinite([r["value"] for r in vol]).all()


def test_cli_run_selection_reaches_the_case(tmp_path):
    from graflow import campaign
    from graflow.cli import app

    built = campaign.build_cases(["webb-2024"], 50, {"gravity_levels": (28.0,),
                                                     "bead_sizes": (8,), "fluids": ("k",)})
    assert list(built[0].scenes) == ["20211125_08g_010k_050_050_030",
                                     "20211126_08g_020k_050_050_030"]
    runner = CliRunner()
    bad = runner.invoke(app, ["experiment", "webb-2024", "--runs", "20990101_08g_x", "-q",
                              "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "unknown Webb et al. test code" in bad.output
    other = runner.invoke(app, ["experiment", "he-2022-dry", "--fluid", "w", "-q",
                                "--out", str(tmp_path / "y")])
    assert other.exit_code == 2 and "no run selection" in other.output
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
