"""Scores of a run against measured curves: small JSON-serialisable dicts with units.

Each has ``"status": "ok"``, or ``"missing"`` with a ``"reason"`` (a time, station, variable
or run the data lack): never a pass, never a 0.  Errors are model minus measurement.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import xarray as xr

from graflow.comparison.curves import Curve
from graflow.variables import LAYERS

TIME_TOLERANCE = 1e-6  # s: an output time within this of a profile's time is "at" it
STATION_TOLERANCE = 1e-6  # m: a numeric station matches station_x within this


def missing(reason: str, **extra) -> dict:
    """The result of a score that cannot be computed."""
    return {"status": "missing", "reason": reason, **extra}


def _stack(ds: xr.Dataset, upto: str | None = None) -> tuple[list[str], xr.DataArray | None]:
    """Sum of the present layer thicknesses (from the bed up to layer ``upto``)."""
    names, total = [], None
    for layer in LAYERS:
        if layer.thickness in ds:
            names.append(layer.thickness)
            h = ds[layer.thickness].astype(float)
            total = h if total is None else total + h
        if layer.name == upto:
            break
    return names, total


def _compare(mx: np.ndarray, my: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> dict | None:
    """Model (mx, my) interpolated onto the curve's abscissae inside the overlap."""
    ok = np.isfinite(mx) & np.isfinite(my)
    mx, my = np.asarray(mx, float)[ok], np.asarray(my, float)[ok]
    if mx.size < 2:
        return None
    order = np.argsort(mx, kind="stable")
    mx, my = mx[order], my[order]
    inside = (cx >= mx[0]) & (cx <= mx[-1])
    if not inside.any():
        return None
    lo, hi, span = max(cx[0], mx[0]), min(cx[-1], mx[-1]), cx[-1] - cx[0]
    diff = np.interp(cx[inside], mx, my) - cy[inside]
    return {"rms": float(np.sqrt(np.mean(diff ** 2))), "max_abs": float(np.max(np.abs(diff))),
            "bias": float(np.mean(diff)), "n_points": int(diff.size),
            "overlap_fraction": float((hi - lo) / span) if span > 0 else 1.0}


def _seconds(values) -> np.ndarray:
    """Times as float seconds (decoded CF times count from the nominal 1970 epoch)."""
    values = np.asarray(values)
    if np.issubdtype(values.dtype, np.datetime64):
        values = values - np.datetime64("1970-01-01")
    if np.issubdtype(values.dtype, np.timedelta64):
        return values / np.timedelta64(1, "s")
    return values.astype(float)


def profile_error(ds: xr.Dataset, curve: Curve, variable: str | None = None) -> dict:
    """RMS and max |error| [m] of a model surface against a ``surface_profile`` curve.

    ``variable`` (default: the sidecar's ``variable``, else ``free_surface_elevation``):
    ``free_surface_elevation`` or ``<layer>_top_elevation``.  Frame ``bed``: the layer
    thicknesses summed up to that surface, along x; ``horizontal``: the surface's elevation
    against its horizontal position.  Only the overlap of the two abscissae counts.
    """
    _need(curve, "surface_profile")
    variable = variable or curve.variable
    prefix = variable.removesuffix("_elevation")
    tops = {"free_surface": None} | {f"{lay.name}_top": lay.name for lay in LAYERS}
    base = {"metric": "profile_error", "units": "m", "frame": curve.frame,
            "variable": variable, "time": curve.time, "uncertainty": curve.uncertainty_y}
    if not variable.endswith("_elevation") or prefix not in tops:
        return missing(f"{variable!r} is not a surface elevation variable", **base)
    if "time" not in ds.coords or ds["time"].size == 0:
        return missing("the run has no output times", **base)
    times = _seconds(ds["time"].values)
    i = int(np.argmin(np.abs(times - curve.time)))
    t_model = float(times[i])
    if abs(t_model - curve.time) > TIME_TOLERANCE:
        return missing(f"no output time within {TIME_TOLERANCE} s of {curve.time} s "
                       f"(nearest {t_model} s)", nearest_time=t_model, **base)
    if curve.frame == "bed":
        layer = tops[prefix]
        names, height = _stack(ds, upto=layer)
        if height is None or (layer and f"{layer}_thickness" not in names):
            return missing(f"the run lacks the layer thicknesses of {variable}", **base)
        mx, my = ds["x"].values, height.isel(time=i).values
    else:
        xname = f"{prefix}_horizontal_position"
        absent = [n for n in (xname, variable) if n not in ds]
        if absent:
            return missing(f"the run lacks {', '.join(absent)}", **base)
        mx, my = ds[xname].isel(time=i).values, ds[variable].isel(time=i).values
    scores = _compare(mx, my, curve.x, curve.y)
    if scores is None:
        return missing("the model and the curve do not overlap in the abscissa", **base)
    return {"status": "ok", **base, "model_time": t_model, **scores}


