"""Profile plots, animations and the flow-regime map of a graflow run.

The ``*_figure`` functions return :class:`matplotlib.figure.Figure` objects built without
pyplot: they touch no global backend state, so a notebook keeps its backend and a script
chooses its own (the ``graflow`` command line uses Agg).  The writers (:func:`plot_profiles`,
:func:`plot_regime_map`, :func:`animate`) save those figures, atomically (temporary file +
``os.replace``), and return the paths.

Profiles are drawn in the horizontal/vertical frame with the flow thickness magnified
normal to the bed, as in the model paper's figures (the factor, :func:`magnification`, is
stated on the vertical axis label; 1 when the flow is visible at true scale), over a second
panel in the bed frame: each layer's top above the bed at true scale against x along the
bed.  Colours: the bed mid grey (thick line), the saturated mixture black, the pure
grains red, the pure fluid blue; every panel and every animation frame has a legend.
Axis labels follow the geometry: x is the radius r in an axisymmetric run.
:func:`regime_map_figure` draws ``flow_regime`` (x against time, one colour per regime).
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Polygon

from graflow.io.netcdf import atomic_path
from graflow.variables import FLOW_REGIMES, LAYERS, VARIABLES

MAX_SNAPSHOTS = 12
LAYER_COLOURS = {"mixture_layer": "black", "grain_layer": "tab:red", "fluid_layer": "tab:blue"}
#: one colour per flow regime, in flag-value order (see graflow.variables.FLOW_REGIMES)
REGIME_COLOURS = {"empty": "white", "pure_grains": "tab:red", "pure_fluid": "tab:blue",
                  "saturated_mixture": "0.2", "under_saturated": "tab:orange",
                  "over_saturated": "tab:cyan"}
REGIME_MAP_NAME = "flow_regime.png"
BED_COLOUR = "0.55"  # mid grey: apart from the black mixture, the red grains, the blue fluid
BED_FILL = "0.9"
#: magnification factors of the thickness, the largest that keeps the flow within
#: :data:`MAGNIFIED_SHARE` of the bed's relief is taken
MAGNIFICATIONS = (1, 2, 3, 4, 5, 10, 20, 50, 100, 200, 500, 1000)
MAGNIFIED_SHARE = 0.5
_EPS = 1e-9  # thinner layers are drawn without an outline


# --- geometry and labels ----------------------------------------------------------------

def geometry(ds: xr.Dataset) -> str:
    """``cartesian`` or ``axisymmetric``: the ``graflow_geometry`` attribute, else the
    domain of the ``graflow_scene`` attribute (older files), else ``cartesian``."""
    if ds.attrs.get("graflow_geometry"):
        return str(ds.attrs["graflow_geometry"])
    try:
        return str(json.loads(ds.attrs["graflow_scene"])["domain"]["geometry"])
    except (KeyError, TypeError, ValueError):
        return "cartesian"


def x_label(ds: xr.Dataset) -> str:
    """Label of the bed-following coordinate x: the radius r in an axisymmetric run."""
    units = VARIABLES["x"].units
    if geometry(ds) == "axisymmetric":
        return f"radius r [{units}]"
    return f"distance along the bed x [{units}]"


def horizontal_label(ds: xr.Dataset) -> str:
    """Label of the horizontal position X (the radius r in an axisymmetric run)."""
    units = VARIABLES["bed_horizontal_position"].units
    if geometry(ds) == "axisymmetric":
        return f"radius r [{units}]"
    return f"horizontal position X [{units}]"


def elevation_label(factor: float) -> str:
    """Label of the vertical axis of a profile; states the thickness magnification."""
    label = f"elevation Z [{VARIABLES['bed_elevation'].units}]"
    return label if factor == 1 else f"{label}, flow thickness ×{factor:g}"


def _present_layers(ds: xr.Dataset):
    return [lay for lay in LAYERS if lay.thickness in ds]


def _total_thickness(ds: xr.Dataset) -> np.ndarray:
    layers = _present_layers(ds)
    shape = (ds.sizes.get("time", 0), ds.sizes.get("x", 0))
    return sum((np.asarray(ds[lay.thickness].values, float) for lay in layers),
               np.zeros(shape))


def magnification(ds: xr.Dataset) -> float:
    """Factor by which profiles magnify the flow thickness: 1 where the thickest flow is
    at least :data:`MAGNIFIED_SHARE` of the bed's vertical relief (a flat bed: always),
    else the largest of :data:`MAGNIFICATIONS` that keeps the magnified flow within it."""
    h = _total_thickness(ds)
    hmax = float(np.nanmax(h)) if h.size else 0.0
    relief = float(np.ptp(ds["bed_elevation"].values)) if ds.sizes.get("x", 0) else 0.0
    if not hmax > 0 or hmax >= MAGNIFIED_SHARE * relief:
        return 1
    fits = [m for m in MAGNIFICATIONS if m * hmax <= MAGNIFIED_SHARE * relief]
    return fits[-1] if fits else 1


def _magnified_surfaces(ds: xr.Dataset, k: int, factor: float) -> list[tuple]:
    """``(layer, X_top, Z_top, h)`` of each present layer at output ``k``, its top drawn at
    ``factor`` × its height above the bed along the bed normal."""
    from graflow.io.cf import surface_in_horizontal_frame

    X, Z = ds["bed_horizontal_position"].values, ds["bed_elevation"].values
    zeta = ds["bed_inclination"].values if "bed_inclination" in ds else np.zeros_like(X)
    out, height = [], np.zeros_like(X, dtype=float)
    for lay in _present_layers(ds):
        h = np.asarray(ds[lay.thickness].values[k], float)
        height = height + h
        Xt, Zt = surface_in_horizontal_frame(X, Z, zeta, factor * height)
        out.append((lay, Xt, Zt, h))
    return out


def _snapshot_indices(ds: xr.Dataset, times: Sequence[float] | None) -> list[int]:
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    if times is None:
        n = min(t.size, MAX_SNAPSHOTS)
        return sorted({int(i) for i in np.round(np.linspace(0, t.size - 1, n))})
    return sorted({int(np.argmin(np.abs(t - float(ti)))) for ti in times})


# --- drawing ------------------------------------------------------------------------------

def _draw_bed(ax, ds: xr.Dataset) -> None:
    X, Z = ds["bed_horizontal_position"].values, ds["bed_elevation"].values
    ax.fill_between(X, Z, np.min(Z) - 0.02 * (np.ptp(Z) + np.ptp(X) * 0.02 + 1e-12),
                    color=BED_FILL, lw=0)
    ax.plot(X, Z, color=BED_COLOUR, lw=2.0, label="bed")


def _draw_layers(ax, ds: xr.Dataset, k: int, factor: float) -> list:
    artists = []
    below_X = ds["bed_horizontal_position"].values
    below_Z = ds["bed_elevation"].values
    for lay, Xt, Zt, h in _magnified_surfaces(ds, k, factor):
        colour = LAYER_COLOURS.get(lay.name, "tab:gray")
        # polygon top forward + bottom backward; zero-thickness parts have zero area. Added
        # as an artist: the axes limits are fixed (_limits), and add_patch would walk every
        # vertex to update the data limits
        poly = Polygon(np.column_stack([np.r_[Xt, below_X[::-1]], np.r_[Zt, below_Z[::-1]]]),
                       closed=True, facecolor=colour, alpha=0.3, lw=0)
        ax.add_artist(poly)
        line, = ax.plot(Xt, np.where(h > _EPS, Zt, np.nan), color=colour, lw=1.3,
                        label=f"top of the {lay.label}")
        artists += [poly, line]
        below_X, below_Z = Xt, Zt
    return artists


def _limits(ds: xr.Dataset, factor: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Axes limits holding the bed and the magnified flow at every output time."""
    xs, zs = [ds["bed_horizontal_position"].values], [ds["bed_elevation"].values]
    for k in range(ds.sizes.get("time", 0)):
        surfaces = _magnified_surfaces(ds, k, factor)
        if surfaces:
            xs.append(surfaces[-1][1])
            zs.append(surfaces[-1][2])
    lo_x, hi_x = min(np.nanmin(a) for a in xs), max(np.nanmax(a) for a in xs)
    lo_z, hi_z = min(np.nanmin(a) for a in zs), max(np.nanmax(a) for a in zs)
    px, pz = 0.02 * (hi_x - lo_x or 1.0), 0.05 * (hi_z - lo_z or 1.0)
    return (lo_x - px, hi_x + px), (lo_z - pz, hi_z + pz)


