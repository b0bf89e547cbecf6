"""graflow.io.netcdf: atomic NetCDF-4 writing, reading back, CF compliance."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from graflow.io import gauge_dataset, open_run, to_dataset, to_datasets, write_netcdf
from graflow.io import netcdf as ncmod
from graflow.variables import FILL_VALUE, VARIABLES
from test_cf import (  # same directory (pytest's rootdir-relative import)
    FRACTIONS,
    H_MIN,
    MIXTURE_DIAGNOSTICS,
    mixture_result,
    synthetic_result,
)

CCHECKER = Path(sys.executable).with_name("cchecker.py")


@pytest.fixture(params=["two_layer", "mixture"])
def written(tmp_path, request):
    r = mixture_result() if request.param == "mixture" else synthetic_result()
    main, gauges = to_datasets(r)
    path = write_netcdf(tmp_path / "run.nc", main, gauges)
    return path, main, gauges


def test_round_trip_is_identical(written):
    path, main, gauges = written
    main2, gauges2 = open_run(path)
    xr.testing.assert_identical(main2, main)
    xr.testing.assert_identical(gauges2, gauges)
    assert main2.attrs == main.attrs and gauges2.attrs == gauges.attrs


def test_round_trip_without_gauges_and_failed(tmp_path):
    r = synthetic_result(layers=("fluid_layer",), gauges=False, failed=True)
    main = to_dataset(r)
    write_netcdf(tmp_path / "f.nc", main, gauge_dataset(r))
    main2, gauges2 = open_run(tmp_path / "f.nc")
    assert gauges2 is None
    xr.testing.assert_identical(main2, main)
    assert main2.attrs["graflow_failure"] == r.failure.message


def test_open_run_closes_the_file(written):
    path, _, _ = written
    main, gauges = open_run(path)
    path.unlink()  # would fail on some platforms if still open; data must be in memory
    assert float(main["grain_layer_thickness"].sum()) > 0
    assert float(gauges["grain_layer_thickness"].sum()) > 0


def _walk(nc):
    yield nc
    for g in nc.groups.values():
        yield from _walk(g)


def test_every_variable_has_the_table_attrs_and_encoding(written):
    path, _, _ = written
    seen = set()
    with netCDF4.Dataset(path) as nc:
        assert set(nc.groups) == {"gauges"}
        assert nc.groups["gauges"].featureType == "timeSeries"
        assert nc.data_model == "NETCDF4"
        for grp in _walk(nc):
            for name, var in grp.variables.items():
                spec = VARIABLES[name]
                seen.add(name)
                assert var.long_name == spec.long_name, name
                if spec.units:
                    assert var.units == spec.units, name
                else:
                    assert "units" not in var.ncattrs(), name
                if spec.standard_name:
                    assert var.standard_name == spec.standard_name
                else:
                    assert "standard_name" not in var.ncattrs(), name
                if spec.missing_where_thin:  # the fractions of absent layers
                    assert var._FillValue == FILL_VALUE, name
                else:
                    assert "_FillValue" not in var.ncattrs(), name
                if spec.dtype == "str":
                    assert var.dtype == str, name
                else:
                    assert var.dtype == np.dtype(spec.dtype), name
                is_coord = name in grp.dimensions or name.startswith("station_")
                if not is_coord:
                    assert var.filters()["zlib"] and var.filters()["complevel"] == 4, name
        gvar = nc.groups["gauges"]["grain_layer_thickness"]
        assert set(gvar.coordinates.split()) == {"station_name", "station_x"}
    if "flow_regime" in seen:  # the mixture run + gauges: every row of the table
        assert seen == set(VARIABLES)
    else:  # grain and fluid layers + gauges: every row but the mixture ones
        mixture = {n for n in VARIABLES if n.startswith("mixture_layer")}
        assert seen == set(VARIABLES) - mixture - set(MIXTURE_DIAGNOSTICS)


def _cchecker(path: Path) -> dict:
    assert CCHECKER.is_file(), f"compliance-checker is required for the tests ({CCHECKER})"
    report = path.with_suffix(".cf.json")
    subprocess.run([sys.executable, str(CCHECKER), "--test", "cf:1.11", "-f", "json",
                    "-o", str(report), str(path)], check=False, capture_output=True)
    return json.loads(report.read_text())["cf:1.11"]


def _failures(section: list[dict]) -> list[str]:
    return [m for r in section if r["value"][0] < r["value"][1] for m in r["msgs"]]


def test_cf_checker_reports_no_errors(written):
    path, _, _ = written
    report = _cchecker(path)
    assert report["high_count"] == 0, _failures(report["high_priorities"])


def test_gauge_group_alone_is_cf_compliant(tmp_path, written):
    # the IOOS checker does not descend into groups: check the group as a root file
    _, _, gauges = written
    flat = gauges.assign_attrs(Conventions="CF-1.11", history="test")
    path = write_netcdf(tmp_path / "gauges.nc", flat)
    report = _cchecker(path)
    assert report["high_count"] == 0, _failures(report["high_priorities"])
    assert report["medium_count"] == 0, _failures(report["medium_priorities"])


def test_failed_write_leaves_nothing_behind(tmp_path, monkeypatch):
    r = synthetic_result()
    main, gauges = to_datasets(r)
    real = ncmod._to_netcdf

    def fail_on_group(ds, path, mode, group):
        real(ds, path, mode, group)
        if group is not None:
            raise RuntimeError("disk full (simulated)")

    monkeypatch.setattr(ncmod, "_to_netcdf", fail_on_group)
    with pytest.raises(RuntimeError, match="disk full"):
        write_netcdf(tmp_path / "run.nc", main, gauges)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    target = tmp_path / "run.nc"
    target.write_bytes(b"old")
    monkeypatch.setattr(ncmod, "_to_netcdf", lambda *a: (_ for _ in ()).throw(KeyError("x")))
    with pytest.raises(KeyError):
        write_netcdf(target, to_dataset(synthetic_result(gauges=False)))
    assert list(tmp_path.iterdir()) == [target] and target.read_bytes() == b"old"


def test_missing_parent_directory_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_netcdf(tmp_path / "nope" / "run.nc", to_dataset(synthetic_result()))


def test_open_run_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        open_run(tmp_path / "missing.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(OSError, match="cannot read"):
        open_run(junk)


def test_a_new_flag_row_is_written_without_code_changes(tmp_path, monkeypatch):
    # the mixture issue adds rows only, e.g. an int8 flow-regime flag
    from graflow.variables import VariableSpec
    spec = VariableSpec("flow_regime", "", "flow regime flag", ("time", "x"), dtype="int8",
                        attrs=(("flag_values", np.array([0, 1, 2], dtype="int8")),
                               ("flag_meanings", "no_flow pure_layer mixture")))
    monkeypatch.setitem(VARIABLES, spec.name, spec)
    r = synthetic_result(gauges=False)
    r.fields["flow_regime"] = np.ones(r.fields["grain_layer_thickness"].shape, dtype=int)
    main = to_dataset(r)
    assert main["flow_regime"].dtype == np.int8
    path = write_netcdf(tmp_path / "flag.nc", main)
    main2, _ = open_run(path)
    xr.testing.assert_identical(main2, main)
    assert main2["flow_regime"].dtype == np.int8
    assert _cchecker(path)["high_count"] == 0


def test_mixture_flags_survive_the_round_trip(tmp_path):
    main, gauges = to_datasets(mixture_result())
    path = write_netcdf(tmp_path / "mixture.nc", main, gauges)
    main2, gauges2 = open_run(path)
    for ds in (main2, gauges2):
        regime = ds["flow_regime"]
        assert regime.dtype == np.int8 and "units" not in regime.attrs
        assert regime.attrs["flag_values"].dtype == np.int8
        np.testing.assert_array_equal(regime.attrs["flag_values"], np.arange(6, dtype=np.int8))
        assert regime.attrs["flag_meanings"].split() == [
            "empty", "pure_grains", "pure_fluid", "saturated_mixture", "under_saturated",
            "over_saturated"]
    np.testing.assert_array_equal(main2["flow_regime"], main["flow_regime"])
    with netCDF4.Dataset(path) as nc:
        var = nc["flow_regime"]
        assert var.dtype == np.int8 and var.flag_values.dtype == np.int8
        assert "units" not in var.ncattrs()


def test_written_file_has_the_usual_permissions(written):
    path, _, _ = written
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_fractions_of_absent_layers_are_the_fill_value_on_disk(written):
    path, main, gauges = written
    with netCDF4.Dataset(path) as nc:
        for grp, ds in ((nc, main), (nc.groups["gauges"], gauges)):
            for name, thickness in FRACTIONS.items():
                if name not in grp.variables:
                    continue
                var = grp.variables[name]
                var.set_auto_mask(False)
                raw = var[:]
                absent = ds[thickness].values <= H_MIN
                assert absent.any(), name
                assert (raw[absent] == FILL_VALUE).all(), name
                assert (raw[~absent] != FILL_VALUE).all() and (raw[~absent] <= 1.0).all(), name
    main2, gauges2 = open_run(path)  # and NaN again when read
    for name in FRACTIONS:
        if name in main:
            np.testing.assert_array_equal(np.isnan(main2[name]), np.isnan(main[name]))


def test_a_solver_run_writes_no_fraction_for_films(tmp_path):
    # a saturated column collapse: its spreading front leaves mixture films thinner than
    # h_min, whose fraction used to be written (the issue saw 0.90 there)
    import graflow
    from graflow.schemas import parse_scene

    scene = parse_scene({
        "domain": {"length": 0.4, "cells": 80, "left": "wall", "right": "wall"},
        "fluid": {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.0},
        "grains": {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
        "initial": {"mixture_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.1,
                                      "value": 0.06}]},
            "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.2, "output_interval": 0.1, "h_min": 1e-3}})
    ds = graflow.simulate(scene)
    h_min = scene.numerics.h_min
    hm = ds["mixture_layer_thickness"].values
    phi = ds["mixture_layer_solid_volume_fraction"].values
    assert ((hm > 0) & (hm <= h_min)).any()  # there are films
    assert np.isnan(phi[hm <= h_min]).all() and np.isfinite(phi[hm > h_min]).all()
    # the phase volumes, films included, still sum to what the run holds
    # (a dense column dilates: grains also leave the mixture for a pure-grain layer)
    grains = (ds["mixture_layer_grain_equivalent_thickness"]
              + 0.6 * ds["grain_layer_thickness"]).sum("x").values
    assert np.abs(grains / grains[0] - 1).max() < 1e-12  # walls: conserved to round-off
    path = write_netcdf(tmp_path / "run.nc", ds)
    report = _cchecker(path)
    assert report["high_count"] == 0, _failures(report["high_priorities"])


# --- the working file of graflow run (graflow.io.netcdf.RunFile) ---------------------------

def test_temporary_files_name_their_process_and_stale_ones_are_removed(tmp_path):
    seen = []
    with ncmod.atomic_path(tmp_path / "run.nc") as tmp:
        seen.append(tmp.name)
        assert tmp in ncmod.LIVE_TEMPS
        assert ncmod.remove_stale_temps(tmp_path / "run.nc") == []  # ours: kept
    assert seen[0].startswith(f".run.nc.{os.getpid()}.") and seen[0].endswith(".tmp.nc")
    assert ncmod.LIVE_TEMPS == set()
    stale = tmp_path / ".run.nc.999999999.x.tmp.nc"
    stale.write_bytes(b"")
    other = tmp_path / ".other.nc.999999999.x.tmp.nc"
    other.write_bytes(b"")
    assert ncmod.remove_stale_temps(tmp_path / "run.nc") == [stale]
    assert other.exists()


def _working_file(tmp_path, records=3):
    from graflow import solver
    from graflow.controller import RunHooks, RunInterrupted
    from graflow.schemas import parse_scene

    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 1000, "left": "wall", "right": "wall"},
        "fluid": {"density": 1000.0},
        "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
            {"kind": "box", "start": 0.0, "end": 0.5, "value": 0.1}]}}},
        "numerics": {"end_time": 0.25, "output_interval": 0.05},
        "gauges": {"interval": 0.0125, "stations": [{"name": "g", "x": 0.5}]}})
    path = tmp_path / "run.nc"
    sink = ncmod.RunOutput(path, 6)
    checkpoints = []

    def checkpoint(rec):
        sink.checkpoint(rec)
        checkpoints.append(rec.time)

    try:
        # progress_interval ~0: chunks of few steps, which end between output times
        solver.run(scene, None, 1e-9, hooks=RunHooks(on_output=sink.record, on_checkpoint=checkpoint,
                                         checkpoint_interval=0.0,
                                         should_stop=lambda: sink.records >= records and (
                                             checkpoints[-1] > sink.last_time)))
    except RunInterrupted:
        pass
    sink.close("interrupted")
    return path, scene, checkpoints


def test_working_file_format_status_and_resume_state(tmp_path):
    path, scene, checkpoints = _working_file(tmp_path)
    with netCDF4.Dataset(path) as nc:
        assert nc.data_model == "NETCDF3_64BIT_OFFSET"
        assert nc.dimensions["time"].isunlimited() and len(nc.dimensions["time"]) == 3
        assert nc.graflow_run_status == "interrupted" and nc.graflow_output_times == 6
        assert nc["fluid_layer_fluid_volume_fraction"]._FillValue == FILL_VALUE
    info = ncmod.inspect_run(path)
    assert (info.status, info.times, info.planned_times, info.incomplete) == (
        "interrupted", 3, 6, True)
    assert "status interrupted, 3 of 6 output times" in info.summary()
    run_file = ncmod.RunFile.reopen(path)
    try:
        assert ncmod.inspect_run(path).status == "running"
        state = run_file.resume_state()
        with pytest.raises(ValueError, match="status"):
            run_file.set_status("done")
    finally:
        run_file.close("interrupted")
    np.testing.assert_array_equal(state.times, [0.0, 0.05, 0.1])
    assert len(state.states) == 3 and state.states[0].shape == (2, 1004)
    # the checkpoint taken after the last output time is where a resume starts
    assert state.time == checkpoints[-1] > 0.1
    assert state.steps > 0 and 9 <= state.gauge_count <= 21


def test_inspect_run_of_final_and_foreign_files(tmp_path, written):
    path, _, _ = written
    info = ncmod.inspect_run(path)
    assert info.status == "completed" and not info.incomplete  # from graflow_status
    plain = tmp_path / "plain.nc"
    xr.Dataset({"a": ("t", [1.0])}).to_netcdf(plain)
    assert ncmod.inspect_run(plain) is None
    junk = tmp_path / "junk.nc"
    junk.write_text("no")
    with pytest.raises(OSError, match="cannot read"):
        ncmod.inspect_run(junk)
