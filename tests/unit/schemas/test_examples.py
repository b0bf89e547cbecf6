"""Example scenes load; JSON round trip; file-level errors."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
import yaml

from graflow.schemas import (
    ConstantBed,
    CoulombRheology,
    Mixture,
    MuIRheology,
    Scene,
    SceneError,
    SegmentedBed,
    load_scene,
    parse_scene,
)

SCENES = Path(__file__).resolve().parents[3] / "experiments" / "scenes"


def base_scene() -> dict:
    """A valid scene mapping (the granular dam break, with a fluid and both layers added)."""
    d = yaml.safe_load((SCENES / "granular_dam_break.yaml").read_text())
    d["fluid"] = {"density": 1000.0, "manning_n": 0.02}
    d["initial"]["fluid_layer"] = {"thickness": {"background": 0.01}, "velocity": {"background": 0.1}}
    return d


EXAMPLES = sorted(SCENES.glob("*.yaml"))


def test_expected_examples_exist():
    names = {p.name for p in EXAMPLES}
    assert {"dam_break_wet.yaml", "granular_dam_break.yaml", "chute_with_runout.yaml",
            "saturated_column_dense.yaml", "saturated_column_loose.yaml"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_loads_and_round_trips(path: Path):
    scene = load_scene(path)
    assert isinstance(scene, Scene)
    again = Scene.from_json(scene.to_json())
    assert again == scene
    assert again.to_json() == scene.to_json()
    # defaults are resolved in the canonical JSON
    data = json.loads(scene.to_json())
    assert "courant" in data["numerics"] and "title" in data


def test_dam_break_wet_content():
    s = load_scene(SCENES / "dam_break_wet.yaml")
    x = s.domain.cell_centres()
    h = s.initial.fluid_layer.thickness.evaluate(x)
    assert s.domain.cells == 400 and s.domain.origin == -1.0 and s.domain.length == 2.0
    assert (s.domain.left, s.domain.right) == ("outflow", "outflow")
    np.testing.assert_allclose(h[x < 0], 1.0)
    np.testing.assert_allclose(h[x > 0], 0.1)
    assert s.fluid.manning_n == 0.0 and s.grains is None
    np.testing.assert_allclose(s.numerics.output_time_array(), [0.0, 0.05, 0.1, 0.15])
    assert s.gauges.interval == 0.005 and s.gauges.stations[0].x == 0.5


def test_granular_dam_break_content():
    s = load_scene(SCENES / "granular_dam_break.yaml")
    assert isinstance(s.bed, ConstantBed) and s.bed.inclination_deg == 35.0
    assert isinstance(s.grains.rheology, CoulombRheology)
    assert s.grains.rheology.tan_delta == pytest.approx(np.tan(np.radians(25.0)))
    assert (s.grains.diameter, s.grains.density, s.grains.volume_fraction) == (2e-3, 2500.0, 0.6)
    assert (s.domain.left, s.domain.right, s.domain.cells) == ("wall", "outflow", 800)
    h = s.initial.grain_layer.thickness.evaluate(np.array([0.1, 0.2, 0.59, 0.6]))
    np.testing.assert_allclose(h, [0.0, 0.2, 0.2, 0.0])
    assert s.gauges.stations[0].x == 1.5


def test_chute_with_runout_content():
    s = load_scene(SCENES / "chute_with_runout.yaml")
    assert isinstance(s.bed, SegmentedBed) and s.bed.arc_radius == 0.5
    assert isinstance(s.grains.rheology, MuIRheology)
    assert s.grains.rheology.beta == 0.136 and s.grains.rheology.length_scale == 0.825e-3
    np.testing.assert_allclose(s.bed.inclination(np.array([1.0, 5.0])), [np.radians(35.0), 0.0])
    assert (s.domain.left, s.domain.right) == ("wall", "wall")
    assert s.numerics.end_time == 3.0


@pytest.mark.parametrize(("stem", "phi0"), [("saturated_column_dense", 0.6), ("saturated_column_loose", 0.55)])
def test_saturated_column_content(stem: str, phi0: float):
    s = load_scene(SCENES / f"{stem}.yaml")
    assert (s.domain.length, s.domain.cells, s.domain.left, s.domain.right) == (0.7, 350, "wall", "wall")
    assert isinstance(s.bed, ConstantBed) and s.bed.inclination_deg == 0.0
    assert (s.fluid.density, s.fluid.viscosity, s.fluid.manning_n) == (1000.0, 0.02, 0.01)
    assert (s.grains.diameter, s.grains.density, s.grains.volume_fraction) == (2.5e-3, 2650.0, 0.6)
    rh = s.grains.rheology
    assert isinstance(rh, MuIRheology) and (rh.mu1, rh.mu2, rh.beta, rh.length_scale) == (
        0.595, 0.895, 0.136, 0.825e-3)
    assert s.mixture == Mixture()  # Table 2 = the defaults
    assert s.initial.grain_layer is None and s.initial.fluid_layer is None
    x = s.domain.cell_centres()
    h = s.initial.mixture_layer.thickness.evaluate(x)
    np.testing.assert_allclose(h[x < 0.04], 0.06)
    np.testing.assert_allclose(h[x > 0.04], 0.0)
    assert np.count_nonzero(h) == 20
    np.testing.assert_allclose(s.initial.mixture_layer.solid_volume_fraction.evaluate(x), phi0)
    assert (phi0 > s.mixture.critical_volume_fraction) == (stem.endswith("dense"))
    np.testing.assert_allclose(s.initial.mixture_layer.grain_velocity.evaluate(x), 0.0)
    np.testing.assert_allclose(s.initial.mixture_layer.fluid_velocity.evaluate(x), 0.0)
    assert (s.numerics.end_time, s.numerics.output_interval, s.numerics.courant) == (1.0, 0.05, 0.4)
    assert [st.x for st in s.gauges.stations] == [0.1]


@pytest.mark.parametrize("suffix", [".json", ".toml", ".yml"])
def test_other_formats(tmp_path: Path, suffix: str):
    d = base_scene()
    p = tmp_path / f"scene{suffix}"
    if suffix == ".json":
        p.write_text(json.dumps(d))
    elif suffix == ".yml":
        p.write_text(yaml.safe_dump(d))
    else:
        p.write_text(_to_toml(d))
        assert tomllib.loads(p.read_text())  # sanity of the helper
    assert load_scene(p) == parse_scene(d)


def _to_toml(d: dict) -> str:
    """Minimal TOML writer for the base scene (inline tables and arrays)."""

    def val(v):
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, str):
            return json.dumps(v)
        return repr(v)

    return "\n".join(f"{k} = {val(v)}" for k, v in d.items()) + "\n"


def test_missing_file_named(tmp_path: Path):
    p = tmp_path / "nope.yaml"
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    assert str(p) in str(ei.value) and "not found" in str(ei.value)


def test_unparsable_file_named(tmp_path: Path):
    p = tmp_path / "bad.yaml"
    p.write_text("domain: [1, 2\n")
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    assert str(p) in str(ei.value) and "parse" in str(ei.value)


def test_unknown_suffix_and_non_mapping(tmp_path: Path):
    p = tmp_path / "scene.txt"
    p.write_text("x")
    with pytest.raises(SceneError, match="unsupported"):
        load_scene(p)
    q = tmp_path / "list.yaml"
    q.write_text("- 1\n- 2\n")
    with pytest.raises(SceneError, match="mapping"):
        load_scene(q)


def test_from_json_invalid_raises_scene_error():
    bad = base_scene()
    bad["domain"]["cells"] = 1
    with pytest.raises(SceneError, match=r"domain\.cells"):
        Scene.from_json(json.dumps(bad))


def test_load_scene_error_carries_source(tmp_path: Path):
    bad = base_scene()
    bad["numerics"]["courant"] = 0
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(SceneError) as ei:
        load_scene(p)
    assert ei.value.source == str(p)
    assert ei.value.errors == [str(ei.value)]


# --- the dry-threshold warning (numerics.h_min against the deepest initial flow) ----------

def _fluid_scene(depth: float, h_min: float | None = None) -> Scene:
    numerics = {"end_time": 1.0, "output_interval": 0.5}
    if h_min is not None:
        numerics["h_min"] = h_min
    return parse_scene({"domain": {"length": 1.0, "cells": 20},
                        "fluid": {"density": 1000.0},
                        "initial": {"fluid_layer": {"thickness": {"background": 0.0, "shapes": [
                            {"kind": "box", "start": 0.2, "end": 0.5, "value": depth}]}}},
                        "numerics": numerics})


def test_h_min_above_one_percent_of_the_depth_is_warned_with_field_value_and_advice():
    # the default 1e-4 m over a 5 mm flow (2 %: Thacker's bowl, docs/numerics.md "The dry
    # threshold": relative L1 2.0e-2 after one period)
    warnings = _fluid_scene(0.005).input_warnings()
    assert len(warnings) == 1, warnings
    text = warnings[0]
    for fragment in ("numerics.h_min = 0.0001 m", "2 % of the deepest initial flow (0.005 m)",
                     "numerics.h_min <= 5e-06 m"):
        assert fragment in text, text


@pytest.mark.parametrize(("depth", "h_min", "warned"), [
    (0.01, 1e-4, False),       # exactly 1 %: the bound itself is not warned
    (0.01, 1.0001e-4, True),   # just above it
    (0.005, 5e-6, False),      # what the warning suggests
    (0.0, 1e-4, False),        # a scene without material has no depth to compare with
])
def test_dry_threshold_warning_bound(depth, h_min, warned):
    scene = _fluid_scene(depth, h_min)
    assert scene.deepest_initial_flow() == pytest.approx(depth, rel=1e-12)
    assert any("numerics.h_min" in w for w in scene.input_warnings()) is warned


def test_a_scene_without_material_is_warned():
    warnings = _fluid_scene(0.0).input_warnings()
    assert warnings == ["every initial layer is 0 m thick at every cell centre: the run holds "
                        "no material and nothing will move (give initial.*.thickness a value "
                        "> 0)"], warnings
    assert _fluid_scene(0.001, 1e-6).input_warnings() == []


def test_deepest_initial_flow_sums_the_layers():
    d = base_scene()  # granular dam break with a 1 cm fluid layer over every cell
    scene = parse_scene(d)
    x = scene.domain.cell_centres()
    grains = scene.initial.grain_layer.thickness.evaluate(x)
    assert scene.deepest_initial_flow() == pytest.approx(float((grains + 0.01).max()), rel=1e-12)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_no_example_scene_is_warned(path: Path):
    # every bundled example is at 0.01-0.17 % (docs/numerics.md, "The dry threshold")
    assert load_scene(path).input_warnings() == []


def test_no_case_scene_is_warned():
    from graflow.experiments.base import REGISTRY

    for name, cls in REGISTRY.items():
        for run, scene in cls(cells=50).runs().items():
            assert scene.input_warnings() == [], (name, run)
