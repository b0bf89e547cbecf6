"""The pore pressure written out is the one the step used (graflow.numerics.mixture_sources.
bed_pressure): a mixture film thinner than a grain does not dilate (dilatancy_active;
docs/two-phase.md, Section 4), so its friction takes the buoyant weight alone and its
reported p_e is 0, while a mixture thicker than a grain, sheared, reports the Darcy p_e of
Eq. 80. Before, the diagnostics evaluated Eq. 80 in the films too: the fast drum reported a
suction 56 times the overburden in a 2 mm film under 6 mm grains that the step never applied."""

import copy
import importlib

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

_study = importlib.import_module("dt_convergence")  # workflows/dt_convergence.py (tests/conftest.py)


def _column(thickness):
    # the dense saturated column of 8 mm grains, `thickness` high, 0.05 s of its collapse
    data = copy.deepcopy(_study.column("dense", 8e-3, 140, 0.05))
    data["initial"]["mixture_layer"]["thickness"]["shapes"][0]["value"] = thickness
    return run(parse_scene(data))


@pytest.mark.parametrize("thickness", [4e-3, 7e-3])
def test_a_film_thinner_than_a_grain_reports_no_excess_pore_pressure(thickness):
    r = _column(thickness)
    hm = np.nan_to_num(np.asarray(r.fields["mixture_layer_thickness"], float))
    pe = np.asarray(r.fields["basal_excess_pore_pressure"], float)
    assert hm.max() <= 8e-3  # every mixture cell thinner than the 8 mm grains
    assert np.all(pe == 0.0)


def test_a_column_thicker_than_a_grain_reports_its_pore_pressure():
    r = _column(0.06)
    pe = np.asarray(r.fields["basal_excess_pore_pressure"], float)
    assert np.nanmin(pe) < -1.0  # a dilating dense column under suction (Eq. 80), in Pa
