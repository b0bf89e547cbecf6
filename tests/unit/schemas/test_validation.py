"""Invalid scenes raise SceneError naming the field, the value and the bound."""

from __future__ import annotations

import copy
from typing import Any

import pytest
from pydantic import ValidationError

from graflow.schemas import Scene, SceneError, parse_scene

_BASE: dict[str, Any] = {
    "domain": {"length": 2.0, "cells": 20, "origin": -1.0, "left": "wall", "right": "outflow"},
    "bed": {"kind": "constant", "inclination": 10.0},
    "fluid": {"density": 1000.0, "viscosity": 1e-3, "manning_n": 0.01},
    "grains": {
        "diameter": 1e-3,
        "density": 2500.0,
        "volume_fraction": 0.6,
        "rheology": {"kind": "coulomb", "friction_angle": 25.0},
    },
    "initial": {
        "grain_layer": {"thickness": {"shapes": [{"kind": "box", "start": -0.5, "end": 0.0, "value": 0.1}]}},
        "fluid_layer": {"thickness": {"background": 0.05}, "velocity": {"background": 0.1}},
    },
    "numerics": {"end_time": 1.0, "output_interval": 0.1},
    "gauges": {"interval": 0.01, "stations": [{"name": "g1", "x": 0.5}]},
}
DELETE = object()


def scene(**changes: Any) -> dict[str, Any]:
    """Base scene with ``changes``: keys are dotted paths (``__`` also accepted), DELETE removes."""
    d = copy.deepcopy(_BASE)
    for path, value in changes.items():
        keys: list[Any] = [int(k) if k.isdigit() else k for k in path.replace("__", ".").split(".")]
        node: Any = d
        for k in keys[:-1]:
            node = node[k]
        if value is DELETE:
            del node[keys[-1]]
        else:
            node[keys[-1]] = value
    return d


def errors_of(d: dict[str, Any]) -> list[str]:
    with pytest.raises(SceneError) as ei:
        parse_scene(d)
    err = ei.value
    assert str(err) == "\n".join(err.errors)
    assert all("\n" not in e for e in err.errors)
    return err.errors


def test_base_scene_is_valid():
    assert isinstance(parse_scene(scene()), Scene)


