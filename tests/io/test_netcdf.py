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
from graflow.variables import FILL_VALUE, LEGACY_TIME_UNITS, VARIABLES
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


#: What the checker (6.1) reports about graflow's plain-seconds times, documented in
#: docs/output-format.md ("Time"): on the root group, its §5.1 check that a dimension
#: *named* `time` has a coordinate with standard_name "time" (CF names a time dimension by
#: its coordinate, not by its name; a duration may not carry that standard name) ...
TIME_NAME_ERROR = "Coordinate variable 'time' should have standard_name='time', found: 'None'"
#: ... and on the gauges group, a warning per gauge series: with no reference time it does
#: not recognise the timeSeries discrete sampling geometry
GAUGE_SERIES_WARNING = " is not a timeseries, it is detected as a point"


def _cf_errors(report: dict) -> list[str]:
    """The checker's errors (high priority) but the documented one on the time dimension."""
    return [m for m in _failures(report["high_priorities"]) if m != TIME_NAME_ERROR]


def _check_gauge_group(tmp_path: Path, gauges: xr.Dataset) -> dict:
    # the IOOS checker does not descend into groups: check the group as a root file
    flat = gauges.assign_attrs(Conventions="CF-1.11", history="test")
    report = _cchecker(write_netcdf(tmp_path / "gauges.nc", flat))
    assert report["high_count"] == 0, _failures(report["high_priorities"])
    warnings = _failures(report["medium_priorities"])
    assert all(m.endswith(GAUGE_SERIES_WARNING) for m in warnings), warnings
    return report


def test_cf_checker_reports_no_errors(written):
    path, _, _ = written
    assert _cf_errors(_cchecker(path)) == []


def test_gauge_group_alone_is_cf_compliant(tmp_path, written):
    _check_gauge_group(tmp_path, written[2])


def test_the_checker_reports_exactly_the_documented_time_findings(tmp_path, written):
    # pins the sentence of docs/output-format.md: one error on the root group (the name
    # check), on the gauges group no error and only the timeSeries warnings; a checker
    # that no longer makes them fails here, and the docs need updating
    path, _, gauges = written
    report = _cchecker(path)
    assert report["high_count"] == 1
    assert set(_failures(report["high_priorities"])) == {TIME_NAME_ERROR}
    # one per gauge series (the checker does not count flag variables as data)
    names = {str(n) for n, v in gauges.data_vars.items() if "flag_meanings" not in v.attrs}
    warnings = _failures(_check_gauge_group(tmp_path, gauges)["medium_priorities"])
    assert {m.removesuffix(GAUGE_SERIES_WARNING) for m in warnings} == names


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
    assert _cf_errors(_cchecker(path)) == []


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
    assert _cf_errors(_cchecker(path)) == []


# --- time: elapsed seconds since the release, read as such by plain xarray -------------

#: the attributes graflow gave its times before the plain-seconds encoding (with
#: long_name/comment of that version): what users' older files hold
LEGACY_TIME_ATTRS = {
    "time": {"standard_name": "time", "long_name": "simulated time",
             "units": LEGACY_TIME_UNITS, "axis": "T", "calendar": "standard",
             "units_metadata": "leap_seconds: none",
             "comment": "elapsed simulated time; the reference epoch is nominal"},
    "gauge_time": {"standard_name": "time", "long_name": "gauge sampling time",
                   "units": LEGACY_TIME_UNITS, "axis": "T", "calendar": "standard",
                   "units_metadata": "leap_seconds: none",
                   "comment": "elapsed simulated time; the reference epoch is nominal"},
}


def _legacy(ds: xr.Dataset, name: str) -> xr.Dataset:
    out = ds.copy()  # new variables, so ds keeps its attributes
    out.variables[name].attrs = dict(LEGACY_TIME_ATTRS[name])
    return out


def test_default_xarray_reads_the_times_as_float_seconds(written):
    path, main, gauges = written
    for group, ds, name in ((None, main, "time"), ("gauges", gauges, "gauge_time")):
        with xr.open_dataset(path, group=group) as opened:  # default decoding
            t = opened[name]
            assert t.dtype == np.float64, (name, t.dtype)
            np.testing.assert_array_equal(t.values, ds[name].values)
            assert t.attrs == VARIABLES[name].cf_attrs()
            assert "calendar" not in t.attrs and "axis" not in t.attrs
        # nor as timedeltas where the caller asks xarray to decode them (the default of
        # older xarray releases): "s" is not one of its timedelta units
        with xr.open_dataset(path, group=group, decode_timedelta=True) as opened:
            assert opened[name].dtype == np.float64, name


def test_default_xarray_selects_times_by_seconds(tmp_path):
    main, gauges = to_datasets(synthetic_result(nt=5))  # outputs at 0, 0.25, ..., 1 s
    path = write_netcdf(tmp_path / "run.nc", main, gauges)
    with xr.open_dataset(path) as ds:
        at = ds.sel(time=0.5)
        assert float(at["time"]) == 0.5
        xr.testing.assert_identical(at["grain_layer_thickness"],
                                    main["grain_layer_thickness"].isel(time=2))
        assert float(ds.sel(time=0.6, method="nearest")["time"]) == 0.5
    with xr.open_dataset(path, group="gauges") as g:  # gauges every 0.1 s
        np.testing.assert_array_equal(g.sel(gauge_time=0.5)["grain_layer_thickness"],
                                      gauges["grain_layer_thickness"].isel(gauge_time=5))