def _need(curve: Curve, quantity: str) -> None:
    if curve.quantity != quantity:
        raise ValueError(f"{curve.path}: a {curve.quantity} curve, not a {quantity} one")


def _names(gauges: xr.Dataset) -> list[str]:
    return [str(n) for n in gauges["station_name"].values] if "station_name" in gauges else []


def _station_index(gauges: xr.Dataset, station) -> int | None:
    """Index of ``station``: a station_name, else a station_x [m]."""
    if str(station) in _names(gauges):
        return _names(gauges).index(str(station))
    try:
        x = float(station)
    except (TypeError, ValueError):
        return None
    if "station_x" in gauges:
        dist = np.abs(np.asarray(gauges["station_x"].values, float) - x)
        if dist.size and dist.min() <= STATION_TOLERANCE:
            return int(np.argmin(dist))
    return None


def _crossing(t: np.ndarray, h: np.ndarray, threshold: float) -> float | None:
    """First time ``h`` exceeds ``threshold``, linearly interpolated between samples."""
    above = np.flatnonzero(np.asarray(h) > threshold)
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(t[0])
    return float(np.interp(threshold, [h[k - 1], h[k]], [t[k - 1], t[k]]))


def _gauge_height(gauges: xr.Dataset | None, station) -> tuple[np.ndarray, np.ndarray] | dict:
    if gauges is None:
        return missing("the run has no gauge dataset")
    k = _station_index(gauges, station)
    if k is None:
        return missing(f"no gauge station {station!r} "
                       f"(stations: {', '.join(_names(gauges))})")
    _, h = _stack(gauges)
    if h is None:
        return missing("the gauge dataset has no layer thickness")
    return _seconds(gauges["gauge_time"].values), h.isel(station=k).values


def arrival_time(gauges_ds: xr.Dataset | None, station, threshold: float = 1e-3) -> dict:
    """First time [s] the flow height at ``station`` (name or x) exceeds ``threshold``."""
    base = {"metric": "arrival_time", "station": station, "threshold": threshold,
            "units": "s"}
    series = _gauge_height(gauges_ds, station)
    if isinstance(series, dict):
        return series | base
    t = _crossing(*series, threshold)
    if t is None:
        return missing(f"the flow height never exceeds {threshold} m", **base)
    return {"status": "ok", **base, "arrival_time": t}


def gauge_error(gauges_ds: xr.Dataset | None, curve: Curve, threshold: float = 1e-3) -> dict:
    """RMS/max error [m] of the flow height at the curve's station, and of its arrival."""
    _need(curve, "gauge_flow_height")
    base = {"metric": "gauge_error", "units": "m", "station": curve.station,
            "uncertainty": curve.uncertainty_y}
    series = _gauge_height(gauges_ds, curve.station)
    if isinstance(series, dict):
        return series | base
    scores = _compare(*series, curve.x, curve.y)
    if scores is None:
        return missing("the model and measured times do not overlap", **base)
    t_model, t_measured = _crossing(*series, threshold), _crossing(curve.x, curve.y, threshold)
    if t_model is None or t_measured is None:
        arrival = missing(f"the {'model' if t_model is None else 'measured'} flow height "
                          f"never exceeds {threshold} m")
    else:
        arrival = {"status": "ok", "model": t_model, "measured": t_measured,
                   "error": t_model - t_measured, "units": "s"}
    return {"status": "ok", **base, **scores, "arrival": arrival | {"threshold": threshold}}


def front_position(ds: xr.Dataset, threshold: float = 1e-3,
                   frame: str = "bed") -> tuple[np.ndarray, np.ndarray]:
    """``(times, x_front)``: the farthest x whose total thickness exceeds ``threshold``.

    NaN at times with no flow; ``frame="horizontal"``: the front's bed_horizontal_position.
    Raises ``ValueError`` without layer thicknesses (the scores report ``missing``)."""
    _, h = _stack(ds)
    if h is None:
        raise ValueError("the dataset has no layer thickness variable")
    name = "x" if frame == "bed" else "bed_horizontal_position"
    if name not in ds.variables:
        raise ValueError(f"the dataset lacks {name}")
    position = np.asarray(ds[name].values, float)
    wet = np.asarray(h.transpose("time", "x").values) > threshold
    last = wet.shape[1] - 1 - np.argmax(wet[:, ::-1], axis=1)
    x_front = np.where(wet.any(axis=1), position[last], np.nan)
    return _seconds(ds["time"].values), x_front


