"""graflow.plotting: figures (labels, legends, magnification, colours), PNG snapshots and
the GIF animation of a dataset; the campaign's gauge figure."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from graflow.io import to_dataset
from graflow.plotting import (BED_COLOUR, LAYER_COLOURS, MAGNIFIED_SHARE, MAX_SNAPSHOTS,
                              REGIME_COLOURS,
                              animate, animation_figure, magnification, overview_figure,
                              plot_profiles, plot_regime_map, profile_figure,
                              regime_map_figure)
from graflow.variables import FLOW_REGIMES, LAYERS
from test_cf import mixture_result, synthetic_result


@pytest.mark.parametrize("layers", [("grain_layer",), ("fluid_layer",),
                                    ("grain_layer", "fluid_layer")])
def test_plot_profiles_writes_one_png_per_time_plus_overview(tmp_path, layers):
    ds = to_dataset(synthetic_result(layers=layers, gauges=False, nt=4))
    paths = plot_profiles(ds, tmp_path / "plots")
    assert len(paths) == 4 + 1
    assert paths[-1].name == "profiles_overview.png"
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG" and im.size[0] > 100
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == sorted(
        p.name for p in paths)  # no temporary files left


def test_plot_profiles_caps_and_selects_times(tmp_path):
    ds = to_dataset(synthetic_result(gauges=False, nt=30))
    assert len(plot_profiles(ds, tmp_path / "a")) == MAX_SNAPSHOTS + 1
    t = ds["time"].values
    paths = plot_profiles(ds, tmp_path / "b", times=[t[3] + 1e-6, t[-1]])
    assert [p.name for p in paths] == ["profile_003.png", "profile_029.png",
                                      "profiles_overview.png"]


def test_animate_writes_a_gif_with_a_frame_per_time(tmp_path):
    ds = to_dataset(synthetic_result(gauges=False, nt=5))
    path = animate(ds, tmp_path / "run.gif", fps=5)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 5
    assert [p.name for p in tmp_path.iterdir()] == ["run.gif"]


def test_layer_colours_follow_the_paper():
    assert [lay.name for lay in LAYERS] == ["mixture_layer", "grain_layer", "fluid_layer"]
    assert LAYER_COLOURS == {"mixture_layer": "black", "grain_layer": "tab:red",
                             "fluid_layer": "tab:blue"}
    assert list(REGIME_COLOURS) == list(FLOW_REGIMES)
    # the bed stands apart from every surface (it was near-black like the mixture)
    for colour in LAYER_COLOURS.values():
        distance = np.linalg.norm(np.subtract(to_rgb(BED_COLOUR), to_rgb(colour)))
        assert distance > 0.4, colour


def test_mixture_profiles_and_gif(tmp_path):
    ds = to_dataset(mixture_result(gauges=False, nt=3))
    paths = plot_profiles(ds, tmp_path / "p")
    assert [p.name for p in paths] == ["profile_000.png", "profile_001.png", "profile_002.png",
                                      "profiles_overview.png", "flow_regime.png"]
    for p in paths:
        with Image.open(p) as im:
            assert im.format == "PNG"
    with Image.open(animate(ds, tmp_path / "m.gif")) as im:
        assert im.n_frames == 3


def _colours(path) -> set[tuple[int, int, int]]:
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3)
    return {tuple(int(v) for v in c) for c in np.unique(rgb, axis=0)}


def test_regime_map_draws_every_regime_present(tmp_path):
    ds = to_dataset(mixture_result(gauges=False, nt=12))
    path = plot_regime_map(ds, tmp_path / "regime.png")
    assert path == tmp_path / "regime.png"
    with Image.open(path) as im:
        assert im.format == "PNG" and im.size[0] > 300
    colours = _colours(path)
    for name in ("pure_grains", "pure_fluid", "under_saturated", "over_saturated"):
        rgb = tuple(round(255 * v) for v in to_rgb(REGIME_COLOURS[name]))
        assert rgb in colours, name
    assert [p.name for p in tmp_path.iterdir()] == ["regime.png"]


def test_regime_map_single_time_and_errors(tmp_path):
    ds = to_dataset(mixture_result(gauges=False, nt=1))
    plot_regime_map(ds, tmp_path / "one.png")
    with pytest.raises(ValueError, match="flow_regime"):
        plot_regime_map(to_dataset(synthetic_result(gauges=False)), tmp_path / "no.png")
    assert [p.name for p in tmp_path.iterdir()] == ["one.png"]


# --- what the figures say: labels, legends, magnification, geometry ----------------------

def _steep(nt=3, depth=0.05, layers=("grain_layer",)):
    """A synthetic run on a bed of 1.6 m relief with a flow a few cm thick (the case of a
    chute drawn at true scale, where the flow is one line)."""
    r = synthetic_result(layers=layers, gauges=False, nt=nt)
    for lay in layers:
        r.fields[f"{lay}_thickness"] = np.full_like(r.fields[f"{lay}_thickness"], depth)
    return r


def _labels(ax) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None, ax.get_title()
    return [t.get_text() for t in legend.get_texts()]


def test_profile_figure_magnifies_a_thin_flow_and_says_so():
    ds = to_dataset(_steep())
    relief = float(np.ptp(ds["bed_elevation"].values))
    factor = magnification(ds)
    # the largest listed factor that keeps the flow within half the relief (1.53 m)
    assert MAGNIFIED_SHARE == 0.5 and relief == pytest.approx(1.53, abs=0.01)
    assert factor == 10 and 10 * 0.05 <= 0.5 * relief < 20 * 0.05
    fig = profile_figure(ds, 1)
    main, bed_frame = fig.axes
    assert main.get_ylabel() == "elevation Z [m], flow thickness ×10"
    assert main.get_xlabel() == "horizontal position X [m]"
    assert _labels(main) == ["bed", "top of the pure grains"]
    # the drawn top lies 10 × 5 cm above the bed along its normal
    line = next(ln for ln in main.get_lines() if ln.get_label() == "top of the pure grains")
    zeta = ds["bed_inclination"].values
    np.testing.assert_allclose(line.get_ydata(),
                               ds["bed_elevation"].values + 10 * 0.05 * np.cos(zeta))
    np.testing.assert_allclose(line.get_xdata(),
                               ds["bed_horizontal_position"].values + 0.5 * np.sin(zeta))
    # the bed-frame panel: true scale, x along the bed, its own legend
    assert bed_frame.get_xlabel() == "distance along the bed x [m]"
    assert bed_frame.get_ylabel() == "height above the bed [m]"
    assert "true scale" in bed_frame.get_title(loc="left")
    assert _labels(bed_frame) == ["pure grains", "bed"]
    assert profile_figure(ds, 1, factor=1).axes[0].get_ylabel() == "elevation Z [m]"


def test_a_flow_visible_at_true_scale_is_not_magnified():
    ds = to_dataset(_steep(depth=0.9))
    assert magnification(ds) == 1
    assert profile_figure(ds, 0).axes[0].get_ylabel() == "elevation Z [m]"


def test_overview_and_regime_map_have_legends_and_labels():
    ds = to_dataset(mixture_result(gauges=False, nt=4))
    ax = overview_figure(ds).axes[0]
    assert _labels(ax) == ["bed"] + [f"t = {t:.3g} s" for t in ds["time"].values]
    assert ax.get_ylabel().startswith("elevation Z [m]")
    ax = regime_map_figure(ds).axes[0]
    assert [t.split(" ", 1)[1] for t in _labels(ax)] == [
        n.replace("_", " ") for n in FLOW_REGIMES]
    assert ax.get_xlabel() == "distance along the bed x [m]"


def test_every_animation_frame_has_a_legend():
    ds = to_dataset(mixture_result(gauges=False, nt=3))
    fig, draw = animation_figure(ds)
    ax = fig.axes[0]
    for k in range(3):
        draw(k)
        assert _labels(ax) == ["bed", "top of the saturated mixture", "top of the pure grains",
                               "top of the pure fluid"], k
        assert ax.get_title().endswith(f"t = {ds['time'].values[k]:.4g} s")
        assert len(ax.get_legend_handles_labels()[0]) == 4  # the previous frame is gone


def _axisymmetric(ds):
    return ds.assign_attrs(graflow_geometry="axisymmetric")


def test_axisymmetric_runs_are_labelled_by_the_radius():
    ds = _axisymmetric(to_dataset(mixture_result(gauges=False, nt=2)))
    fig = profile_figure(ds, 0)
    assert fig.axes[0].get_xlabel() == "radius r [m]"
    assert fig.axes[1].get_xlabel() == "radius r [m]"
    assert regime_map_figure(ds).axes[0].get_xlabel() == "radius r [m]"
    # an older file without the attribute: the geometry of its scene
    import json
    old = ds.copy()
    old.attrs = {"graflow_scene": json.dumps({"domain": {"geometry": "axisymmetric"}})}
    assert profile_figure(old, 0).axes[1].get_xlabel() == "radius r [m]"


def test_importing_plotting_leaves_the_backend_alone():
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('svg'); import graflow.plotting, "
            "graflow.campaign.plots, graflow.tradeoff.output; "
            "import matplotlib.pyplot as plt; print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "svg"


def test_gauge_figure_title_fits_and_axisymmetric_positions_read_r():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from graflow.campaign.plots import gauge_figure

    r = synthetic_result(nt=4)
    ds, g = to_dataset(r), None
    from graflow.io import gauge_dataset
    g = gauge_dataset(r)
    title = "Taylor-Noonan et al. (2022) 0.4 m³ landslide flume, saturated, run-out pad"
    fig = gauge_figure(ds, g, {"upstream": 1.0, "downstream": 3.0}, title)
    ax = fig.axes[0]
    assert _labels(ax) == ["upstream (x = 1 m)", "downstream (x = 3 m)"]
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    box = ax.title.get_window_extent(canvas.get_renderer())
    width, height = canvas.get_width_height()
    assert box.x0 >= 0 and box.x1 <= width and box.y1 <= height, (box, width)
    assert "flow height at the gauges" in ax.get_title()
    fig = gauge_figure(_axisymmetric(ds), g, {"upstream": 1.0}, "axisymmetric")
    assert _labels(fig.axes[0]) == ["upstream (r = 1 m)"]


def test_the_cli_draws_with_agg_and_only_where_it_plots():
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('svg'); from typer.testing import CliRunner; "
            "from graflow.cli import app; r = CliRunner(); "
            "r.invoke(app, ['variables']); a = matplotlib.get_backend(); "
            "r.invoke(app, ['plot', 'no-such-file.nc']); print(a, matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert [b.lower() for b in out] == ["svg", "agg"]