# (changes, expected location, fragments that must all appear in that error line)
BOUNDS = [
    ({"domain.cells": 1}, "domain.cells", ["greater than or equal to 2", "(got 1)"]),
    ({"domain.cells": 20_000_000}, "domain.cells", ["less than or equal to 10000000", "(got 20000000)"]),
    ({"domain.length": 0.0}, "domain.length", ["greater than 0", "(got 0.0)"]),
    ({"numerics.courant": 0}, "numerics.courant", ["greater than 0", "(got 0)"]),
    ({"numerics.courant": 1.5}, "numerics.courant", ["less than or equal to 1", "(got 1.5)"]),
    ({"numerics.limiter_theta": 2.5}, "numerics.limiter_theta", ["less than or equal to 2", "(got 2.5)"]),
    ({"numerics.limiter_theta": 0.5}, "numerics.limiter_theta",
     ["greater than or equal to 1", "or 'auto'", "(got 0.5)"]),
    ({"numerics.courant": "fast"}, "numerics.courant", ["'auto' or a number in (0, 1]", "(got 'fast')"]),
    ({"numerics.courant": "0.4"}, "numerics.courant", ["'auto' or a number in (0, 1]", "not a string",
                                                       "(got '0.4')"]),
    ({"numerics.limiter_theta": "Auto"}, "numerics.limiter_theta",
     ["'auto' or a number in [1, 2]", "(got 'Auto')"]),
    ({"numerics.limiter_theta": True}, "numerics.limiter_theta", ["not a boolean", "(got True)"]),
    ({"numerics.courant": None}, "numerics.courant", ["'auto' or a number in (0, 1]", "(got None)"]),
    ({"numerics.h_min": 0.5}, "numerics.h_min", ["less than or equal to 0.1", "(got 0.5)"]),
    ({"numerics.gravity": -9.81}, "numerics.gravity", ["greater than 0", "(got -9.81)"]),
    ({"numerics.end_time": 0}, "numerics.end_time", ["greater than 0", "(got 0)"]),
    ({"numerics.max_steps": 0}, "numerics.max_steps", ["greater than or equal to 1", "(got 0)"]),
    ({"numerics.time_integrator": "euler"}, "numerics.time_integrator", ["ssp_rk2", "(got 'euler')"]),
    ({"fluid.viscosity": -1.0}, "fluid.viscosity", ["greater than 0", "(got -1.0)"]),
    ({"fluid.density": 2e5}, "fluid.density", ["less than or equal to 100000", "(got 200000.0)"]),
    ({"fluid.manning_n": -0.1}, "fluid.manning_n", ["greater than or equal to 0", "(got -0.1)"]),
    ({"grains.diameter": 2.0}, "grains.diameter", ["less than or equal to 1", "(got 2.0)"]),
    ({"grains.volume_fraction": 0.8}, "grains.volume_fraction", ["less than or equal to 0.74", "(got 0.8)"]),
    ({"grains.rheology.friction_angle": 90}, "grains.rheology.friction_angle", ["less than 90", "(got 90)"]),
    (
        {"grains.rheology": {"kind": "mu_i", "mu1": 0.6, "mu2": 0.4}},
        "grains.rheology.mu2",
        ["greater than mu1 (0.6)", "(got 0.4)"],
    ),
    (
        {"grains.rheology": {"kind": "mu_i", "mu1": 0.4, "mu2": 0.6, "beta": 0}},
        "grains.rheology.beta",
        ["greater than 0", "(got 0)"],
    ),
    ({"grains.rheology": {"kind": "plastic"}}, "grains.rheology", ["'plastic'", "coulomb", "mu_i"]),
    ({"bed.inclination": 90.0}, "bed.inclination", ["less than 90", "(got 90.0)"]),
    ({"bed": {"kind": "segments", "segments": [], "arc_radius": 1.0}}, "bed.segments", ["at least 1", "(got [])"]),
    (
        {"bed": {"kind": "segments", "segments": [{"inclination": 10}], "arc_radius": 0.0}},
        "bed.arc_radius",
        ["greater than 0", "(got 0.0)"],
    ),
    (
        {"bed": {"kind": "table", "x": [0.0, 0.0], "inclination": [1.0, 2.0]}},
        "bed.x[1]",
        ["strictly increasing", "(got 0.0)"],
    ),
    (
        {"bed": {"kind": "table", "x": [0.0, 1.0], "inclination": [1.0]}},
        "bed.inclination",
        ["same length as x (2)", "(got 1)"],
    ),
    ({"domain.left": "periodic"}, "domain.right", ["'periodic'", "(got 'outflow')"]),
    ({"domain.right": "periodic"}, "domain.left", ["'periodic'", "(got 'wall')"]),
    ({"domain.left": "open"}, "domain.left", ["'wall', 'outflow' or 'periodic'", "(got 'open')"]),
    (
        {"numerics.output_interval": DELETE, "numerics.output_times": [0.0, 0.5, 1.5]},
        "numerics.output_times[2]",
        ["within [0, end_time=1.0]", "(got 1.5)"],
    ),
    (
        {"numerics.output_interval": DELETE, "numerics.output_times": [0.5, 0.2]},
        "numerics.output_times[1]",
        ["sorted", "(got 0.2)"],
    ),
    ({"numerics.output_times": [0.5]}, "numerics.output_times", ["not both", "(got [0.5])"]),
    ({"numerics.output_interval": 0}, "numerics.output_interval", ["greater than 0", "(got 0)"]),
    ({"gauges.stations.0.x": 1.5}, "gauges.stations[0].x", ["[-1, 1]", "(got 1.5)"]),
    ({"gauges.stations.0.name": "1st"}, "gauges.stations[0].name", ["pattern", "(got '1st')"]),
    (
        {"gauges.stations": [{"name": "a", "x": 0.0}, {"name": "a", "x": 0.1}]},
        "gauges.stations[1].name",
        ["duplicate", "(got 'a')"],
    ),
    ({"gauges.interval": 0}, "gauges.interval", ["greater than 0", "(got 0)"]),
    ({"gauges.stations": []}, "gauges.stations", ["at least 1", "(got [])"]),
    (
        {
            "initial.grain_layer.thickness": {
                "background": 0.1,
                "shapes": [{"kind": "box", "start": 0.0, "end": 0.5, "value": -0.2}],
            }
        },
        "initial.grain_layer.thickness",
        [">= 0", "minimum -0.1", "x = 0.05", "(got -0.1)"],
    ),
    (
        {"initial.fluid_layer.thickness.background": -0.01},
        "initial.fluid_layer.thickness",
        [">= 0", "minimum -0.01", "(got -0.01)"],
    ),
    (
        {"initial.grain_layer.thickness.shapes.0": {"kind": "box", "start": 0.5, "end": 0.0, "value": 1}},
        "initial.grain_layer.thickness.shapes[0].end",
        ["> start (0.5)", "(got 0.0)"],
    ),
    (
        {
            "initial.grain_layer.thickness.shapes.0": {
                "kind": "trapezoid",
                "start": 0,
                "top_start": 0.3,
                "top_end": 0.2,
                "end": 1,
                "value": 1,
            }
        },
        "initial.grain_layer.thickness.shapes[0].top_end",
        [">= top_start (0.3)", "(got 0.2)"],
    ),
    (
        {"initial.grain_layer.thickness.shapes.0": {"kind": "gaussian", "centre": 0, "width": -1, "amplitude": 1}},
        "initial.grain_layer.thickness.shapes[0].width",
        ["greater than 0", "(got -1)"],
    ),
    ({"grains": DELETE}, "grains", ["initial.grain_layer", "add a `grains:` section"]),
    ({"fluid": DELETE}, "fluid", ["initial.fluid_layer", "add a `fluid:` section"]),
    ({"initial": {}}, "initial", ["at least one"]),
    ({"domain.cells": "many"}, "domain.cells", ["valid integer", "(got 'many')"]),
    ({"domain.length": float("nan")}, "domain.length", ["finite", "(got nan)"]),
    ({"domain.length": DELETE}, "domain.length", ["required"]),
]