def _profile_axes(fig: Figure, ds: xr.Dataset, factor: float, rect=None):
    ax = fig.add_axes(rect) if rect is not None else fig.add_subplot()
    xlim, zlim = _limits(ds, factor)
    ax.set_xlim(*xlim)
    ax.set_ylim(*zlim)
    ax.set_xlabel(horizontal_label(ds))
    ax.set_ylabel(elevation_label(factor))
    return ax


def _title(ds: xr.Dataset, t: float) -> str:
    return f"{ds.attrs.get('title', 'graflow run')} — t = {t:.4g} s"


def _bed_frame_panel(ax, ds: xr.Dataset, k: int) -> None:
    """Each layer's top above the bed at true scale against x along the bed, over the
    extent the flow ever covers, with a legend."""
    layers = _present_layers(ds)
    x = ds["x"].values
    total = _total_thickness(ds)
    wet = np.where((total > _EPS).any(axis=0))[0]
    below = np.zeros_like(x, dtype=float)
    for lay in layers:
        h = np.asarray(ds[lay.thickness].values[k], float)
        top = below + h
        colour = LAYER_COLOURS.get(lay.name, "tab:gray")
        ax.fill_between(x, below, top, color=colour, alpha=0.3, lw=0)
        ax.plot(x, np.where(h > _EPS, top, np.nan), color=colour, lw=1.0, label=lay.label)
        below = top
    ax.axhline(0.0, color=BED_COLOUR, lw=2.0, label="bed")
    if wet.size:
        pad = 0.05 * (x[wet[-1]] - x[wet[0]] + 1e-9)
        ax.set_xlim(x[wet[0]] - pad, x[wet[-1]] + pad)
    ax.set_ylim(-0.02 * max(float(total.max(initial=0.0)), 1e-6),
                1.1 * max(float(total.max(initial=0.0)), 1e-6))
    ax.set_xlabel(x_label(ds))
    ax.set_ylabel(f"height above the bed [{VARIABLES['grain_layer_thickness'].units}]")
    ax.set_title("bed frame, true scale", fontsize="small", loc="left")
    ax.legend(loc="upper right", fontsize="x-small")


