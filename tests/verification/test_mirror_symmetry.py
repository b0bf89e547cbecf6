"""Mirror symmetry: a release symmetric about x = 0 on a symmetric bed between walls stays
symmetric, h(x) = h(−x) and u(x) = −u(−x), on both paths.

The equations are invariant under x → −x, u → −u, and so is the scheme as written: the
central-upwind flux of a face is the same expression seen from either side (a⁺ ↔ −a⁻), the
limiter is symmetric in its two slopes, the bed terms take ζ(−x) = −ζ(x). A one-sided slip
(an index offset in a reconstruction or a ghost fill, a limiter that favours one neighbour,
a source evaluated at the wrong face) breaks it at the size of the scheme's error, not of
round-off.

Set-up: a 0.1 m box on [−0.3, 0.3] m of water with Manning n = 0.03, of Coulomb grains
(δ = 20°), of μ(I) grains, 200 cells of [−1, 1] m, t = 0.6 s, with each face flux; the dense and the loose
saturated columns of `saturated_column_dense.yaml` (φ^s0 0.6, 0.55), 8 cm wide, 200 cells of
[−0.35, 0.35] m, t = 0.5 s; each on a level bed and in a valley whose inclination goes
linearly from −10° to 10° (a table bed); checked halfway and at the end. Tolerance: the
largest |f(x) ∓ f(−x)| of each thickness and velocity over the field's largest |f|, measured 0 … 5.2e-15 on one medium
with the central-upwind flux and 0 … 2.0e-14 with the low-dissipation one (0 on the level
bed with both), and 9.9e-14 … 8.4e-13 on two phases (round-off of a few hundred steps,
which a dilating mixture amplifies, docs/two-phase.md Section 6; the stiff sources' Newton
iterations end on bits that depend on the order of operations); the test allows 1e-11.
"""

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

from .conftest import ONE_MEDIUM, saturated_column

TOL = 1e-11

MEDIA = ONE_MEDIUM


def _bed(half_length, valley):
    if not valley:
        return {"kind": "constant", "inclination": 0.0}
    return {"kind": "table", "x": [-half_length, 0.0, half_length],
            "inclination": [-10.0, 0.0, 10.0]}


def _asymmetry(result):
    """Largest relative mirror defect of every thickness and velocity over the output times
    (a field that is 0 at a time, grains at rest, counts where it is not)."""
    out = {}
    for name, values in result.fields.items():
        if not name.endswith(("_thickness", "_velocity")):
            continue
        sign = -1.0 if name.endswith("_velocity") else 1.0
        for f in values[1:]:
            scale = np.nanmax(np.abs(f))
            if scale > 0.0:
                defect = float(np.nanmax(np.abs(f - sign * f[::-1])) / scale)
                out[name] = max(out.get(name, 0.0), defect)
    return out


@pytest.mark.parametrize("valley", [False, True], ids=["level", "valley"])
@pytest.mark.parametrize("medium", sorted(MEDIA))
def test_one_medium_stays_mirror_symmetric(medium, valley, flux, report):
    layer, media = MEDIA[medium]
    r = run(parse_scene({
        "domain": {"origin": -1.0, "length": 2.0, "cells": 200, "left": "wall",
                   "right": "wall"},
        "bed": _bed(1.0, valley), **media,
        "initial": {layer: {"thickness": {"background": 0.0, "shapes": [
            {"kind": "box", "start": -0.3, "end": 0.3, "value": 0.1}]}}},
        "numerics": {"end_time": 0.6, "output_times": [0.0, 0.3, 0.6], "flux": flux}}))
    assert r.status == "completed"
    defects = _asymmetry(r)
    assert set(defects) == {f"{layer}_thickness", f"{layer}_velocity"}
    report(f"mirror_defect_{medium}_{'valley' if valley else 'level'}_{flux}",
           float(f"{max(defects.values()):.2g}"))
    assert max(defects.values()) <= TOL, defects


@pytest.mark.parametrize("valley", [False, True], ids=["level", "valley"])
@pytest.mark.parametrize("phi_s0", [0.6, 0.55], ids=["dense", "loose"])
def test_two_phases_stay_mirror_symmetric(phi_s0, valley, report):
    d = saturated_column(-0.35, 0.7, 200, -0.04, 0.04, phi_s0=phi_s0)
    d["bed"] = _bed(0.35, valley)
    r = run(parse_scene(d))
    assert r.status == "completed"
    defects = _asymmetry(r)
    assert "mixture_layer_thickness" in defects and "grain_layer_thickness" in defects
    report(f"mirror_defect_two_phase_{phi_s0}_{'valley' if valley else 'level'}",
           float(f"{max(defects.values()):.2g}"))
    assert max(defects.values()) <= TOL, defects
