"""The campaign's plots of one run: profiles at the case's times, regime map, gauge heights."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from graflow.variables import LAYERS

GAUGE_PLOT_NAME = "gauge_heights.png"
TITLE_WIDTH = 70  # characters per line of a plot title (an 8-inch figure holds about 80)


def available_times(times: tuple[float, ...] | list[float], ds: xr.Dataset) -> list[float]:
    """The requested ``times`` that lie within the run's output times (a failed run keeps
    fewer); empty ``times`` stay empty."""
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        return []
    tol = 1e-9 * max(abs(float(t[-1])), 1.0)
    return [float(x) for x in times if t[0] - tol <= float(x) <= t[-1] + tol]


def total_thickness(ds: xr.Dataset) -> xr.DataArray | None:
    """Sum of the present layer thicknesses (None when no layer is present)."""
    parts = [ds[lay.thickness] for lay in LAYERS if lay.thickness in ds]
    if not parts:
        return None
    total = parts[0]
    for p in parts[1:]:
        total = total + p
    return total


def gauge_series(name: str, x: float, ds: xr.Dataset, gauges: xr.Dataset | None
                 ) -> tuple[np.ndarray, np.ndarray, str] | None:
    """``(time, total thickness, source)`` at gauge ``name``: the station of the gauges
    group with that name, else the output fields interpolated at ``x``."""
    if gauges is not None and "station_name" in gauges.coords:
        names = [str(n) for n in np.asarray(gauges["station_name"].values)]
        h = total_thickness(gauges)
        if name in names and h is not None:
            k = names.index(name)
            return (np.asarray(gauges["gauge_time"].values, dtype=float),
                    np.asarray(h.isel(station=k).values if "station" in h.dims
                               else h.values[k], dtype=float), "station")
    h = total_thickness(ds)
    if h is None or ds.sizes.get("time", 0) == 0:
        return None
    xs = np.asarray(ds["x"].values, dtype=float)
    values = np.array([np.interp(x, xs, row) for row in np.asarray(h.values, dtype=float)])
    return np.asarray(ds["time"].values, dtype=float), values, "output fields"


def gauge_figure(ds: xr.Dataset, gauges: xr.Dataset | None, positions: dict[str, float],
                 title: str, measured: Sequence = ()):
    """Figure of time against total flow thickness at each gauge, with a legend;
    ``measured`` gauge curves (:class:`graflow.comparison.Curve`: time ``x``, flow height
    ``y`` in SI) as markers.  The title is wrapped to the figure's width.  None when no
    gauge has a series."""
    from matplotlib.figure import Figure

    from graflow.plotting import geometry

    series = [(n, gauge_series(n, float(x), ds, gauges)) for n, x in positions.items()]
    series = [(n, s) for n, s in series if s is not None]
    if not series:
        return None
    where = "r" if geometry(ds) == "axisymmetric" else "x"
    fig = Figure(figsize=(8, 4.5), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    for name, (t, h, source) in series:
        ax.plot(t, h, lw=1.3, label=f"{name} ({where} = {positions[name]:.4g} m)")
    for curve in measured:
        station = getattr(curve, "station", None)
        ax.plot(np.asarray(curve.x, float), np.asarray(curve.y, float), ls="none",
                marker="o", ms=3, mfc="none",
                label=f"measured: {curve.name}" + (f" ({station})" if station else ""))
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("total flow thickness [m]")
    ax.ticklabel_format(axis="y", useOffset=False)
    ax.set_title(textwrap.fill(f"{title} — flow height at the gauges", TITLE_WIDTH),
                 fontsize="medium")
    ax.legend(fontsize="small")
    return fig


def plot_gauges(ds: xr.Dataset, gauges: xr.Dataset | None, positions: dict[str, float],
                path: Path, title: str, measured: Sequence = ()) -> Path | None:
    """PNG of :func:`gauge_figure` at ``path`` (None when no gauge has a series)."""
    from graflow.plotting import save_figure

    fig = gauge_figure(ds, gauges, positions, title, measured)
    if fig is None:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, path)


def plot_run(ds: xr.Dataset, gauges: xr.Dataset | None, case, out_dir: Path,
             measured: Sequence = ()) -> list[Path]:
    """Every plot of one run into ``out_dir``: profiles (and the regime map, when the run has
    ``flow_regime``) and the gauge heights (when the case has gauges)."""
    from graflow.plotting import REGIME_MAP_NAME, plot_profiles, plot_regime_map

    if ds.sizes.get("time", 0) == 0:
        return []
    times = available_times(tuple(getattr(case, "profile_times", ())), ds)
    written = plot_profiles(ds, out_dir, times=times or None)
    if "flow_regime" in ds and not any(p.name == REGIME_MAP_NAME for p in written):
        written.append(plot_regime_map(ds, out_dir / REGIME_MAP_NAME))
    positions = dict(case.gauges())
    if positions:
        p = plot_gauges(ds, gauges, positions, out_dir / GAUGE_PLOT_NAME,
                        str(ds.attrs.get("title", type(case).__name__)), measured)
        if p is not None:
            written.append(p)
    return written