def profile_figure(ds: xr.Dataset, k: int, factor: float | None = None) -> Figure:
    """Output time ``k``: the horizontal/vertical frame, thickness magnified ``factor``
    (default :func:`magnification`) and stated on the axis label, over the bed-frame panel
    (when the run has a layer)."""
    factor = magnification(ds) if factor is None else factor
    t = np.asarray(ds["time"].values, dtype=float)
    layers = _present_layers(ds)
    fig = Figure(figsize=(9, 6.5 if layers else 4), dpi=100)
    ax = _profile_axes(fig, ds, factor, [0.1, 0.45, 0.85, 0.47] if layers else None)
    _draw_bed(ax, ds)
    _draw_layers(ax, ds, k, factor)
    ax.set_title(_title(ds, t[k]))
    ax.legend(loc="upper right", fontsize="small")
    if layers:
        _bed_frame_panel(fig.add_axes([0.1, 0.08, 0.85, 0.26]), ds, k)
    return fig


def overview_figure(ds: xr.Dataset, indices: Sequence[int] | None = None,
                    factor: float | None = None) -> Figure:
    """The free surface (thickness magnified ``factor``) at the output times ``indices``
    (default up to :data:`MAX_SNAPSHOTS`), a colour per time, with a legend."""
    factor = magnification(ds) if factor is None else factor
    indices = _snapshot_indices(ds, None) if indices is None else list(indices)
    t = np.asarray(ds["time"].values, dtype=float)
    fig = Figure(figsize=(9, 4.5), dpi=100, layout="constrained")
    ax = _profile_axes(fig, ds, factor)
    _draw_bed(ax, ds)
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    for j, k in enumerate(indices):
        surfaces = _magnified_surfaces(ds, k, factor)
        if surfaces:
            _, Xs, Zs, _ = surfaces[-1]
        else:
            Xs, Zs = ds["bed_horizontal_position"].values, ds["bed_elevation"].values
        ax.plot(Xs, Zs, color=cmap(j / max(len(indices) - 1, 1)), lw=1.0,
                label=f"t = {t[k]:.3g} s")
    ax.set_title(f"{ds.attrs.get('title', 'graflow run')} — free surface")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    return fig


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around increasing centres (a single centre gets a unit-wide cell)."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.r_[2 * c[0] - mid[0], mid, 2 * c[-1] - mid[-1]]