@pytest.mark.parametrize(
    ("changes", "loc", "fragments"), BOUNDS, ids=[b[1] + "-" + str(i) for i, b in enumerate(BOUNDS)]
)
def test_bound_violation_is_reported(changes, loc, fragments):
    errors = errors_of(scene(**changes))
    lines = [e for e in errors if e.startswith(loc + ":")]
    assert lines, f"no error located at {loc!r} in {errors}"
    line = lines[0]
    for fragment in fragments:
        assert fragment in line, f"{fragment!r} not in {line!r}"


def test_unknown_key_names_it_and_lists_allowed():
    errors = errors_of(scene(**{"domain.lenght": 1.0}))
    assert errors == ["domain.lenght: unknown field (got 1.0); allowed fields: length, cells, origin, left, right, geometry"]


def test_unknown_key_inside_discriminated_union_and_list():
    d = scene(
        bed={
            "kind": "segments",
            "arc_radius": 0.5,
            "segments": [{"end": 1.0, "inclination": 5, "slope": 2}, {"inclination": 0}],
        }
    )
    errors = errors_of(d)
    assert errors == ["bed.segments[0].slope: unknown field (got 2); allowed fields: end, inclination"]


def test_unknown_top_level_key():
    errors = errors_of(scene(solver={"x": 1}))
    assert len(errors) == 1
    assert errors[0].startswith("solver: unknown field")
    allowed = "title, description, domain, bed, fluid, grains, mixture, initial, numerics, gauges"
    assert f"allowed fields: {allowed}" in errors[0]


def test_a_refused_courant_or_theta_gives_one_error_line():
    # number or 'auto': one line naming the field, the value and both choices (not one per
    # member of the union)
    for field, value in (("courant", 1.5), ("courant", "x"), ("limiter_theta", 3)):
        (line,) = errors_of(scene(**{f"numerics.{field}": value}))
        assert line.startswith(f"numerics.{field}: ") and "'auto'" in line, line
    assert parse_scene(scene(**{"numerics.courant": "auto"})).numerics.courant == "auto"
    assert parse_scene(scene(**{"numerics.courant": 1})).numerics.courant == 1.0
    # the JSON Schema (graflow schema) gives both: the bounded number and 'auto'
    from graflow.schemas import scene_json_schema

    props = scene_json_schema()["$defs"]["Numerics"]["properties"]
    assert props["courant"]["anyOf"] == [{"exclusiveMinimum": 0.0, "maximum": 1.0, "type": "number"},
                                         {"const": "auto", "type": "string"}]
    assert props["limiter_theta"]["anyOf"][0] == {"minimum": 1.0, "maximum": 2.0, "type": "number"}
    assert props["courant"]["default"] == props["limiter_theta"]["default"] == "auto"


def test_several_problems_reported_together():
    errors = errors_of(scene(**{"domain.cells": 1, "numerics.courant": 0, "fluid.viscosity": -1}))
    assert {e.split(":")[0] for e in errors} == {"domain.cells", "numerics.courant", "fluid.viscosity"}


def test_only_last_segment_may_omit_end():
    d = scene(bed={"kind": "segments", "arc_radius": 0.1, "segments": [{"inclination": 5}, {"inclination": 0}]})
    (line,) = errors_of(d)
    assert line.startswith("bed.segments[0].end:") and "only the last segment" in line


def test_segment_ends_strictly_increasing():
    segs = [{"end": 1.0, "inclination": 5}, {"end": 1.0, "inclination": 0}, {"inclination": 3}]
    (line,) = errors_of(scene(bed={"kind": "segments", "arc_radius": 0.01, "segments": segs}))
    assert line.startswith("bed.segments[1].end:") and "strictly increasing" in line and "(got 1.0)" in line


def test_overlapping_arcs_rejected():
    # |Δζ| = 90° at each junction and R = 1 → half arcs of π/4 ≈ 0.785 m; junctions 1 m apart overlap
    segs = [{"end": 0.0, "inclination": 45}, {"end": 1.0, "inclination": -45}, {"inclination": 45}]
    (line,) = errors_of(scene(bed={"kind": "segments", "arc_radius": 1.0, "segments": segs}))
    assert line.startswith("bed.segments[1].end:") and "overlaps" in line
    segs[1]["end"] = 2.0  # 2 m apart: arcs just fit
    parse_scene(scene(bed={"kind": "segments", "arc_radius": 1.0, "segments": segs}))


def test_models_are_frozen_and_strict():
    s = parse_scene(scene())
    with pytest.raises(ValidationError, match="frozen"):
        s.domain.cells = 3  # type: ignore[misc]
    assert s.model_config["extra"] == "forbid"
