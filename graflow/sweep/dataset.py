"""The members of a sweep gathered into one labelled dataset, and its NetCDF file.

Member dimensions: one per axis for a grid design (the axis values as its coordinate), or
``member`` for zip and sampled designs (the axis values as coordinates along it). Every
output variable of the members gets those dimensions in front of its own; variables equal
in every member (the bed, x of a common grid) are kept once. Times are aligned on the
sweep's output times: a member without a time (it blew up earlier, it ends sooner) has
missing values there. Members on different grids (an axis over the domain) share a ``cell``
dimension instead of ``x``, with ``x`` per member. The gauges follow the same rules in the
NetCDF-4 group ``gauges``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import xarray as xr

from graflow._version import __version__
from graflow.sweep.variables import INT_FILL, MEMBER_STATUSES, SWEEP_VARIABLES, metric_spec
from graflow.variables import FILL_VALUE, VariableSpec

__all__ = ["gather", "write_sweep"]

CONVENTIONS = "CF-1.11"


def _time_index(times: np.ndarray, target: np.ndarray) -> np.ndarray:
    """For each target time, the index of the same time in ``times`` (-1: none)."""
    out = np.full(target.shape, -1, dtype=np.int64)
    if times.size == 0:
        return out
    pos = np.clip(np.searchsorted(times, target), 0, times.size - 1)
    for cand in (pos, np.clip(pos - 1, 0, times.size - 1)):
        close = np.abs(times[cand] - target) <= 1e-9 * np.maximum(1.0, np.abs(target))
        out = np.where((out < 0) & close, cand, out)
    return out


def _fill(dtype: np.dtype):
    if np.issubdtype(dtype, np.floating):
        return np.nan
    if np.issubdtype(dtype, np.integer):
        return INT_FILL
    return ""


def _equal(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape:
        return False
    if np.issubdtype(a.dtype, np.floating):
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def _stack(dsets: Sequence[xr.Dataset | None], time_dim: str, target: np.ndarray,
           space_dim: str) -> tuple[dict[str, tuple[tuple[str, ...], np.ndarray, dict, bool]],
                                    list[str]]:
    """Each variable of the members stacked along a leading member axis.

    Returns ``name -> (dims, values, attrs, varies)`` (``varies`` False: equal in every
    member, ``values`` without the member axis) and the names that are coordinates."""
    present = [d for d in dsets if d is not None]
    names: list[str] = []
    coords: list[str] = []
    for d in present:
        for name in d.variables:
            if name not in names:
                names.append(str(name))
            if name in d.coords and name not in coords:
                coords.append(str(name))
    space = max((d.sizes.get(space_dim, 0) for d in present), default=0)
    index = [None if d is None or time_dim not in d.variables else
             _time_index(np.asarray(d[time_dim].values, float), target) for d in dsets]
    out = {}
    for name in names:
        if name == time_dim:
            template = next(d[name] for d in present if name in d.variables)
            out[name] = ((time_dim,), target.copy(), dict(template.attrs), False)
            continue
        template = next(d[name] for d in present if name in d.variables)
        dims = template.dims
        dtype = template.dtype if template.dtype.kind != "U" else np.dtype(object)
        shape = tuple(len(target) if dim == time_dim else space if dim == space_dim
                      else template.sizes[dim] for dim in dims)
        stacked = np.full((len(dsets), *shape), _fill(dtype), dtype=dtype)
        arrays = []
        for i, d in enumerate(dsets):
            if d is None or name not in d.variables:
                arrays.append(None)
                continue
            values = np.asarray(d[name].values)
            if values.dtype.kind == "U":
                values = values.astype(object)
            if time_dim in dims:
                axis = dims.index(time_dim)
                k = index[i]
                taken = np.take(values, np.clip(k, 0, max(values.shape[axis] - 1, 0)),
                                axis=axis) if values.shape[axis] else np.full(
                                    tuple(len(k) if a == axis else n
                                          for a, n in enumerate(values.shape)),
                                    _fill(dtype), dtype=dtype)
                missing = np.expand_dims(k < 0, tuple(a for a in range(values.ndim)
                                                      if a != axis))
                values = np.where(missing, _fill(dtype), taken).astype(dtype)
            region = tuple(slice(0, n) for n in values.shape)
            stacked[(i, *region)] = values
            arrays.append(stacked[i])
        varies = not (all(a is not None for a in arrays)
                      and all(_equal(arrays[0], a) for a in arrays[1:]))
        out[name] = (tuple(dims), stacked if varies else stacked[0], dict(template.attrs),
                     varies)
    return out, coords


def _member_frame(stacked, coords, member_dims, member_shape, space_dim, new_space):
    """xarray variables of ``stacked`` with the member axis reshaped to ``member_dims``;
    ``space_dim`` renamed ``new_space`` where the members' grids differ."""
    rename = stacked.get(space_dim, (None, None, None, False))[3]
    data_vars, coord_vars = {}, {}
    for name, (dims, values, attrs, varies) in stacked.items():
        dims = tuple(new_space if (rename and d == space_dim) else d for d in dims)
        if varies:
            values = values.reshape(*member_shape, *values.shape[1:])
            dims = (*member_dims, *dims)
        var = xr.Variable(dims, values, attrs=attrs)
        (coord_vars if name in coords else data_vars)[name] = var
    return data_vars, coord_vars