def test_the_time_units_are_plain_seconds_on_disk(written):
    path, _, _ = written
    with netCDF4.Dataset(path) as nc:
        for var in (nc["time"], nc.groups["gauges"]["gauge_time"]):
            assert var.units == "s"
            assert not {"calendar", "axis", "standard_name", "units_metadata"} & set(
                var.ncattrs()), var.name


@pytest.mark.parametrize("name", ["time", "gauge_time"])
def test_legacy_times_are_upgraded_and_nothing_else(name):
    main, gauges = to_datasets(synthetic_result())
    ds = main if name == "time" else gauges
    old = _legacy(ds, name)
    new = ncmod.upgrade_times(old)
    xr.testing.assert_identical(new, ds)
    assert old[name].attrs["units"] == LEGACY_TIME_UNITS  # the input is left as it was
    xr.testing.assert_identical(ncmod.upgrade_times(ds), ds)  # today's form: unchanged
    other = ds.copy()
    other.variables[name].attrs = {"units": "s since 2000-01-01"}  # not graflow's: left alone
    assert ncmod.upgrade_times(other)[name].attrs == {"units": "s since 2000-01-01"}


def test_open_run_still_reads_files_with_the_legacy_time_units(tmp_path):
    main, gauges = to_datasets(synthetic_result(nt=5))
    path = write_netcdf(tmp_path / "old.nc", _legacy(main, "time"), _legacy(gauges, "gauge_time"))
    with netCDF4.Dataset(path) as nc:  # the file really is in the old form
        assert nc["time"].units == LEGACY_TIME_UNITS and nc["time"].calendar == "standard"
        assert nc.groups["gauges"]["gauge_time"].units == LEGACY_TIME_UNITS
    main2, gauges2 = open_run(path)
    xr.testing.assert_identical(main2, main)  # float seconds with today's attributes
    xr.testing.assert_identical(gauges2, gauges)
    assert float(main2.sel(time=0.5)["time"]) == 0.5


# one scene per kind of output: single medium (with gauges), two-phase (mixture), and
# axisymmetric; small grids, each has an output at `at` seconds
_FLUID = {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.0}
SCENES = {
    "single_medium": ({
        "domain": {"origin": -1.0, "length": 2.0, "cells": 80, "left": "outflow",
                   "right": "outflow"},
        "fluid": _FLUID,
        "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
            {"kind": "box", "start": -1.0, "end": 0.0, "value": 0.9}]}}},
        "numerics": {"end_time": 0.1, "output_interval": 0.025},
        "gauges": {"interval": 0.01, "stations": [{"name": "downstream", "x": 0.5}]}},
        0.05),
    "two_phase": ({
        "domain": {"length": 0.4, "cells": 80, "left": "wall", "right": "wall"},
        "fluid": _FLUID,
        "grains": {"diameter": 1e-3, "density": 2650.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "mu_i", "mu1": 0.595, "mu2": 0.895}},
        "initial": {"mixture_layer": {
            "thickness": {"shapes": [{"kind": "box", "start": 0.0, "end": 0.1,
                                      "value": 0.06}]},
            "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.1, "output_interval": 0.05}},
        0.05),
    "axisymmetric": ({
        "domain": {"length": 0.3, "cells": 60, "left": "wall", "right": "wall",
                   "geometry": "axisymmetric"},
        "fluid": _FLUID,
        "initial": {"fluid_layer": {"thickness": {"shapes": [
            {"kind": "box", "start": 0.0, "end": 0.054, "value": 0.05}]}}},
        "numerics": {"end_time": 0.1, "output_interval": 0.05}},
        0.05),
}


@pytest.mark.parametrize("kind", list(SCENES))
def test_a_file_opened_with_default_xarray_equals_what_simulate_returns(tmp_path, kind):
    import graflow
    from graflow.schemas import parse_scene
    from graflow.solver import run

    data, at = SCENES[kind]
    scene = parse_scene(data)
    ds = graflow.simulate(scene)
    path = write_netcdf(tmp_path / f"{kind}.nc", ds)
    with xr.open_dataset(path) as opened:  # default arguments
        assert opened["time"].dtype == np.float64
        xr.testing.assert_identical(opened["time"], ds["time"])
        xr.testing.assert_identical(opened.load(), ds)  # the whole dataset, attrs included
        assert float(opened.sel(time=at)["time"]) == at
        xr.testing.assert_identical(opened.sel(time=at), ds.sel(time=at))
    assert _cf_errors(_cchecker(path)) == []
    if "gauges" in data:
        gauges = to_datasets(run(scene))[1]
        assert gauges is not None and gauges["gauge_time"].dtype == np.float64
        _check_gauge_group(tmp_path, gauges)
