"""A bed that moves along itself is a change of frame (Galilean invariance of `bed.velocity`).

Every source that depends on a velocity takes it relative to the bed: the basal friction of
each law and its stopping rule, Manning's friction of a fluid, the mixture's shear rate
γ̇ = 3|ū^s − u_b|/h^m and with it the dilatancy and the contact pressure; the drag and the
inter-layer friction take differences of layer velocities. So on a level periodic domain a
release started at u = U_b on a bed moving at U_b is the still-bed release translated:
h(x, t) = h_still(x − U_b t, t). A source that took an absolute velocity anywhere (one
branch of the friction, the stopping rule, γ̇) would leave a difference that does not fall
with the grid. This is what the rotating drum (`leonardi-2015-drum`) rests on.

On the fixed grid the two runs are two discretisations: the moving one crosses the cells,
the still one does not (its resting edges are held by the static-face rule). They agree to
the scheme's error, which at the fronts (kinks of h) is first order. U_b t is a whole number
of cells at every N, so the still run is compared shifted, cell for cell.

Tolerances and where they come from (relative L1 of the thickness, or of each phase's
equivalent thickness, at each output time; measured 2026-12-25):
* one medium (4 m periodic, a 0.1 m box on [1, 1.5] m, U_b = 0.5 m/s, t = 0.25, 0.5 s,
  N = 160 … 1280): Coulomb (δ = 20°) 1.34e-2, 6.84e-3, 3.47e-3, 1.78e-3 at t = 0.5 s; μ(I)
  1.43e-2 … 1.88e-3; water with Manning n = 0.03 1.28e-2 … 1.66e-3: fitted orders 0.95–1.04.
  The test asks for a monotone fall and a fitted order of 0.85 at each time;
* Coulomb grains that have stopped (t = 4 s) move with the bed: measured |u − U_b| = 0
  exactly in all 108 cells with h > h_min (N = 320; asked 1e-12, round-off of q/h);
* two phases (the dense saturated column of `saturated_column_dense.yaml`, 8 cm of it on
  [0.2, 0.28] m of a 0.8 m periodic flume, U_b = 0.2 m/s, t = 0.5, 1 s, N = 80 … 640):
  grains 2.73e-2, 1.23e-2, 5.76e-3, 2.67e-3 at t = 1 s (fitted orders 0.93 at t = 0.5 s,
  1.12 at 1 s; asked 0.85, as on one medium);
  fluid 9.4e-3, 5.5e-3, 4.6e-3, 2.3e-3, slower (at t = 0.5 s 6.2e-3 … 2.4e-3): what
  differs are the films of free water ahead of both fronts, 0.1–0.3 mm, whose fronts the
  scheme resolves at low order and moves at ±U_b across the grid in the moving run only.
  The test asks the fluid for a monotone fall to at most half its N = 80 value (measured
  2.5 and 4.1 times). ``h_min`` = 1e-6 m: with the default 1e-4 m the front films near h_min
  decide where free water forms, and the fluid difference stays at 8.6e-3 at N = 640 (grains
  4.9e-3), the dry threshold's error (docs/numerics.md, "The dry threshold").
"""

import numpy as np
import pytest

from graflow.schemas import parse_scene
from graflow.solver import run

from .conftest import ONE_MEDIUM, saturated_column
from .exact import observed_orders

MIN_ORDER_ONE_MEDIUM = 0.85
MIN_ORDER_TWO_PHASE_GRAINS = 0.85
REST_TOL = 1e-12  # m/s: stopped grains ride the bed to round-off

def _one_medium(law, cells, bed_velocity, end_time=0.5):
    layer, media = ONE_MEDIUM[law]
    box = {"background": 0.0, "shapes": [{"kind": "box", "start": 1.0, "end": 1.5,
                                          "value": 0.1}]}
    return parse_scene({
        "domain": {"origin": 0.0, "length": 4.0, "cells": cells, "left": "periodic",
                   "right": "periodic"},
        "bed": {"kind": "constant", "inclination": 0.0, "velocity": bed_velocity},
        **media,
        "initial": {layer: {"thickness": box, "velocity": {"background": bed_velocity}}},
        "numerics": {"end_time": end_time, "output_times": [0.0, end_time / 2, end_time]}})