def _axis_coord(info, values, dims) -> xr.Variable:
    values = [int(v) if isinstance(v, bool) else v for v in values]
    numeric = all(isinstance(v, (int, float)) for v in values)
    array = np.asarray(values, dtype=float if any(isinstance(v, float) for v in values)
                       else None) if numeric else np.asarray([str(v) for v in values],
                                                             dtype=object)
    attrs = {"long_name": info.long_name.split(";")[0][:200]}
    if numeric:
        attrs["units"] = info.units or "1"
    attrs["comment"] = f"scene field {info.path} of every member"
    return xr.Variable(dims, array, attrs=attrs)


def _spec_var(spec: VariableSpec, dims, values) -> xr.Variable:
    dtype = object if spec.dtype == "str" else spec.dtype
    return xr.Variable(dims, np.asarray(values, dtype=dtype), attrs=spec.cf_attrs())


def gather(plan, records: Sequence, provenance: dict | None = None,
           metrics: Sequence[float] | None = None, metric_units: str = "m"
           ) -> tuple[xr.Dataset, xr.Dataset | None]:
    """``(main, gauges or None)``: the sweep's labelled datasets from the members'
    records (in the plan's member order)."""
    from graflow.io import gauge_dataset, to_dataset

    grid = plan.design == "grid"
    member_dims = tuple(a.name for a in plan.axes) if grid else ("member",)
    member_shape = plan.shape
    mains, gauges = [], []
    for record in records:
        result = record.result
        mains.append(None if result is None else to_dataset(result))
        gauges.append(None if result is None else gauge_dataset(result))

    stacked, coords = _stack(mains, "time", np.asarray(plan.output_times, float), "x")
    data_vars, coord_vars = _member_frame(stacked, coords, member_dims, member_shape,
                                          "x", "cell")
    if grid:
        for a in plan.axes:
            coord_vars[a.name] = _axis_coord(a, a.values, (a.name,))
    else:
        n = len(plan.members)
        coord_vars["member"] = _spec_var(SWEEP_VARIABLES["member"], ("member",),
                                         np.arange(n, dtype="int32"))
        for a in plan.axes:
            coord_vars[a.name] = _axis_coord(a, a.values, ("member",))

    def per_member(values, dtype=None):
        return np.asarray(values, dtype=dtype).reshape(member_shape)

    status = [MEMBER_STATUSES.index(r.status) for r in records]
    steps = [int(r.result.steps) if r.result is not None else 0 for r in records]
    member_values = {
        "member_status": per_member(status, "int8"),
        "member_wall_time": per_member([float(r.wall_time) for r in records], float),
        "member_steps": per_member(steps, "int64"),
        "member_scene": per_member([m.scene.to_json() for m in plan.members], object),
        "member_diagnostic": per_member([r.diagnostic for r in records], object),
        "member_key": per_member([r.key for r in records], object),
    }
    for name, values in member_values.items():
        data_vars[name] = _spec_var(SWEEP_VARIABLES[name], member_dims, values)
    if metrics is not None:
        m = plan.spec.metric
        spec = metric_spec(m.kind, m.statistic, plan.metric_curve.name, metric_units)
        data_vars[spec.name] = _spec_var(spec, member_dims, per_member(metrics, float))

    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    first = next((d for d in mains if d is not None), None)
    attrs = {
        "Conventions": CONVENTIONS,
        "title": str(plan.spec.title),
        "source": f"graflow {__version__}",
        "history": f"{stamp} graflow sweep",
        "references": first.attrs.get("references", "") if first is not None else "",
        "graflow_version": __version__,
        "graflow_sweep_design": plan.design,
        "graflow_sweep_base": plan.base_label,
        "graflow_sweep_axes": ", ".join(f"{a.name} = {a.path}" for a in plan.axes),
        "graflow_sweep_spec": plan.spec.model_dump_json(),
        "graflow_sweep_members": len(plan.members),
        "graflow_sweep_completed": sum(r.status == "completed" for r in records),
    }
    if provenance is not None:
        attrs["graflow_provenance"] = json.dumps(provenance, sort_keys=True)
    main = xr.Dataset(data_vars, coords=coord_vars, attrs=attrs)

    gauge_ds = None
    if any(g is not None for g in gauges):
        present = [np.asarray(g["gauge_time"].values, float) for g in gauges if g is not None]
        target = np.unique(np.concatenate(present)) if present else np.zeros(0)
        gstacked, gcoords = _stack(gauges, "gauge_time", target, "station")
        gvars, gcoord_vars = _member_frame(gstacked, gcoords, member_dims, member_shape,
                                           "station", "station")
        for name in (a.name for a in plan.axes):
            gcoord_vars[name] = coord_vars[name]
        if not grid:
            gcoord_vars["member"] = coord_vars["member"]
        gauge_ds = xr.Dataset(gvars, coords=gcoord_vars,
                              attrs={"featureType": "timeSeries",
                                     "title": f"{plan.spec.title}: gauges"})
    return main, gauge_ds


