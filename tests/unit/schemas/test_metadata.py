"""Meta-tests: every field of every model reachable from Scene is documented."""

from __future__ import annotations

import types
import typing

import pytest
from pydantic import BaseModel

import graflow.schemas as schemas
from graflow.schemas import Scene, scene_json_schema

UDUNITS = {"m", "s", "kg m-3", "Pa s", "s m-1/3", "degree", "m s-2", "1", "m s-1"}
NON_QUANTITY = ""  # names, kinds, sub-models
INHERITED = "inherited"  # generic Profile values: unit of the profiled quantity
PROFILE_FAMILY = {"Profile", "ProfileTable", "Box", "Trapezoid", "Ramp", "Gaussian"}


def _models_in(tp) -> list[type[BaseModel]]:
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return [tp]
    return [m for arg in typing.get_args(tp) for m in _models_in(arg)]


def _is_numeric(tp) -> bool:
    while typing.get_origin(tp) is typing.Annotated:  # Real, Count (strict numbers)
        tp = typing.get_args(tp)[0]
    if tp in (int, float):
        return True
    origin = typing.get_origin(tp)
    if origin in (list, typing.Union, types.UnionType):
        # a number or 'auto' (numerics.courant, limiter_theta: resolved by path) is a number
        args = [a for a in typing.get_args(tp)
                if a is not type(None) and a != typing.Literal["auto"]]
        return bool(args) and all(_is_numeric(a) for a in args)
    return False


def reachable_models() -> list[type[BaseModel]]:
    seen: dict[str, type[BaseModel]] = {}
    todo = [Scene]
    while todo:
        model = todo.pop()
        if model.__name__ in seen:
            continue
        seen[model.__name__] = model
        for field in model.model_fields.values():
            todo.extend(_models_in(field.annotation))
    return list(seen.values())


MODELS = reachable_models()


def test_walk_finds_all_models():
    names = {m.__name__ for m in MODELS}
    expected = {
        "Scene", "Domain", "ConstantBed", "SegmentedBed", "BedSegment", "TableBed", "Fluid", "Grains",
        "CoulombRheology", "MuIRheology", "InitialState", "LayerInitial", "Profile", "ProfileTable",
        "Box", "Trapezoid", "Ramp", "Gaussian", "Numerics", "Gauges", "Station",
        "Mixture", "MuIvRheology", "MixtureInitial",
    }  # fmt: skip
    assert expected <= names


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.__name__)
def test_every_field_documented_with_units(model: type[BaseModel]):
    assert model.__doc__ and model.__doc__.strip()
    assert model.model_config.get("extra") == "forbid" and model.model_config.get("frozen") is True
    for name, field in model.model_fields.items():
        where = f"{model.__name__}.{name}"
        assert field.description and field.description.strip(), f"{where} has no description"
        extra = field.json_schema_extra
        assert isinstance(extra, dict) and "units" in extra, f"{where} has no units"
        units = extra["units"]
        if field.annotation is schemas.Profile:  # a profiled quantity: the unit lives here
            assert units in UDUNITS, f"{where}: profile field with units {units!r}"
        elif _is_numeric(field.annotation):
            allowed = UDUNITS | ({INHERITED} if model.__name__ in PROFILE_FAMILY else set())
            assert units in allowed, f"{where}: numeric field with units {units!r}"
        else:
            assert units == NON_QUANTITY, f"{where}: non-numeric field should have units '' (got {units!r})"
        if "symbol" in extra:
            assert isinstance(extra["symbol"], str) and extra["symbol"]


def test_angles_are_degrees_and_have_symbols():
    for model, field in [
        (schemas.ConstantBed, "inclination_deg"),
        (schemas.BedSegment, "inclination"),
        (schemas.TableBed, "inclination_deg"),
        (schemas.CoulombRheology, "friction_angle"),
    ]:
        extra = model.model_fields[field].json_schema_extra
        assert extra["units"] == "degree" and extra["symbol"] in ("ζ", "δ")
        assert "degree" in model.model_fields[field].description


def test_layer_profiles_carry_real_units():
    fields = schemas.LayerInitial.model_fields
    assert fields["thickness"].json_schema_extra["units"] == "m"
    assert fields["velocity"].json_schema_extra["units"] == "m s-1"
    fields = schemas.MixtureInitial.model_fields
    expected = {"thickness": ("m", "h^m"), "solid_volume_fraction": ("1", "φ^s"),
                "grain_velocity": ("m s-1", "ū^s"), "fluid_velocity": ("m s-1", "ū^f")}
    assert set(fields) == set(expected)
    for name, (units, symbol) in expected.items():
        extra = fields[name].json_schema_extra
        assert (extra["units"], extra["symbol"]) == (units, symbol), name


def test_mixture_fields_units_and_symbols():
    expected = {"critical_volume_fraction": "φ^c", "k2": "K2", "k3": "K3", "k4": "K4",
                "max_volume_fraction": "φ_max"}
    fields = schemas.Mixture.model_fields
    for name, symbol in expected.items():
        assert fields[name].json_schema_extra == {"units": "1", "symbol": symbol}, name
    assert fields["dilatancy"].json_schema_extra["units"] == ""
    assert fields["rheology"].json_schema_extra["units"] == ""
    for name, symbol in {"mu1": "μ1^s", "mu2": "μ2^s", "i0": "I0^s"}.items():
        assert schemas.MuIvRheology.model_fields[name].json_schema_extra == {"units": "1", "symbol": symbol}
    assert "grains.rheology" in schemas.Mixture.__doc__  # the interface friction of the under-saturated regime


def test_json_schema_exposes_units_and_descriptions():
    schema = scene_json_schema()
    defs = schema["$defs"]
    assert defs["Domain"]["properties"]["cells"]["units"] == "1"
    assert defs["Domain"]["properties"]["cells"]["minimum"] == 2
    assert defs["Fluid"]["properties"]["viscosity"]["units"] == "Pa s"
    assert defs["ConstantBed"]["properties"]["inclination"]["symbol"] == "ζ"
    assert defs["MuIRheology"]["properties"]["length_scale"]["symbol"] == "𝓛"
    assert defs["Mixture"]["properties"]["critical_volume_fraction"]["exclusiveMaximum"] == 0.74
    assert defs["Mixture"]["properties"]["max_volume_fraction"]["maximum"] == 0.74
    assert defs["MuIvRheology"]["properties"]["i0"]["default"] == 0.005
    assert set(defs["Mixture"]["properties"]["rheology"]["discriminator"]["mapping"]) == {"coulomb", "mu_iv"}
    for name, d in defs.items():
        for prop, spec in d.get("properties", {}).items():
            assert spec.get("description"), f"{name}.{prop}"
            assert "units" in spec, f"{name}.{prop}"


def test_public_names_exported():
    for name in [
        "Scene", "Domain", "Bed", "ConstantBed", "SegmentedBed", "BedSegment", "TableBed", "Fluid", "Grains",
        "CoulombRheology", "MuIRheology", "InitialState", "LayerInitial", "Profile", "ProfileTable", "Shape",
        "Box", "Trapezoid", "Ramp", "Gaussian", "Numerics", "Gauges", "Station",
        "Mixture", "MixtureInitial", "MixtureRheology", "MuIvRheology",
        "load_scene", "parse_scene", "SceneError", "scene_json_schema",
    ]:  # fmt: skip
        assert hasattr(schemas, name) and name in schemas.__all__, name
