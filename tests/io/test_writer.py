"""graflow.io.writer: graflow's own netCDF4 writer gives the file xarray's to_netcdf gives.

The oracle is xarray itself: each dataset is written once by ``write_netcdf`` (the writer)
and once by ``xarray.Dataset.to_netcdf`` with the same encodings, and the two files must
have the same groups, dimensions, attributes (names, types, values; xarray reorders a time
variable's attributes when it appends a group, and NetCDF gives their order no meaning), variables
(names, order, dtypes, dimensions, compression filters, chunking, fill values) and raw
values, bit for bit.
"""

from __future__ import annotations

import subprocess
import sys

import netCDF4
import numpy as np
import pytest
import xarray as xr

from graflow.io import netcdf as ncmod
from graflow.io import to_datasets, write_netcdf, writer
from test_cf import mixture_result, synthetic_result  # same directory


def _xarray_file(path, main, gauges):
    """The oracle: xarray's to_netcdf, with graflow's encodings, as graflow wrote before."""
    for ds, mode, group in ((main, "w", None), (gauges, "a", ncmod.GAUGE_GROUP)):
        if ds is not None:
            ds.to_netcdf(path, mode=mode, format=ncmod.FORMAT, engine=ncmod.ENGINE,
                         group=group, encoding=ncmod._encoding(ds))
    return path


def _attr(value):
    return (type(value).__name__, np.asarray(value).dtype.str, np.asarray(value).tolist())


def _dump(group) -> dict:
    """Everything of a netCDF4 group that a reader can see, raw values included."""
    out = {
        "dims": [(d.name, d.size, d.isunlimited()) for d in group.dimensions.values()],
        "attrs": sorted((k, _attr(group.getncattr(k))) for k in group.ncattrs()),
        "vars": [],
        "groups": {name: _dump(g) for name, g in group.groups.items()},
    }
    for name, v in group.variables.items():
        v.set_auto_maskandscale(False)
        data = v[...]
        raw = (data.astype(object).tolist() if v.dtype is str else
               (data.dtype.str, np.ascontiguousarray(data).tobytes()))
        out["vars"].append({
            "name": name, "dtype": str(v.dtype), "dims": v.dimensions,
            "filters": v.filters(), "chunking": v.chunking(),
            "fill": v.get_fill_value() if v.dtype is not str else None,
            "attrs": sorted((k, _attr(v.getncattr(k))) for k in v.ncattrs()), "data": raw})
    return out


def _datasets():
    yield "two_layer", to_datasets(synthetic_result())
    yield "mixture", to_datasets(mixture_result())
    yield "no_gauges", (to_datasets(synthetic_result(gauges=False))[0], None)
    main, gauges = to_datasets(mixture_result())
    # a user's own variables: float32 (written as float64), int16, text, a scalar coord
    extra = main.assign(
        my_float32=(("x",), np.linspace(0, 1, main.sizes["x"], dtype=np.float32),
                    {"units": "1", "long_name": "a float32 field"}),
        my_int16=(("time",), np.arange(main.sizes["time"], dtype=np.int16)),
        my_label=(("time",), np.array([f"t{i}" for i in range(main.sizes["time"])])),
    ).assign_coords(run_number=((), 7.0))
    extra.attrs["my_list"] = ["a", "b"]
    extra.attrs["my_numbers"] = np.array([1.5, 2.5])
    yield "user_variables", (extra, gauges)


@pytest.mark.parametrize("name,pair", list(_datasets()), ids=[n for n, _ in _datasets()])
def test_the_writer_gives_the_file_xarray_gives(tmp_path, name, pair):
    main, gauges = pair
    assert writer.writable(main, ncmod._encoding(main))  # the writer, not the fallback
    ours = write_netcdf(tmp_path / "ours.nc", main, gauges)
    theirs = _xarray_file(tmp_path / "theirs.nc", main, gauges)
    with netCDF4.Dataset(ours) as a, netCDF4.Dataset(theirs) as b:
        da, db = _dump(a), _dump(b)
    _assert_same(da, db)
    assert bool(da["groups"]) == (gauges is not None)  # the gauge group, when given


def _assert_same(da, db, where="/"):
    assert da["dims"] == db["dims"], where
    assert da["attrs"] == db["attrs"], where
    assert [v["name"] for v in da["vars"]] == [v["name"] for v in db["vars"]], where
    for va, vb in zip(da["vars"], db["vars"]):
        for key in va:
            assert va[key] == vb[key], (where, va["name"], key)
    assert list(da["groups"]) == list(db["groups"]), where
    for name in da["groups"]:
        _assert_same(da["groups"][name], db["groups"][name], where + name)


def test_fill_values_replace_nan_and_read_back_as_nan(tmp_path):
    main, gauges = to_datasets(mixture_result())
    names = [n for n in main.data_vars if "_FillValue" in ncmod._encoding(main)[n]
             and ncmod._encoding(main)[n]["_FillValue"] is not None]
    assert names and any(bool(main[n].isnull().any()) for n in names)
    path = write_netcdf(tmp_path / "f.nc", main, gauges)
    back, _ = ncmod.open_run(path)
    for n in names:
        np.testing.assert_array_equal(np.isnan(back[n].values), np.isnan(main[n].values))


@pytest.mark.parametrize("change", ["datetime", "bool", "encoding", "chunked"])
def test_other_datasets_go_to_xarray(tmp_path, change):
    main, gauges = to_datasets(synthetic_result())
    if change == "datetime":
        main = main.assign(stamp=(("time",), np.array(
            ["2026-01-01"] * main.sizes["time"], dtype="datetime64[ns]")))
    elif change == "bool":
        main = main.assign(wet=(("x",), np.ones(main.sizes["x"], dtype=bool)))
    elif change == "encoding":
        main["time"].encoding["chunksizes"] = (1,)
    else:  # dask is one of graflow's dependencies (dask.distributed)
        main = main.chunk({"time": 1})
    assert not writer.writable(main, ncmod._encoding(main))
    back, _ = ncmod.open_run(write_netcdf(tmp_path / "o.nc", main, gauges))
    assert set(back.variables) == set(main.variables)


def test_a_run_imports_no_dask_array_nor_distributed(tmp_path):
    """The reason for the writer: a written run costs no import of dask.array or
    dask.distributed (0.7-0.8 s, docs/contributing.md)."""
    code = ("import sys\n"
            "from graflow.io import to_datasets, write_netcdf\n"
            "sys.path.insert(0, sys.argv[2])\n"
            "from test_cf import mixture_result\n"
            "main, gauges = to_datasets(mixture_result())\n"
            "write_netcdf(sys.argv[1], main, gauges)\n"
            "print(sorted(m for m in ('dask.array', 'distributed') if m in sys.modules))\n")
    from pathlib import Path
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "r.nc"),
                          str(Path(__file__).parent)], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
    xr.open_dataset(tmp_path / "r.nc").close()
