"""graflow.campaign pieces: phase conservation, measured data / comparison rows, provenance."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
import xarray as xr
from conftest import DUMMY, DummyDamBreak, write_gauge_curve

from graflow.campaign import metrics, provenance
from graflow.campaign.files import canonical_json
from graflow.campaign.plots import available_times


def _dataset(fields: dict, x=np.linspace(0.05, 0.95, 10), attrs=None) -> xr.Dataset:
    data = {k: (("time", "x"), np.asarray(v, dtype=float)) for k, v in fields.items()}
    return xr.Dataset(data, coords={"x": x, "time": [0.0, 1.0]}, attrs=attrs or {})


def test_phase_volumes_of_all_three_layers():
    ones = np.ones((2, 10))
    ds = _dataset({
        "mixture_layer_thickness": ones * [[1.0], [1.1]],
        "mixture_layer_solid_volume_fraction": ones * 0.5,
        "grain_layer_thickness": ones * [[0.2], [0.2]],
        # φ^g lives only where the grain layer is: its maximum is the medium's
        "grain_layer_solid_volume_fraction": np.where(np.arange(10) < 5, 0.6, 0.0) * ones,
        "fluid_layer_thickness": ones * [[0.3], [0.1]],
    })
    grain, fluid = metrics.phase_volumes(ds)
    dx = 0.1
    np.testing.assert_allclose(grain, [10 * dx * (0.5 + 0.12), 10 * dx * (0.55 + 0.12)])
    np.testing.assert_allclose(fluid, [10 * dx * (0.5 + 0.3), 10 * dx * (0.55 + 0.1)])
    rows = {r["metric"]: r for r in metrics.conservation_rows("c", "r", ds)}
    assert rows["grain_volume_change"]["value"] == pytest.approx(0.05 / 0.62)
    assert rows["fluid_volume_change"]["value"] == pytest.approx(-0.15 / 0.8)
    assert {r["status"] for r in rows.values()} == {"ok"}


def test_grain_fraction_falls_back_to_the_scene():
    ones = np.ones((2, 10))
    scene = {"grains": {"volume_fraction": 0.58}}
    ds = _dataset({"grain_layer_thickness": ones, "grain_layer_solid_volume_fraction": 0 * ones},
                  attrs={"graflow_scene": json.dumps(scene)})
    assert metrics.grain_volume_fraction(ds) == 0.58
    grain, fluid = metrics.phase_volumes(ds)
    np.testing.assert_allclose(grain, 0.58 * 1.0)
    rows = {r["metric"]: r for r in metrics.conservation_rows("c", "r", ds)}
    assert rows["fluid_volume_change"]["status"] == "n/a"
    assert rows["grain_volume_change"]["value"] == pytest.approx(0.0)


def test_comparison_module_absent(tmp_path, monkeypatch):
    monkeypatch.setattr(metrics, "comparison_module", lambda: None)
    write_gauge_curve(tmp_path)
    rows, info = metrics.comparison_rows(DUMMY, DummyDamBreak(), {}, {}, tmp_path)
    row, = rows
    assert row["status"] == "unavailable" and row["detail"] == metrics.UNAVAILABLE
    assert row["passed"] is None and row["run"] == "deep"
    assert info["present"] == ["gauge_downstream.csv"] and info["note"] == metrics.UNAVAILABLE


def test_comparison_rows_with_the_comparison_module(tmp_path):
    comparison = pytest.importorskip("graflow.comparison")
    write_gauge_curve(tmp_path)
    ds = xr.Dataset(coords={"x": [0.0, 1.0], "time": [0.0, 0.05]})
    gauges = xr.Dataset(
        {"fluid_layer_thickness": (("station", "gauge_time"), [[0.1, 0.1, 0.1]])},
        coords={"station_name": ("station", ["downstream"]), "station_x": ("station", [0.5]),
                "gauge_time": [0.0, 0.025, 0.05]})
    rows, info = metrics.comparison_rows(DUMMY, DummyDamBreak(), {"deep": ds},
                                         {"deep": gauges}, tmp_path)
    row, = rows
    assert row["status"] == "ok" and row["run"] == "deep"  # the case's measurement names it
    assert row["metric"] == "gauge_error:gauge_downstream"
    # model 0.1 m against 0.100, 0.100, 0.105 m: RMS 0.005/sqrt(3)
    assert row["value"] == pytest.approx(0.005 / np.sqrt(3)) and row["units"] == "m"
    assert "rms" in row["detail"] and row["score"]["station"] == "downstream"
    (run, curve), = info["curves"]
    assert run == "deep" and isinstance(curve, comparison.Curve)
    np.testing.assert_allclose(curve.y, [0.1, 0.1, 0.105])  # cm -> m


def test_curve_without_sidecar_is_missing(tmp_path):
    pytest.importorskip("graflow.comparison")
    write_gauge_curve(tmp_path, sidecar=False)
    rows, info = metrics.comparison_rows(DUMMY, DummyDamBreak(), {}, {}, tmp_path)
    row, = rows
    assert row["status"] == "missing" and "sidecar" in row["detail"]
    assert info["unused"] == ["gauge_downstream.csv"]


def test_comparison_error_is_a_row(tmp_path, monkeypatch):
    def boom(*a):
        raise ValueError("bad curve")

    fake = types.SimpleNamespace(find_curves=boom, score_case=boom)
    monkeypatch.setattr(metrics, "comparison_module", lambda: fake)
    write_gauge_curve(tmp_path)
    rows, _ = metrics.comparison_rows(DUMMY, DummyDamBreak(), {}, {}, tmp_path)
    assert [r["status"] for r in rows] == ["error"] and "bad curve" in rows[0]["detail"]


def test_missing_data_is_never_a_pass(tmp_path):
    rows, info = metrics.comparison_rows(DUMMY, DummyDamBreak(), {}, {}, tmp_path)
    assert {r["status"] for r in rows} == {"missing"}
    assert all(r["passed"] is None for r in rows)
    assert info["missing"] == ["gauge_downstream.csv"] and info["present"] == []


def test_available_times():
    ds = _dataset({"fluid_layer_thickness": np.ones((2, 10))})
    assert available_times((0.0, 0.5, 1.0, 2.0), ds) == [0.0, 0.5, 1.0]
    assert available_times((), ds) == []


def test_git_state_never_fails(tmp_path, monkeypatch):
    monkeypatch.setattr(provenance, "_git", lambda args, cwd: None)
    assert provenance.git_state(tmp_path) == (None, None)
    monkeypatch.undo()
    monkeypatch.setenv("PATH", str(tmp_path))  # no git executable at all
    assert provenance._git(["rev-parse", "HEAD"], tmp_path) is None
    env = provenance.environment()
    assert env["git_commit"] is None and env["versions"]["numpy"] == np.__version__


def test_canonical_json():
    text = canonical_json({"b": [1, (2, 3)], "a": float("nan"), "c": np.float64(0.5)})
    assert text == '{\n  "a": null,\n  "b": [\n    1,\n    [\n      2,\n      3\n    ]\n  ],\n  "c": 0.5\n}\n'


def test_pore_pressure_rows_give_the_largest_ratios_to_the_overburden():
    import numpy as np
    import xarray as xr

    from graflow.campaign.metrics import pore_pressure_rows

    # overburden p_c + p_e: 100 Pa everywhere it is held; p_e = +40 (excess) at one cell,
    # −250 (suction: p_c = 350) at another, no mixture (0, 0) elsewhere
    pc = np.array([[0.0, 60.0, 350.0, 100.0]])
    pe = np.array([[0.0, 40.0, -250.0, 0.0]])
    ds = xr.Dataset({"basal_particle_pressure": (("time", "x"), pc),
                     "basal_excess_pore_pressure": (("time", "x"), pe)},
                    coords={"time": [0.5], "x": [0.0, 0.1, 0.2, 0.3]})
    rows = {r["metric"]: r for r in pore_pressure_rows("c", "r", ds)}
    assert rows["excess_pore_pressure_ratio"]["value"] == 0.4
    assert rows["suction_ratio"]["value"] == 2.5
    assert "x = 0.2 m" in rows["suction_ratio"]["detail"]
    # the note says which side of 1 the value is on (2.5: the suction more than doubles the
    # load), not a fixed text
    assert "above 1" in rows["suction_ratio"]["detail"]
    weak = xr.Dataset({"basal_particle_pressure": (("time", "x"), np.array([[150.0]])),
                       "basal_excess_pore_pressure": (("time", "x"), np.array([[-50.0]]))},
                      coords={"time": [0.5], "x": [0.0]})
    row = {r["metric"]: r for r in pore_pressure_rows("c", "r", weak)}["suction_ratio"]
    assert row["value"] == 0.5 and "below 1" in row["detail"]
