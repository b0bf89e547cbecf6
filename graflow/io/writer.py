"""A whole dataset written with netCDF4 directly, as ``xarray.Dataset.to_netcdf`` writes it.

``to_netcdf`` imports dask.array and dask.distributed on every call, installed as both
are here: it asks dask which scheduler is active (``xarray.backends.locks``) and its string
encoder builds variables that look for dask arrays. That was 0.7–0.8 s of each ``graflow
run`` (docs/contributing.md, "Compile time"), a quarter of a warm one. graflow's datasets
need none of it: numbers and text in memory, graflow's own encodings
(:func:`graflow.io.netcdf._encoding`). :func:`write_group` writes such a dataset into an
open netCDF4 group in the steps and with the arguments xarray's netCDF4 store uses, so that
the file is the one ``to_netcdf`` would write (``tests/io/test_writer.py`` compares the
two, header and values, byte for byte of each array):

1. the CF ``coordinates`` attribute of each variable, from its encoding or else the
   non-index coordinates whose dimensions it spans (:func:`coordinates_attributes`, the
   rule of ``xarray.conventions``);
2. the global attributes, then the dimensions in the order the variables first use them;
3. each variable in the dataset's order, created with xarray's defaults and the given
   encoding (dtype, compression, ``_FillValue``: NaN is written as the fill value), text as
   variable-length strings.

:func:`writable` says whether a dataset is one of those; ``write_netcdf`` hands any other
(dates, booleans, objects, chunked arrays, encodings from a file) to xarray.
"""

from __future__ import annotations

import numbers

import netCDF4
import numpy as np

#: encoding keys the writer honours (graflow.io.netcdf._encoding sets no others)
_ENCODING_KEYS = frozenset({"dtype", "_FillValue", "zlib", "complevel", "shuffle"})
#: encodings that make a coordinate not a coordinate on disk (xarray.conventions)
_CF_RELATED = ("bounds", "grid_mapping", "climatology", "geometry", "node_coordinates",
               "node_count", "part_node_count", "interior_ring", "cell_measures",
               "formula_terms")


def _attribute_ok(value) -> bool:
    if isinstance(value, (str, bytes, numbers.Number)) and not isinstance(value, bool):
        return True
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "fiu" and value.ndim <= 1
    if isinstance(value, (list, tuple)):
        return all(isinstance(v, str) for v in value) or all(
            isinstance(v, numbers.Number) and not isinstance(v, bool) for v in value)
    return False


def writable(ds, encoding: dict[str, dict[str, object]]) -> bool:
    """Whether :func:`write_group` writes ``ds`` with ``encoding`` as xarray would."""
    if ds.encoding.get("unlimited_dims"):
        return False
    if not all(_attribute_ok(v) for v in ds.attrs.values()) or "coordinates" in ds.attrs:
        return False
    for name, var in ds.variables.items():
        if not isinstance(name, str) or "/" in name or " " in name:
            return False
        if var.dtype.kind not in "fiuU" or var.chunks is not None:
            return False
        if set(encoding.get(name, {})) - _ENCODING_KEYS:
            return False
        if set(var.encoding) - {"coordinates"}:  # encodings read from a file, etc.
            return False
        if "_FillValue" in var.attrs or "coordinates" in var.attrs:
            return False
        if not all(_attribute_ok(v) for v in var.attrs.values()):
            return False
    return True


def coordinates_attributes(ds) -> tuple[dict[str, str], str | None]:
    """The ``coordinates`` attribute of each variable that gets one and the global one
    (or None), as ``xarray.conventions._encode_coordinates`` computes them."""
    non_dim = [str(c) for c in ds.coords if c not in ds.dims]
    per_var: dict[str, str] = {}
    written: set[str] = set()
    for name, var in ds.variables.items():
        given = var.encoding.get("coordinates")
        if given is None and "coordinates" in var.encoding:
            continue  # set to None: none written
        if not given:
            spans = sorted(c for c in non_dim if name not in non_dim and name not in var.dims
                           and set(ds.variables[c].dims) <= set(var.dims))
            given = " ".join(spans)
        if given:
            per_var[name] = given
            written.update(given.split())
    unattached = sorted(set(non_dim) - written)
    return per_var, (" ".join(unattached) if unattached else None)


def _global_attribute(nc, key: str, value) -> None:
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, str) for v in value):
        nc.setncattr_string(key, value)
    else:
        nc.setncattr(key, value)


def write_group(nc: netCDF4.Dataset, ds, encoding: dict[str, dict[str, object]]) -> None:
    """Write ``ds`` (see :func:`writable`) into the open group ``nc``."""
    coords, global_coords = coordinates_attributes(ds)
    for key, value in ds.attrs.items():
        _global_attribute(nc, key, value)
    if global_coords:
        nc.setncattr("coordinates", global_coords)
    for var in ds.variables.values():
        for dim in var.dims:
            if dim not in nc.dimensions:
                nc.createDimension(dim, ds.sizes[dim])
    for name, var in ds.variables.items():
        enc = encoding.get(name, {})
        values = var.values
        fill = enc.get("_FillValue")
        if values.dtype.kind == "U":
            datatype: object = str
            values = values.astype(object)
        else:
            datatype = np.dtype(enc.get("dtype", values.dtype))
            values = values.astype(datatype, copy=False)
            if fill is not None:
                fill = datatype.type(fill)
                values = np.where(np.isnan(values), fill, values)
        v = nc.createVariable(name, datatype, var.dims, zlib=bool(enc.get("zlib", False)),
                              complevel=int(enc.get("complevel", 4)),
                              shuffle=bool(enc.get("shuffle", True)), fletcher32=False,
                              contiguous=False, chunksizes=None, endian="native",
                              least_significant_digit=None, fill_value=fill)
        attrs = dict(var.attrs)
        if name in coords:
            attrs["coordinates"] = coords[name]
        v.setncatts(attrs)
        v.set_auto_maskandscale(False)
        v[...] = values