def _encoding(ds: xr.Dataset) -> dict[str, dict]:
    enc: dict[str, dict] = {}
    for name, var in ds.variables.items():
        e: dict[str, object] = {}
        if np.issubdtype(var.dtype, np.floating):
            e["dtype"] = "float64"
            e["_FillValue"] = FILL_VALUE if name in ds.data_vars else None
        elif np.issubdtype(var.dtype, np.integer):
            e["dtype"] = var.dtype
            e["_FillValue"] = (INT_FILL if name in ds.data_vars and "flag_values" in var.attrs
                               and INT_FILL not in np.asarray(var.attrs["flag_values"])
                               and name != "member_status" else None)
        else:
            e["_FillValue"] = None
        if name in ds.data_vars and var.dtype != object:
            e |= {"zlib": True, "complevel": 4, "shuffle": True}
        enc[str(name)] = e
    return enc


def write_sweep(path: str | Path, main: xr.Dataset, gauges: xr.Dataset | None = None) -> Path:
    """Write the sweep's datasets to ``path`` atomically (gauges: the group ``gauges``)."""
    from graflow.io.netcdf import ENGINE, FORMAT, GAUGE_GROUP, atomic_path

    target = Path(path)
    with atomic_path(target) as tmp:
        main.to_netcdf(tmp, mode="w", format=FORMAT, engine=ENGINE, encoding=_encoding(main))
        if gauges is not None:
            gauges.to_netcdf(tmp, mode="a", format=FORMAT, engine=ENGINE, group=GAUGE_GROUP,
                             encoding=_encoding(gauges))
    return target
