"""Compile-time choices of the single-medium kernels (issue 17, item 3): the class of a record
(graflow.numerics.records) selects the friction law's loop, the face flux and, on a plain bed,
the plain reconstruction, so that a run compiles only what its scene uses.

Checked here: the binding picks the classes a scene needs; the numpy scan that decides a
plain bed agrees with the kernels' own scan (``bed_coefficients``); a run with the
specialised records gives bit for bit the numbers of the same run with the generic records
(which select at run time among everything, as before); and the classes keep the unused
code out of a cold compile (a fresh process with an empty numba cache)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graflow.numerics import layer_loop, stepper
from graflow.numerics.boundary import NG
from graflow.numerics.records import (BedGeometry, CentralUpwindFlux, CoulombFriction,
                                      LayerFriction, LowDissipationFlux, MuIFriction,
                                      NoFriction, PlainBed)
from graflow.numerics.well_balance import N_WB, bed_coefficients, is_plain_bed
from graflow.schemas.loading import load_scene
from graflow.solver import stepper_for

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "experiments" / "scenes"
G = 9.81


def _bed(angles_deg):
    """(gs_c, gc_e) of cells with the given inclinations (ghosts included), faces averaged."""
    z = np.radians(np.asarray(angles_deg, dtype=float))
    gs_c = G * np.sin(z)
    ze = np.concatenate([[z[0]], 0.5 * (z[:-1] + z[1:]), [z[-1]]])
    return gs_c, G * np.cos(ze)


BEDS = {
    "horizontal": [0.0] * 12,
    "constant 30 degree": [30.0] * 12,
    "constant -10 degree": [-10.0] * 12,
    "arc 30 to 0 degree": [30.0] * 5 + [20.0, 10.0] + [0.0] * 5,
    "one kink": [0.0] * 6 + [5.0] * 6,
}


@pytest.mark.parametrize("fluid", [True, False])
@pytest.mark.parametrize("name", list(BEDS))
def test_the_plain_bed_scan_agrees_with_the_kernels(name, fluid):
    gs_c, gc_e = _bed(BEDS[name])
    wb = np.zeros((N_WB, gs_c.size))
    var_idx = np.zeros(gs_c.size, dtype=np.int64)
    n_var, sloped = bed_coefficients(gs_c, gc_e, 0.1, fluid, wb, var_idx)
    kernel_plain = n_var == 0 and not (sloped and fluid)
    assert is_plain_bed(gs_c, gc_e, fluid) == kernel_plain
    # the cases are not all alike: the scan answers both ways over this table
    assert kernel_plain == (name == "horizontal" or (not fluid and "constant" in name))


def _scene(name, **numerics):
    scene = load_scene(SCENES / name)
    if numerics:
        scene = scene.model_copy(update={"numerics": scene.numerics.model_copy(
            update=numerics)})
    return scene


@pytest.mark.parametrize("name, numerics, flux, bed, law", [
    ("dam_break_wet.yaml", {}, CentralUpwindFlux, PlainBed, NoFriction),
    ("granular_dam_break.yaml", {}, CentralUpwindFlux, PlainBed, CoulombFriction),
    ("granular_dam_break.yaml", {"flux": "low_dissipation_central_upwind"},
     LowDissipationFlux, PlainBed, CoulombFriction),
    ("chute_with_runout.yaml", {}, CentralUpwindFlux, BedGeometry, MuIFriction),
])
def test_the_binding_picks_the_classes_the_scene_needs(name, numerics, flux, bed, law):
    path, _ = stepper_for(_scene(name, **numerics))
    _s, _w, geo, fr, sch, _g = path.records
    assert type(geo) is bed and type(fr) is law and type(sch.flux) is flux


def _generic(records):
    """The same records with the base classes: every choice made at run time (a still bed's
    u_wall and a plane's weights, None, as the arrays they stand for)."""
    s, w, geo, fr, sch, gauges = records
    geo = BedGeometry(*geo)
    if geo.u_wall is None:
        geo = geo._replace(u_wall=np.zeros_like(geo.gs_c))
    if geo.r_e is None:
        n_tot = geo.gs_c.shape[0]
        geo = geo._replace(r_e=np.ones(n_tot + 1), inv_r_c=np.ones(n_tot),
                           hoop=np.zeros(n_tot))
    return (s, w, geo, LayerFriction(*fr), sch._replace(flux=int(sch.flux.code)), gauges)


@pytest.mark.parametrize("geometry", ["cartesian", "axisymmetric"])
def test_a_plane_hands_no_radial_weights(geometry):
    # the update loops compile the plane flux difference where every weight is 1
    scene = _scene("dam_break_wet.yaml")
    domain = scene.domain.model_copy(update={"geometry": geometry, "origin": 0.0,
                                             "left": "wall"})
    path, _ = stepper_for(scene.model_copy(update={"domain": domain}))
    geo = path.records[2]
    if geometry == "cartesian":
        assert geo.r_e is None and geo.inv_r_c is None and geo.hoop is None
    else:
        assert geo.r_e.shape == (geo.gs_c.shape[0] + 1,) and geo.hoop.max() > 0.0


@pytest.mark.parametrize("velocity", [0.0, 0.3])
def test_a_still_bed_hands_no_wall_velocity(velocity):
    # the friction loops compile without the bed's velocity where it is 0 everywhere
    scene = _scene("granular_dam_break.yaml")
    scene = scene.model_copy(update={"bed": scene.bed.model_copy(update={"velocity": velocity})})
    path, _ = stepper_for(scene)
    u_wall = path.records[2].u_wall
    if velocity == 0.0:
        assert u_wall is None
    else:
        assert np.all(u_wall == velocity)


SPECIALISED_RUNS = [
    ("dam_break_wet.yaml", {}),                                          # frictionless, flat
    ("granular_dam_break.yaml",                                          # Coulomb, 35°, LDCU
     {"flux": "low_dissipation_central_upwind"}),
    ("chute_with_runout.yaml", {}),                                      # μ(I), varying bed
]


@pytest.mark.parametrize("name, numerics", SPECIALISED_RUNS)
def test_a_specialised_run_gives_the_run_time_selection_bit_for_bit(name, numerics):
    scene = _scene(name, **numerics)
    runs = []
    for generic in (False, True):
        path, _ = stepper_for(scene)
        records = _generic(path.records) if generic else path.records
        loop = layer_loop.time_loop(records)
        t, steps, code, _g = loop(*records, 0.0, scene.numerics.end_time, 40, 0,
                                  *layer_loop.bind_kernels(records))
        assert code == stepper.OK and steps == 40
        runs.append((t, records[0].h.copy(), records[0].q.copy(), records[5].h.copy()))
    (t0, h0, q0, g0), (t1, h1, q1, g1) = runs
    assert t0 == t1
    np.testing.assert_array_equal(h0, h1)
    np.testing.assert_array_equal(q0, q1)
    np.testing.assert_array_equal(g0, g1)
    assert np.abs(h0[NG:-NG] - path_initial(scene)).max() > 0.0  # the run moved


def path_initial(scene):
    path, _ = stepper_for(scene)
    return path.records[0].h[NG:-NG].copy()


PROBE = """
import importlib, json, sys
from numba.core.registry import CPUDispatcher
from typer.testing import CliRunner
from graflow.cli import app
res = CliRunner().invoke(app, ["run", sys.argv[1], "-o", sys.argv[2]])
assert res.exit_code == 0, res.output
compiled = []
for name in ("graflow.numerics.stepper", "graflow.numerics.single_layer",
             "graflow.numerics.well_balance", "graflow.physics.friction"):
    for attr, obj in vars(importlib.import_module(name)).items():
        if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == name and obj.signatures:
            compiled.append(f"{name.rsplit('.', 1)[1]}.{attr}")
# the notice's check: this scene's records are cached now; a scene with another law is not
from graflow import kernel_cache
from graflow.schemas.loading import load_scene
scene = load_scene(sys.argv[1])
if scene.fluid is not None:
    other = scene.model_copy(update={"fluid": scene.fluid.model_copy(update={"manning_n": 0.03})})
else:
    other = scene.model_copy(update={"numerics": scene.numerics.model_copy(
        update={"flux": "low_dissipation_central_upwind"})})
print(json.dumps({"compiled": compiled, "again": kernel_cache.will_compile([scene]),
                  "other": kernel_cache.will_compile([other])}))
"""

UNUSED = {
    # a frictionless fluid on a horizontal bed, central-upwind faces
    "dam_break_wet.yaml": (
        {"stepper._update_frictionless", "single_layer._face_fluxes"},
        {"stepper._update_manning", "stepper._update_friction", "single_layer._face_fluxes_ld",
         "well_balance.reconstruct_balanced", "well_balance.bed_coefficients",
         "well_balance.drained_fluxes"}),
    # Coulomb grains on a constant 35° slope
    "granular_dam_break.yaml": (
        {"stepper._update_friction", "single_layer._face_fluxes"},
        {"stepper._update_manning", "stepper._update_frictionless",
         "single_layer._face_fluxes_ld", "well_balance.reconstruct_balanced",
         "well_balance.bed_coefficients", "well_balance.drained_fluxes"}),
}


@pytest.mark.parametrize("name", list(UNUSED))
def test_a_cold_run_compiles_only_its_law_flux_and_reconstruction(name, tmp_path):
    """In a fresh process with an empty numba cache (a warm one loads ``advance`` with its
    callees linked in and compiles none of them, so it could not tell)."""
    # compiled in this process alone (no helper, graflow.compile_ahead), so that the probe
    # sees every kernel the run compiles
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), GRAFLOW_COMPILE_AHEAD="0")
    proc = subprocess.run([sys.executable, "-c", PROBE, str(SCENES / name),
                           str(tmp_path / "out.nc")], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    compiled = set(report["compiled"])
    used, unused = UNUSED[name]
    assert used <= compiled, compiled  # the probe sees what the run compiled
    assert not unused & compiled, unused & compiled
    # the "compiling kernels" notice: none for the same scene again, one for another law
    # or flux, whose records are another cache entry of advance
    assert report["again"] is False and report["other"] is True, report
