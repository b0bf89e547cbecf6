"""Profile plots, animations and the flow-regime map of a graflow run.

Profiles are drawn in the horizontal/vertical frame; colours follow the model paper:
bed dark grey, the saturated mixture surface black, the top of the pure-grain layer red,
the top of the pure-fluid layer blue.  :func:`plot_regime_map` draws ``flow_regime``
(x against time, one colour per regime).  Every file is written atomically (temporary
file + ``os.replace``).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.patches import Patch, Polygon  # noqa: E402

from graflow.io.netcdf import atomic_path  # noqa: E402
from graflow.variables import FLOW_REGIMES, LAYERS, VARIABLES  # noqa: E402

MAX_SNAPSHOTS = 12
LAYER_COLOURS = {"mixture_layer": "black", "grain_layer": "tab:red", "fluid_layer": "tab:blue"}
#: one colour per flow regime, in flag-value order (see graflow.variables.FLOW_REGIMES)
REGIME_COLOURS = {"empty": "white", "pure_grains": "tab:red", "pure_fluid": "tab:blue",
                  "saturated_mixture": "0.2", "under_saturated": "tab:orange",
                  "over_saturated": "tab:cyan"}
REGIME_MAP_NAME = "flow_regime.png"
BED_COLOUR = "0.25"
_EPS = 1e-9  # thinner layers are drawn without an outline


def _present_layers(ds: xr.Dataset):
    return [lay for lay in LAYERS if lay.thickness in ds and f"{lay.name}_top_elevation" in ds]


def _snapshot_indices(ds: xr.Dataset, times: Sequence[float] | None) -> list[int]:
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    if times is None:
        n = min(t.size, MAX_SNAPSHOTS)
        return sorted({int(i) for i in np.round(np.linspace(0, t.size - 1, n))})
    return sorted({int(np.argmin(np.abs(t - float(ti)))) for ti in times})


def _draw_bed(ax, ds: xr.Dataset) -> None:
    X, Z = ds["bed_horizontal_position"].values, ds["bed_elevation"].values
    ax.plot(X, Z, color=BED_COLOUR, lw=1.5, label="bed")
    ax.fill_between(X, Z, np.min(Z) - 0.02 * (np.ptp(Z) + np.ptp(X) * 0.02 + 1e-12),
                    color="0.85", lw=0)


def _draw_layers(ax, ds: xr.Dataset, k: int) -> list:
    artists = []
    below_X = ds["bed_horizontal_position"].values
    below_Z = ds["bed_elevation"].values
    for lay in _present_layers(ds):
        Xt = ds[f"{lay.name}_top_horizontal_position"].values[k]
        Zt = ds[f"{lay.name}_top_elevation"].values[k]
        colour = LAYER_COLOURS.get(lay.name, "tab:gray")
        # polygon top forward + bottom backward; zero-thickness parts have zero area. Added
        # as an artist: the axes limits are fixed (_axes), and add_patch would walk every
        # vertex to update the data limits (a quarter of a second per layer at 3300 cells)
        poly = Polygon(np.column_stack([np.r_[Xt, below_X[::-1]], np.r_[Zt, below_Z[::-1]]]),
                       closed=True, facecolor=colour, alpha=0.35, lw=0)
        ax.add_artist(poly)
        h = ds[lay.thickness].values[k]
        line, = ax.plot(Xt, np.where(h > _EPS, Zt, np.nan), color=colour, lw=1.2,
                        label=lay.label)
        artists += [poly, line]
        below_X, below_Z = Xt, Zt
    return artists


def _limits(ds: xr.Dataset) -> tuple[tuple[float, float], tuple[float, float]]:
    xs = [ds["bed_horizontal_position"].values, ds["free_surface_horizontal_position"].values]
    zs = [ds["bed_elevation"].values, ds["free_surface_elevation"].values]
    lo_x, hi_x = min(np.nanmin(a) for a in xs), max(np.nanmax(a) for a in xs)
    lo_z, hi_z = min(np.nanmin(a) for a in zs), max(np.nanmax(a) for a in zs)
    px, pz = 0.02 * (hi_x - lo_x or 1.0), 0.05 * (hi_z - lo_z or 1.0)
    return (lo_x - px, hi_x + px), (lo_z - pz, hi_z + pz)


def _axes(ds: xr.Dataset):
    fig, ax = plt.subplots(figsize=(9, 4), dpi=100)
    xlim, zlim = _limits(ds)
    ax.set_xlim(*xlim)
    ax.set_ylim(*zlim)
    ax.set_xlabel(f"horizontal position X [{VARIABLES['bed_horizontal_position'].units}]")
    ax.set_ylabel(f"elevation Z [{VARIABLES['bed_elevation'].units}]")
    return fig, ax


def _title(ds: xr.Dataset, t: float) -> str:
    return f"{ds.attrs.get('title', 'graflow run')} — t = {t:.4g} s"


def _save(fig, path: Path) -> Path:
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png")
    finally:
        plt.close(fig)
    return path


def plot_profiles(
    ds: xr.Dataset, out_dir: str | os.PathLike, times: Sequence[float] | None = None
) -> list[Path]:
    """PNG snapshots (``profile_NNN.png``, NNN the output-time index; the output time
    nearest each of ``times``, default up to 12 evenly spread output times) and one
    overview ``profiles_overview.png`` of the free surface at those times and, when the
    dataset has ``flow_regime``, the regime map ``flow_regime.png`` (:func:`plot_regime_map`).
    Returns the paths: snapshots in time order, the overview, then the regime map.
    ``out_dir`` is created if needed.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    indices = _snapshot_indices(ds, times)
    t = np.asarray(ds["time"].values, dtype=float)
    paths = []
    for k in indices:
        fig, ax = _axes(ds)
        _draw_bed(ax, ds)
        _draw_layers(ax, ds, k)
        ax.set_title(_title(ds, t[k]))
        ax.legend(loc="upper right", fontsize="small")
        _bed_frame_panel(fig, ax, ds, k)
        paths.append(_save(fig, out / f"profile_{k:03d}.png"))

    fig, ax = _axes(ds)
    _draw_bed(ax, ds)
    cmap = plt.get_cmap("viridis")
    for j, k in enumerate(indices):
        ax.plot(ds["free_surface_horizontal_position"].values[k],
                ds["free_surface_elevation"].values[k],
                color=cmap(j / max(len(indices) - 1, 1)), lw=1.0, label=f"t = {t[k]:.3g} s")
    ax.set_title(f"{ds.attrs.get('title', 'graflow run')} — free surface")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    paths.append(_save(fig, out / "profiles_overview.png"))
    if "flow_regime" in ds:
        paths.append(plot_regime_map(ds, out / REGIME_MAP_NAME))
    return paths


