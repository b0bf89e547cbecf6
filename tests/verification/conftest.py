"""Scene builders shared by the verification tests."""

import copy
import json
from pathlib import Path

import pytest
import yaml

from graflow.schemas import parse_scene

REPO = Path(__file__).resolve().parents[2]


def _merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def fluid_scene(cells, thickness, end_time, velocity=None, **sections):
    """A pure-fluid scene: ``thickness``/``velocity`` are Profile mappings."""
    base = {
        "domain": {"origin": -1.0, "length": 2.0, "cells": cells, "left": "outflow",
                   "right": "outflow"},
        "fluid": {},
        "initial": {"fluid_layer": {"thickness": thickness,
                                    "velocity": velocity or {}}},
        "numerics": {"end_time": end_time},
    }
    return parse_scene(_merge(base, sections))


def grain_scene(cells, thickness, end_time, rheology, velocity=None, **sections):
    """A pure-grain scene (d = 1 mm, φ^g = 0.6 unless overridden)."""
    base = {
        "domain": {"origin": -1.0, "length": 2.0, "cells": cells, "left": "outflow",
                   "right": "outflow"},
        "grains": {"diameter": 1e-3, "density": 2500.0, "volume_fraction": 0.6,
                   "rheology": rheology},
        "initial": {"grain_layer": {"thickness": thickness, "velocity": velocity or {}}},
        "numerics": {"end_time": end_time},
    }
    return parse_scene(_merge(base, sections))


#: the single-medium materials of the invariance tests: law → (layer, scene sections): water
#: with Manning n = 0.03, Coulomb grains (δ = 20°), μ(I) grains (the chute example's μ1, μ2)
ONE_MEDIUM = {
    "manning": ("fluid_layer", {"fluid": {"manning_n": 0.03}}),
    "coulomb": ("grain_layer", {"grains": {"diameter": 1e-3, "rheology": {
        "kind": "coulomb", "friction_angle": 20.0}}}),
    "mu_i": ("grain_layer", {"grains": {"diameter": 1e-3, "rheology": {
        "kind": "mu_i", "mu1": 0.381863, "mu2": 0.643468}}}),
}


def saturated_column(origin, length, cells, start, end, height=0.06, phi_s0=0.6,
                     end_time=0.5, times=2, boundaries=("wall", "wall"), **numerics):
    """The saturated column of ``experiments/scenes/saturated_column_dense.yaml`` (2.5 mm
    grains, the closures of Table 2, every default written out) as a scene mapping on another
    domain: a box of mixture of ``height`` on [start, end] with solid fraction ``phi_s0``, no
    gauges, output at ``times`` equal steps up to ``end_time`` (and 0), ``numerics`` added."""
    d = yaml.safe_load((REPO / "experiments" / "scenes" / "saturated_column_dense.yaml")
                       .read_text())
    d.pop("gauges")
    d = json.loads(parse_scene(d).to_json())
    d["domain"].update(origin=origin, length=length, cells=cells, left=boundaries[0],
                       right=boundaries[1])
    mixture = d["initial"]["mixture_layer"]
    mixture["thickness"] = {"background": 0.0, "shapes": [
        {"kind": "box", "start": start, "end": end, "value": height}]}
    mixture["solid_volume_fraction"] = {"background": phi_s0}
    d["numerics"].update(end_time=end_time, output_interval=None,
                         output_times=[end_time * k / times for k in range(times + 1)],
                         **numerics)
    return d


# numerics.flux options of the single-medium kernels: every single-medium verification test
# takes the ``flux`` fixture and runs with each
FLUXES = ("central_upwind", "low_dissipation_central_upwind")


@pytest.fixture(params=FLUXES, ids=("cu", "ldcu"))
def flux(request):
    """A face flux of the single-medium paths (numerics.flux), each in turn."""
    return request.param


@pytest.fixture
def report(record_property, capsys):
    """Record a measured figure in the JUnit properties and print it (pytest -s / -rP)."""

    def _report(name, value):
        record_property(name, value)
        with capsys.disabled():
            print(f"\n[verification] {name} = {value}")

    return _report
