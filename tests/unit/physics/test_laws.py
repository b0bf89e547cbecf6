"""The friction-law registry (graflow.physics.laws): every law has a schema entry, a
verification test and is reachable from every path that plays its roles; an unregistered
kind fails at bind time with a clear message; the kernels return NaN for an unknown code."""

import math
import typing
from pathlib import Path
from types import SimpleNamespace

import pytest

from graflow import two_phase
from graflow.numerics import mixture_params as MP
from graflow.numerics import stepper
from graflow.numerics.mixture_sources import _grain_friction
from graflow.physics import laws
from graflow.physics.laws import (FLUID_BED, FRICTION_LAWS, GRAIN_BED, INTERFACE, MIXTURE_BED,
                                  UnknownFrictionLawError, bind_friction, laws_for)
from graflow.schemas import parse_scene
from graflow.schemas.media import Fluid, Rheology
from graflow.schemas.mixture import MixtureRheology
from graflow.solver import grain_law, select_path

ROOT = Path(__file__).resolve().parents[3]


def _schema_models(union) -> dict[str, type]:
    """kind → pydantic model of a discriminated rheology union."""
    members = typing.get_args(typing.get_args(union)[0])
    return {m.model_fields["kind"].default: m for m in members}


SCHEMA = {GRAIN_BED: _schema_models(Rheology), INTERFACE: _schema_models(Rheology),
          MIXTURE_BED: _schema_models(MixtureRheology)}


def test_codes_are_unique_and_every_role_has_a_law():
    assert len({law.code for law in FRICTION_LAWS.values()}) == len(FRICTION_LAWS)
    for role in laws.ROLES:
        assert laws_for(role), role


@pytest.mark.parametrize("role", [GRAIN_BED, INTERFACE, MIXTURE_BED])
def test_the_schema_offers_exactly_the_registered_laws_of_each_role(role):
    assert set(SCHEMA[role]) == set(laws_for(role))


@pytest.mark.parametrize("kind", sorted(FRICTION_LAWS))
def test_every_law_has_its_schema_fields_and_a_verification_test(kind):
    law = FRICTION_LAWS[kind]
    for role in law.roles:
        model = Fluid if role == FLUID_BED else SCHEMA[role][kind]
        for name in law.schema_fields:
            assert name in model.model_fields, (kind, role, name)
            extra = model.model_fields[name].json_schema_extra or {}
            assert "units" in extra, (kind, name)
    test_file = ROOT / law.verification
    assert test_file.is_file(), law.verification
    if law.velocity is not None:  # the test exercises the law's friction step
        assert law.velocity.__name__ in test_file.read_text(), (kind, law.verification)
    for par in law.parameters:
        assert par.units and par.meaning, (kind, par)


def _scene(grains=None, mixture=None, fluid_n=None):
    data = {"title": "law", "domain": {"origin": 0.0, "length": 1.0, "cells": 10},
            "numerics": {"end_time": 0.01}}
    if fluid_n is not None:
        data["fluid"] = {"manning_n": fluid_n}
        data["initial"] = {"fluid_layer": {"thickness": {"background": 0.1}}}
    if grains is not None:
        data["grains"] = {"diameter": 1e-3, "rheology": grains}
        data["initial"] = {"grain_layer": {"thickness": {"background": 0.1}}}
    if mixture is not None:
        data.setdefault("grains", {"diameter": 1e-3, "rheology": {"kind": "coulomb",
                                                                  "friction_angle": 30.0}})
        data["mixture"] = {"rheology": mixture}
        data["fluid"] = {}
        data["initial"] = {"mixture_layer": {"thickness": {"background": 0.1},
                                             "solid_volume_fraction": {"background": 0.55}}}
    return parse_scene(data)


GRAIN_RHEOLOGIES = {"coulomb": {"kind": "coulomb", "friction_angle": 25.0},
                    "mu_i": {"kind": "mu_i", "mu1": 0.38, "mu2": 0.64}}
MIXTURE_RHEOLOGIES = {"coulomb": {"kind": "coulomb", "friction_angle": 25.0},
                      "mu_iv": {"kind": "mu_iv", "mu1": 0.32, "mu2": 0.7, "i0": 0.005}}


@pytest.mark.parametrize("kind", laws_for(GRAIN_BED))
def test_grain_laws_reach_both_paths(kind):
    scene = _scene(grains=GRAIN_RHEOLOGIES[kind])
    code = FRICTION_LAWS[kind].code
    assert select_path(scene).law == code  # single-medium pure grains
    assert grain_law(scene)[0] == code
    assert two_phase.parameters(scene)[MP.GRAIN_LAW] == code  # grain layer, interface


@pytest.mark.parametrize("kind", laws_for(MIXTURE_BED))
def test_mixture_laws_reach_the_two_phase_path(kind):
    scene = _scene(mixture=MIXTURE_RHEOLOGIES[kind])
    assert two_phase.parameters(scene)[MP.MIX_LAW] == FRICTION_LAWS[kind].code


@pytest.mark.parametrize("n, kind", [(0.0, "none"), (0.02, "manning")])
def test_fluid_bed_law_follows_the_manning_n(n, kind):
    scene = _scene(fluid_n=n)
    assert select_path(scene).law == FRICTION_LAWS[kind].code


def test_bound_parameters_are_those_the_kernels_read():
    code, params = bind_friction(GRAIN_BED, SimpleNamespace(kind="coulomb",
                                                            friction_angle=45.0))
    assert code == laws.COULOMB and params == pytest.approx((1.0,), rel=1e-15)
    mu = _scene(mixture=MIXTURE_RHEOLOGIES["mu_iv"]).mixture.rheology
    assert bind_friction(MIXTURE_BED, mu) == (laws.MU_IV, (0.32, 0.7, 0.005))
    assert len(FRICTION_LAWS["mu_i"].parameters) == 5


@pytest.mark.parametrize("role, kind", [(MIXTURE_BED, "mu_i"), (GRAIN_BED, "mu_iv"),
                                        (GRAIN_BED, "bingham"), (INTERFACE, None)])
def test_an_unregistered_kind_fails_at_bind_time_naming_role_and_allowed(role, kind):
    with pytest.raises(UnknownFrictionLawError) as err:
        bind_friction(role, SimpleNamespace(kind=kind))
    message = str(err.value)
    assert role in message and repr(kind) in message
    for allowed in laws_for(role):
        assert allowed in message


def test_an_unknown_code_gives_nan_in_the_kernels_never_another_law():
    p = MP.MixtureParameters(*[0.0] * MP.N_PARAMS)
    assert math.isnan(_grain_friction(99, 1.0, 0.1, 1e-3, 9.81, p, 1.0))
    from graflow.numerics.records import LayerFriction

    unknown = LayerFriction(99, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert math.isnan(stepper._friction(unknown, 1.0, 0.1, 1e-3, 9.81, 1e-6))
    # the registered codes still act
    assert _grain_friction(laws.COULOMB, 1.0, 0.1, 1e-3, 9.81, p, 1.0) == 1.0  # tanδ = 0