def regime_map_figure(ds: xr.Dataset) -> Figure:
    """Space–time map of ``flow_regime``: x along the bed (the radius r in an
    axisymmetric run) against time, one colour per regime (:data:`REGIME_COLOURS`), with a
    legend of all six regimes."""
    if "flow_regime" not in ds:
        raise ValueError("the dataset has no flow_regime variable")
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    regime = np.asarray(ds["flow_regime"].values)
    cmap = ListedColormap([REGIME_COLOURS[name] for name in FLOW_REGIMES])
    norm = BoundaryNorm(np.arange(len(FLOW_REGIMES) + 1) - 0.5, len(FLOW_REGIMES))
    fig = Figure(figsize=(9, 4.5), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    ax.pcolormesh(_edges(ds["x"].values), _edges(t), regime, cmap=cmap, norm=norm,
                  shading="flat")
    ax.set_xlabel(x_label(ds))
    ax.set_ylabel("time t [s]")
    ax.set_title(f"{ds.attrs.get('title', 'graflow run')} — flow regime")
    handles = [Patch(facecolor=REGIME_COLOURS[name], edgecolor="0.5",
                     label=f"{i} {name.replace('_', ' ')}")
               for i, name in enumerate(FLOW_REGIMES)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              fontsize="small", title="regime")
    return fig


# --- writers --------------------------------------------------------------------------------

def save_figure(fig: Figure, path: str | os.PathLike, fmt: str = "png") -> Path:
    """Write ``fig`` to ``path`` atomically; returns the path."""
    target = Path(path)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt)
    return target


def plot_profiles(
    ds: xr.Dataset, out_dir: str | os.PathLike, times: Sequence[float] | None = None,
    factor: float | None = None,
) -> list[Path]:
    """PNG snapshots (``profile_NNN.png``, NNN the output-time index; the output time
    nearest each of ``times``, default up to 12 evenly spread output times,
    :func:`profile_figure`), one overview ``profiles_overview.png`` of the free surface at
    those times (:func:`overview_figure`) and, when the dataset has ``flow_regime``, the
    regime map ``flow_regime.png`` (:func:`regime_map_figure`).  ``factor`` magnifies the
    thickness (default :func:`magnification`).  Returns the paths: snapshots in time
    order, the overview, then the regime map.  ``out_dir`` is created if needed.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    indices = _snapshot_indices(ds, times)
    factor = magnification(ds) if factor is None else factor
    paths = [save_figure(profile_figure(ds, k, factor), out / f"profile_{k:03d}.png")
             for k in indices]
    paths.append(save_figure(overview_figure(ds, indices, factor),
                             out / "profiles_overview.png"))
    if "flow_regime" in ds:
        paths.append(plot_regime_map(ds, out / REGIME_MAP_NAME))
    return paths


def plot_regime_map(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """PNG of :func:`regime_map_figure`.  Returns ``path``."""
    return save_figure(regime_map_figure(ds), path)


def animation_figure(ds: xr.Dataset, factor: float | None = None):
    """``(figure, draw)``: a profile figure and ``draw(k)``, which puts output time ``k``
    on it (layers, title and legend of that frame)."""
    factor = magnification(ds) if factor is None else factor
    t = np.asarray(ds["time"].values, dtype=float)
    fig = Figure(figsize=(9, 4), dpi=100, layout="constrained")
    ax = _profile_axes(fig, ds, factor)
    _draw_bed(ax, ds)
    state: dict[str, list] = {"artists": []}

    def draw(k: int) -> None:
        for a in state["artists"]:
            a.remove()
        state["artists"] = _draw_layers(ax, ds, k, factor)
        ax.set_title(_title(ds, t[k]))
        state["artists"].append(ax.legend(loc="upper right", fontsize="small"))

    return fig, draw


def animate(ds: xr.Dataset, path: str | os.PathLike, fps: int = 10,
            factor: float | None = None) -> Path:
    """A GIF of the profiles over every output time, each frame with its legend and the
    thickness magnified ``factor`` (default :func:`magnification`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    target = Path(path)
    t = np.asarray(ds["time"].values, dtype=float)
    if t.size == 0:
        raise ValueError("the dataset has no output times")
    fig, draw = animation_figure(ds, factor)
    canvas = FigureCanvasAgg(fig)
    frames = []
    for k in range(t.size):
        draw(k)
        canvas.draw()
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB")
                      .quantize(colors=256))
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:],
                   duration=max(int(round(1000 / fps)), 1), loop=0, disposal=1)
    with atomic_path(target) as tmp:
        tmp.write_bytes(buffer.getvalue())
    return target