def _bed_frame_panel(fig, ax, ds: xr.Dataset, k: int) -> None:
    """A second panel under the horizontal-frame view: each layer's top above the bed,
    thickness against x along the bed, over the extent the flow ever covers (thin flows on
    a long bed are invisible at true scale; the paper magnifies them instead)."""
    layers = _present_layers(ds)
    if not layers:
        return
    fig.set_size_inches(9, 6.5)
    ax.set_position([0.1, 0.42, 0.85, 0.5])
    axb = fig.add_axes([0.1, 0.08, 0.85, 0.26])
    x = ds["x"].values
    total = sum(ds[lay.thickness].values for lay in layers)
    wet = np.where((total > _EPS).any(axis=0))[0]
    below = np.zeros_like(x)
    for lay in layers:
        top = below + ds[lay.thickness].values[k]
        colour = LAYER_COLOURS.get(lay.name, "tab:gray")
        axb.fill_between(x, below, top, color=colour, alpha=0.35, lw=0)
        axb.plot(x, np.where(ds[lay.thickness].values[k] > _EPS, top, np.nan), color=colour,
                 lw=1.0)
        below = top
    if wet.size:
        pad = 0.05 * (x[wet[-1]] - x[wet[0]] + 1e-9)
        axb.set_xlim(x[wet[0]] - pad, x[wet[-1]] + pad)
    axb.set_ylim(0, 1.1 * max(float(total.max()), 1e-6))
    axb.set_xlabel(f"distance along the bed x [{VARIABLES['x'].units}]")
    axb.set_ylabel("thickness above the bed [m]")


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around increasing centres (a single centre gets a unit-wide cell)."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.r_[2 * c[0] - mid[0], mid, 2 * c[-1] - mid[-1]]


def plot_regime_map(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """PNG space–time map of ``flow_regime``: x along the bed against time, one colour per
    regime (:data:`REGIME_COLOURS`), with a legend of all six regimes.  Returns ``path``."""
    if "flow_regime" not in ds:
        raise ValueError("the dataset has no flow_regime variable")
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    regime = np.asarray(ds["flow_regime"].values)
    cmap = ListedColormap([REGIME_COLOURS[name] for name in FLOW_REGIMES])
    norm = BoundaryNorm(np.arange(len(FLOW_REGIMES) + 1) - 0.5, len(FLOW_REGIMES))
    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=100)
    ax.pcolormesh(_edges(ds["x"].values), _edges(t), regime, cmap=cmap, norm=norm,
                  shading="flat")
    ax.set_xlabel(f"distance along the bed x [{VARIABLES['x'].units}]")
    ax.set_ylabel("time t [s]")
    ax.set_title(f"{ds.attrs.get('title', 'graflow run')} — flow regime")
    handles = [Patch(facecolor=REGIME_COLOURS[name], edgecolor="0.5",
                     label=f"{i} {name.replace('_', ' ')}")
               for i, name in enumerate(FLOW_REGIMES)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              fontsize="small", title="regime")
    fig.tight_layout()
    return _save(fig, Path(path))


def animate(ds: xr.Dataset, path: str | os.PathLike, fps: int = 10) -> Path:
    """A GIF of the profiles over every output time (matplotlib's PillowWriter)."""
    target = Path(path)
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    fig, ax = _axes(ds)
    _draw_bed(ax, ds)
    state = {"artists": []}

    def frame(k: int):
        for a in state["artists"]:
            a.remove()
        state["artists"] = _draw_layers(ax, ds, k)
        ax.set_title(_title(ds, t[k]))
        return state["artists"]

    anim = FuncAnimation(fig, frame, frames=range(t.size), blit=False)
    try:
        with atomic_path(target) as tmp:
            anim.save(tmp, writer=PillowWriter(fps=fps))
    finally:
        plt.close(fig)
    return target
