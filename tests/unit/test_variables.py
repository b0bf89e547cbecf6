"""graflow.variables: the one metadata table."""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import cf_units
import pytest

from graflow import result as result_mod
import numpy as np

from graflow.variables import FLOW_REGIMES, LAYERS, TX, VARIABLES, VariableSpec, markdown_table

DOC = Path(__file__).resolve().parents[2] / "docs" / "output-format.md"
#: standard names graflow may use: those the CF standard-name table really has and fit
ALLOWED_STANDARD_NAMES = {"time"}


@pytest.mark.parametrize("name", list(VARIABLES))
def test_every_spec_is_complete(name):
    spec = VARIABLES[name]
    assert spec.name == name
    assert spec.long_name
    assert spec.dims
    if spec.units:
        cf_units.Unit(spec.units)  # a valid UDUNITS string
    else:  # only string labels and flags lack units
        attrs = dict(spec.attrs)
        assert attrs.get("cf_role") == "timeseries_id" or "flag_meanings" in attrs
    assert spec.standard_name is None or spec.standard_name in ALLOWED_STANDARD_NAMES
    assert spec.location in {"cell", "station", "time"}


def test_spec_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        VARIABLES["x"].units = "km"  # type: ignore[misc]


def test_time_units_are_cf_time_units():
    for name in ("time", "gauge_time"):
        unit = cf_units.Unit(VARIABLES[name].units)
        assert unit.is_time_reference()
        assert unit.convert(1.0, cf_units.Unit("s since 1970-01-01")) == 1.0


def test_static_fields_match_the_run_result():
    fields = {f.name for f in dataclasses.fields(result_mod.RunResult)}
    static = [n for n, s in VARIABLES.items() if s.dims == ("x",) and n != "x"]
    assert static and set(static) <= fields


def test_every_layer_has_a_thickness_and_top_surfaces():
    for layer in LAYERS:
        assert VARIABLES[layer.thickness].units == "m"
        for what in ("horizontal_position", "elevation"):
            assert VARIABLES[f"{layer.name}_top_{what}"].dims == ("time", "x")


def test_cf_attrs_only_hold_set_values():
    spec = VariableSpec("q", "1", "a quantity", ("x",))
    assert spec.cf_attrs() == {"long_name": "a quantity", "units": "1"}
    assert VARIABLES["time"].cf_attrs()["standard_name"] == "time"
    assert VARIABLES["x"].cf_attrs()["axis"] == "X"


def test_docs_output_format_is_generated_from_the_table():
    assert DOC.read_text(encoding="utf-8") == markdown_table(), (
        "docs/output-format.md is stale: run `graflow variables --markdown > "
        "docs/output-format.md`")


def test_markdown_table_lists_every_variable():
    text = markdown_table()
    for name in VARIABLES:
        assert f"| `{name}` |" in text
    assert inspect.getdoc(markdown_table)


def test_layers_stack_mixture_first():
    assert [(lay.name, lay.thickness, lay.symbol) for lay in LAYERS] == [
        ("mixture_layer", "mixture_layer_thickness", "h^m"),
        ("grain_layer", "grain_layer_thickness", "h^g"),
        ("fluid_layer", "fluid_layer_thickness", "h^pf"),
    ]
    assert "h^m + h^g + h^pf" in VARIABLES["free_surface_elevation"].description


@pytest.mark.parametrize(("name", "units", "symbol"), [
    ("mixture_layer_thickness", "m", "h^m"),
    ("mixture_layer_solid_volume_fraction", "1", "φ^s"),
    ("mixture_layer_grain_velocity", "m s-1", "ū^s"),
    ("mixture_layer_fluid_velocity", "m s-1", "ū^f"),
    ("basal_excess_pore_pressure", "Pa", "p_e"),
    ("basal_particle_pressure", "Pa", "p_b^p"),
])
def test_mixture_rows(name, units, symbol):
    spec = VARIABLES[name]
    assert (spec.units, spec.symbol, spec.dims, spec.dtype) == (units, symbol, TX, "float64")
    assert spec.long_name and spec.description


def test_flow_regime_is_a_cf_flag_variable():
    spec = VARIABLES["flow_regime"]
    assert FLOW_REGIMES == ("empty", "pure_grains", "pure_fluid", "saturated_mixture",
                            "under_saturated", "over_saturated")
    assert (spec.units, spec.dtype, spec.dims) == ("", "int8", TX)
    assert spec.long_name == "flow regime of the cell (Section 3.1, Figure 3)"
    attrs = spec.cf_attrs()
    assert "units" not in attrs
    assert attrs["flag_values"].dtype == np.int8
    np.testing.assert_array_equal(attrs["flag_values"], [0, 1, 2, 3, 4, 5])
    assert attrs["flag_meanings"] == " ".join(FLOW_REGIMES)
    assert len(attrs["flag_meanings"].split()) == len(attrs["flag_values"])


def test_coordinates_name_existing_variables_of_the_same_dims_or_fewer():
    from graflow.variables import AUXILIARY_COORDINATES

    assert set(AUXILIARY_COORDINATES) == {
        "bed_horizontal_position", "bed_elevation", "free_surface_horizontal_position",
        *(f"{lay.name}_top_horizontal_position" for lay in LAYERS)}
    for name, spec in VARIABLES.items():
        for c in spec.coordinates.split():
            assert set(VARIABLES[c].dims) <= set(spec.dims), (name, c)
        over_x = "x" in spec.dims and name != "x" and name not in AUXILIARY_COORDINATES
        assert bool(spec.coordinates) == (over_x or name == "bed_elevation"), name
    for name in [n for n in VARIABLES if n.endswith("_elevation")]:
        assert VARIABLES[name].coordinates == name.replace("_elevation", "_horizontal_position")
        assert dict(VARIABLES[name].attrs)["positive"] == "up"
