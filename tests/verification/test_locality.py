"""Locality and translation by whole cells: two identical releases far apart evolve as each
alone, bit for bit, on both paths.

A cell's update reads only its neighbours (two cells each way), so two bodies that have not
met do not interact; the scheme is the same in every cell, so a release shifted by whole
cells gives the shifted result; and two translated copies have the same largest wave speed,
so all three runs take the same time steps. What the check exercises: the kernels skip the
empty cells outside the occupied range (`stepper.occupied_range`,
`mixture_stepper._held_span_stack`, `_occupied_range`), which here is one range with an
empty gap in the middle, and every per-cell branch (regime switches, films, the batch solves
of the two-phase friction) must give the same bits wherever the cell sits. A range or batch
index that slipped would change or lose cells of one body. Measured: 0 difference in every
field (water with Manning and Coulomb grains with each face flux, the dense saturated
column). Asked: 1e-13 of each
field's largest value, not 0: a numba with Intel's SVML computes exp and pow of a
vectorised loop's lanes with other last bits than its scalar remainder, and where a body
sits in the occupied range decides which cells take which.
"""

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

from .conftest import ONE_MEDIUM, saturated_column

TOL = 1e-13  # of each field's largest value (module notes; measured 0)

MEDIA = {law: ONE_MEDIUM[law] for law in ("manning", "coulomb")}


def _one_medium(medium, starts, flux):
    layer, media = MEDIA[medium]
    return parse_scene({
        "domain": {"origin": 0.0, "length": 4.0, "cells": 400, "left": "wall", "right": "wall"},
        **media,
        "initial": {layer: {"thickness": {"background": 0.0, "shapes": [
            {"kind": "box", "start": a, "end": a + 0.4, "value": 0.1} for a in starts]}}},
        "numerics": {"end_time": 0.4, "output_times": [0.0, 0.2, 0.4], "flux": flux}})


def _two_phase(starts):
    d = saturated_column(0.0, 0.8, 400, starts[0], starts[0] + 0.04, end_time=0.3)
    d["initial"]["mixture_layer"]["thickness"]["shapes"] = [
        {"kind": "box", "start": a, "end": a + 0.04, "value": 0.06} for a in starts]
    return parse_scene(d)


def _assert_sum_of_parts(both, first, second):
    assert both.status == first.status == second.status == "completed"
    assert both.steps == first.steps == second.steps
    for name, values in both.fields.items():
        a, b = np.nan_to_num(first.fields[name]), np.nan_to_num(second.fields[name])
        # the bodies' supports are disjoint: sum the extensive fields, merge the others
        parts = np.maximum(a, b) if name.endswith("_fraction") else a + b
        scale = max(np.abs(parts).max(), 1e-300)
        assert np.abs(np.nan_to_num(values) - parts).max() <= TOL * scale, name


@pytest.mark.parametrize("medium", sorted(MEDIA))
def test_two_releases_of_one_medium_evolve_as_each_alone(medium, flux):
    _assert_sum_of_parts(run(_one_medium(medium, [1.0, 2.6], flux)),
                         run(_one_medium(medium, [1.0], flux)),
                         run(_one_medium(medium, [2.6], flux)))


def test_two_saturated_columns_evolve_as_each_alone():
    _assert_sum_of_parts(run(_two_phase([0.2, 0.52])), run(_two_phase([0.2])),
                         run(_two_phase([0.52])))