def _front(ds, threshold, frame) -> tuple[np.ndarray, np.ndarray] | dict:
    try:
        return front_position(ds, threshold, frame)
    except ValueError as exc:
        return missing(str(exc))


def front_error(ds: xr.Dataset, curve: Curve, threshold: float = 1e-3) -> dict:
    """RMS/max error [m] of the model front against a ``front_position`` curve."""
    _need(curve, "front_position")
    base = {"metric": "front_error", "units": "m", "frame": curve.frame,
            "threshold": threshold, "uncertainty": curve.uncertainty_y}
    front = _front(ds, threshold, curve.frame)
    if isinstance(front, dict):
        return front | base
    scores = _compare(*front, curve.x, curve.y)
    if scores is None:
        return missing("no model front at the curve's times", **base)
    return {"status": "ok", **base, **scores}


def runout(ds: xr.Dataset, threshold: float = 1e-3, frame: str = "bed") -> dict:
    """Front position [m] at the last output time."""
    base = {"metric": "runout", "units": "m", "frame": frame, "threshold": threshold}
    front = _front(ds, threshold, frame)
    if isinstance(front, dict):
        return front | base
    times, x_front = front
    if not times.size or not np.isfinite(x_front[-1]):
        return missing("no flow thicker than the threshold at the last output time", **base)
    return {"status": "ok", **base, "runout": float(x_front[-1]), "time": float(times[-1])}


def runout_error(ds: xr.Dataset, curve_or_value: Curve | float,
                 threshold: float = 1e-3) -> dict:
    """Model runout minus the measured one [m]: a ``runout`` curve, or metres along x."""
    if isinstance(curve_or_value, Curve):
        _need(curve_or_value, "runout")
        measured, frame = float(curve_or_value.y[0]), curve_or_value.frame
        uncertainty = curve_or_value.uncertainty_y
    else:
        measured, frame, uncertainty = float(curve_or_value), "bed", None
    model = runout(ds, threshold, frame)
    base = {"metric": "runout_error", "units": "m", "measured": measured,
            "uncertainty": uncertainty}
    if model["status"] != "ok":
        return model | base
    error = model["runout"] - measured
    return {"status": "ok", **base, "frame": frame, "threshold": threshold,
            "model": model["runout"], "error": error, "max_abs": abs(error)}


_SCORES = {"surface_profile": lambda ds, _, c: profile_error(ds, c),
           "gauge_flow_height": lambda _, g, c: gauge_error(g, c),
           "front_position": lambda ds, _, c: front_error(ds, c),
           "runout": lambda ds, _, c: runout_error(ds, c)}


def _run_of(curve: Curve, run_of_curve) -> str | None:
    if callable(run_of_curve):
        return run_of_curve(curve)
    for key in (curve.path.name, curve.name, str(curve.path)):
        if isinstance(run_of_curve, Mapping) and key in run_of_curve:
            return run_of_curve[key]
    return curve.run


def score_case(results: Mapping[str, xr.Dataset | None],
               gauges: Mapping[str, xr.Dataset | None] | None, curves: list[Curve],
               run_of_curve: Callable[[Curve], str | None] | Mapping[str, str] | None = None,
               ) -> list[dict]:
    """One row per curve: its provenance and the score matching its quantity.

    ``run_of_curve`` gives a curve's run: a callable, or a mapping keyed by file name or
    stem; else (or where it lacks the curve) the sidecar's ``run``.  A curve whose run is
    unknown or absent from ``results`` scores ``missing``."""
    rows = []
    for curve in curves:
        run = _run_of(curve, run_of_curve)
        row = {"curve": curve.name, "file": str(curve.path), "quantity": curve.quantity,
               "run": run, "source": curve.meta.get("source"),
               "figure": curve.meta.get("figure")}
        if run is None:
            score = missing("the curve names no run")
        elif results.get(run) is None:
            score = missing(f"run {run!r} is not among the results")
        else:
            score = _SCORES[curve.quantity](results[run], (gauges or {}).get(run), curve)
        rows.append(row | score)
    return rows