def _two_phase(cells, bed_velocity, end_time=1.0):
    d = saturated_column(0.0, 0.8, cells, 0.2, 0.28, end_time=end_time,
                         boundaries=("periodic", "periodic"), h_min=1e-6)  # module notes
    d["bed"]["velocity"] = bed_velocity
    mixture = d["initial"]["mixture_layer"]
    mixture["grain_velocity"] = mixture["fluid_velocity"] = {"background": bed_velocity}
    return parse_scene(d)


def _phases(result):
    """Each phase's equivalent thickness (grains h^g φ^g + h^m φ^s, fluid h^f + h^m φ^f)."""
    f = result.fields
    hm = f["mixture_layer_thickness"]
    phi = np.nan_to_num(f["mixture_layer_solid_volume_fraction"])
    grains = f["grain_layer_thickness"] * np.nan_to_num(f["grain_layer_solid_volume_fraction"])
    return {"grains": grains + hm * phi, "fluid": f["fluid_layer_thickness"] + hm * (1.0 - phi)}


def _differences(moving, still, bed_velocity, length, cells):
    """Relative L1 of ``moving`` against ``still`` shifted by U_b t, at each output time
    after the first: {name: [...]} of the profile dicts."""
    dx = length / cells
    out = {}
    for name in moving[1]:
        rows = []
        for k, t in enumerate(moving[0][1:], start=1):
            shift = bed_velocity * t / dx
            assert abs(shift - round(shift)) < 1e-9, shift  # a whole number of cells
            ref = np.roll(still[1][name][k], int(round(shift)))
            rows.append(float(np.abs(moving[1][name][k] - ref).sum() / ref.sum()))
        out[name] = rows
    return out


def _ladder(build, resolutions, bed_velocity, length, profiles):
    errors = []
    for cells in resolutions:
        runs = []
        for u_b in (bed_velocity, 0.0):
            r = run(build(cells, u_b))
            assert r.status == "completed"
            runs.append((r.times, profiles(r)))
        errors.append(_differences(runs[0], runs[1], bed_velocity, length, cells))
    return {name: np.array([e[name] for e in errors]) for name in errors[0]}  # [N, time]


@pytest.mark.parametrize("law", sorted(ONE_MEDIUM))
def test_one_medium_on_a_moving_bed_is_the_still_run_translated(law, report):
    layer = ONE_MEDIUM[law][0]
    resolutions = (160, 320, 640, 1280)
    errors = _ladder(lambda n, u: _one_medium(law, n, u), resolutions, 0.5, 4.0,
                     lambda r: {"h": r.fields[f"{layer}_thickness"]})["h"]
    fits = [observed_orders(resolutions, errors[:, k])[1] for k in range(errors.shape[1])]
    report(f"moving_bed_{law}_L1", [[float(f"{e:.3g}") for e in row] for row in errors])
    report(f"moving_bed_{law}_orders", [round(float(f), 2) for f in fits])
    assert np.all(np.diff(errors, axis=0) < 0.0), errors
    assert min(fits) >= MIN_ORDER_ONE_MEDIUM, (fits, errors)


def test_stopped_coulomb_grains_ride_the_bed():
    r = run(_one_medium("coulomb", 320, 0.5, end_time=4.0))
    h, u = r.fields["grain_layer_thickness"][-1], r.fields["grain_layer_velocity"][-1]
    held = h > 1e-4
    assert held.sum() > 20  # a deposit, not a film
    assert np.abs(u[held] - 0.5).max() <= REST_TOL


def test_two_phases_on_a_moving_bed_are_the_still_run_translated(report):
    resolutions = (80, 160, 320, 640)
    errors = _ladder(_two_phase, resolutions, 0.2, 0.8, _phases)
    grains, fluid = errors["grains"], errors["fluid"]
    fits = [observed_orders(resolutions, grains[:, k])[1] for k in range(grains.shape[1])]
    report("moving_bed_two_phase_grains_L1", [[float(f"{e:.3g}") for e in row]
                                              for row in grains])
    report("moving_bed_two_phase_fluid_L1", [[float(f"{e:.3g}") for e in row]
                                             for row in fluid])
    report("moving_bed_two_phase_grain_orders", [round(float(f), 2) for f in fits])
    assert np.all(np.diff(grains, axis=0) < 0.0), grains
    assert min(fits) >= MIN_ORDER_TWO_PHASE_GRAINS, (fits, grains)
    assert np.all(np.diff(fluid, axis=0) < 0.0), fluid
    assert np.all(fluid[-1] <= 0.5 * fluid[0]), fluid
