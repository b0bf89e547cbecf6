"""The study's files: the NetCDF dataset (one dimension per knob), the work–precision plot
and the Markdown report."""

from __future__ import annotations

import json
from datetime import datetime, timezone

import numpy as np
import xarray as xr

from graflow._version import __version__
from graflow.io.netcdf import atomic_path
from graflow.tradeoff.errors import METRICS
from graflow.tradeoff.grid import KNOBS

KNOB_ATTRS = {
    "cells": {"long_name": "number of grid cells", "units": "1"},
    "courant": {"long_name": "Courant number of the time step", "units": "1"},
    "limiter_theta": {"long_name": "theta of the generalised minmod limiter", "units": "1"},
    "time_integrator": {"long_name": "time integrator (SSP Runge-Kutta method)"},
}


def dataset(grid, table: dict[str, np.ndarray], front: np.ndarray, attrs: dict) -> xr.Dataset:
    """The study as a CF dataset: ``table`` holds wall_time, steps, status and every metric
    as arrays of the grid's shape; ``front`` the Pareto mask of the chosen metric."""
    dims = KNOBS
    coords = {k: xr.Variable((k,), np.asarray(getattr(grid, k)), KNOB_ATTRS[k]) for k in KNOBS}
    flag = {"flag_values": np.array([0, 1], np.int8)}
    data = {
        "wall_time": xr.Variable(dims, table["wall_time"], {
            "long_name": "wall-clock time of the run (best of the repeats)", "units": "s"}),
        "steps": xr.Variable(dims, table["steps"], {
            "long_name": "number of time steps of the run", "units": "1"}),
        "run_status": xr.Variable(dims, table["status"], flag | {
            "long_name": "whether the run reached its end time",
            "flag_meanings": "failed completed"}),
        "on_pareto_front": xr.Variable(dims, front, flag | {
            "long_name": f"whether the setting is on the Pareto front of wall time and "
                         f"{attrs['graflow_metric']}", "flag_meanings": "dominated optimal"}),
    }
    for name, text in METRICS.items():
        data[f"error_{name}"] = xr.Variable(dims, table[name], {
            "long_name": text, "units": "m"})
    stamp = datetime.now(timezone.utc).isoformat(timespec="seconds")
    base = {"Conventions": "CF-1.11", "source": f"graflow {__version__}",
            "history": f"{stamp} graflow tradeoff"}
    return xr.Dataset(data, coords=coords, attrs=base | attrs)


def plot(ds: xr.Dataset, metric: str, path, target_error: float | None,
         recommended: dict | None, extra: list[dict] | None = None) -> None:
    """Error of ``metric`` against wall time, one marker per integrator, colour by cells,
    the Pareto front as a line and the recommendation circled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    err = ds[f"error_{metric}"]
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    markers = dict(zip(ds["time_integrator"].values, "os^D"))
    cmap = plt.get_cmap("viridis", len(ds["cells"]))
    for i, n in enumerate(ds["cells"].values):
        for integ, m in markers.items():
            sel = dict(cells=n, time_integrator=integ)
            w, e = ds["wall_time"].sel(sel).values.ravel(), err.sel(sel).values.ravel()
            ax.scatter(w, e, marker=m, color=cmap(i), s=28, alpha=0.8,
                       label=f"N = {n}, {integ}")
    on = ds["on_pareto_front"].values.astype(bool)
    w, e = ds["wall_time"].values[on], err.values[on]
    order = np.argsort(w)
    ax.step(w[order], e[order], where="post", color="k", lw=1.2, label="Pareto front")
    if target_error is not None:
        ax.axhline(target_error, color="tab:red", ls="--", lw=1, label="target error")
    if recommended is not None:
        ax.scatter([recommended["wall_time_s"]], [recommended["error_m"]], s=180,
                   facecolors="none", edgecolors="tab:red", lw=2, label="recommended")
    for curve in extra or ():
        ax.plot(curve["wall_time_s"], curve["error_m"], curve.get("style", "k:"),
                label=curve["label"])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the run [s]")
    ax.set_ylabel(f"{METRICS[metric]} [m]")
    ax.set_title(ds.attrs.get("title", "work-precision"), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2, loc="best")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def _fmt(v) -> str:
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.3g}"


def report(ds: xr.Dataset, metric: str, summary: dict) -> str:
    """The Markdown report: reference, recommendation, Pareto front, every run."""
    lines = [f"# {ds.attrs['title']}", "",
             f"Metric: **{metric}** — {METRICS[metric]} [m]. Reference: "
             f"{summary['reference']['cells']} cells, Cr {summary['reference']['courant']}, "
             f"θ {summary['reference']['limiter_theta']}, "
             f"{summary['reference']['time_integrator']} "
             f"({'reused from' if summary['reference']['reused'] else 'written to'} "
             f"`reference.nc`); its own error, extrapolated from the two finest grids at the "
             f"observed order, is about {_fmt(summary['reference']['estimated_error_m'])} m.",
             ""]
    rec = summary["recommendation"]
    if summary["target_error_m"] is None:
        lines.append("No target error given (`--target-error`): no recommendation.")
    elif rec is None:
        lines.append(f"**No setting on the grid meets the target error "
                     f"{summary['target_error_m']:.3g} m**; the most accurate run reaches "
                     f"{_fmt(summary['best_error_m'])} m. Refine the grid (more cells).")
    else:
        lines.append(f"**Recommended** for a target error of {summary['target_error_m']:.3g} m: "
                     + ", ".join(f"{k} = {rec[k]}" for k in KNOBS)
                     + f" — error {rec['error_m']:.3g} m in {rec['wall_time_s']:.3g} s.")
    lines += ["", "## Pareto front (wall time against error)", "",
              "| cells | Cr | θ | integrator | wall time [s] | steps | error [m] |",
              "|---:|---:|---:|---|---:|---:|---:|"]
    rows = []
    err = ds[f"error_{metric}"]
    for idx in np.argwhere(ds["on_pareto_front"].values.astype(bool)):
        sel = {k: int(i) for k, i in zip(KNOBS, idx)}
        rows.append((float(ds["wall_time"][sel]), sel))
    for w, sel in sorted(rows, key=lambda r: r[0]):
        vals = [ds[k].values[sel[k]] for k in KNOBS]
        lines.append(f"| {vals[0]} | {vals[1]:g} | {vals[2]:g} | {vals[3]} | {w:.3g} | "
                     f"{int(ds['steps'][sel])} | {float(err[sel]):.3g} |")
    failed = int((ds["run_status"].values == 0).sum())
    lines += ["", f"{ds['wall_time'].size} runs, {failed} failed (their errors are NaN). "
              "Every run is in `tradeoff.nc` (dimensions cells × courant × limiter_theta × "
              "time_integrator) and `tradeoff.json`; the plot is `work_precision.png`.", "",
              "Reproduce: `" + summary["command"] + "`", ""]
    return "\n".join(lines)


def to_json(ds: xr.Dataset) -> list[dict]:
    """Every run as a flat record."""
    rows = []
    for idx in np.ndindex(*ds["wall_time"].shape):
        sel = dict(zip(KNOBS, idx))
        row = {k: ds[k].values[i].item() for k, i in sel.items()}
        row |= {v: ds[v][sel].item() for v in ds.data_vars}
        rows.append(row)
    return rows


def attrs_json(obj) -> str:
    return json.dumps(obj, sort_keys=True)
