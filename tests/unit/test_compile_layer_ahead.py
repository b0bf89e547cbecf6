"""graflow.compile_ahead.start_layer_ahead and finish_layer_ahead: a first run of one medium compiles the face
fluxes and the cell update in a helper process while it compiles the time loop and writes
its first output (issue 17, item 3), and gets the same numbers.

As for two phases (tests/unit/test_compile_ahead.py), each check runs in a fresh process with
an empty numba cache. Process A compiles ahead, then steps; process B goes through the ways
of not compiling ahead (off, one core, a failing helper) and compiles in one process; a warm
process C (A's cache) compiles nothing. All step the same scene the same 30 steps, whose
state must agree bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "experiments" / "scenes"

PROBE = """
import hashlib, json, os, sys
import graflow.compile_ahead as ca
from graflow.numerics import stepper
from graflow.schemas.loading import load_scene
from graflow.solver import stepper_for
st = stepper_for(load_scene(sys.argv[1]))[0]
report = {}


def ahead(path):  # as a run does: started in prepare(), finished at the first step
    started = ca.start_layer_ahead(path)
    return ca.finish_layer_ahead(path) if started == "started" else started


if sys.argv[2] in ("ahead", "warm"):
    report["first"] = ahead(st)
    report["helper"] = ca.LAST_HELPER_REPORT
else:
    os.environ["GRAFLOW_COMPILE_AHEAD"] = "0"
    report["off"] = ahead(st)
    del os.environ["GRAFLOW_COMPILE_AHEAD"]
    cpu_count = os.cpu_count
    os.cpu_count = lambda: 1
    report["one_core"] = ahead(st)
    os.cpu_count = cpu_count
    ca._EARLY["a two-phase helper"] = None
    report["busy"] = ahead(st)
    ca._EARLY.clear()
    ca.LAYER_HELPER = "import sys; sys.exit(3)"
    report["failing_helper"] = ahead(st)
st.compiled_ahead = "done"
t, steps, code = st.advance(0.0, 10.0, 30)
report["steps"], report["code"] = steps, code
report["fluxes_loaded"] = len(stepper._fluxes_of.stats.cache_hits)
report["fluxes_compiled"] = len(stepper._fluxes_of.stats.cache_misses)
report["update_loaded"] = len(stepper.update.stats.cache_hits)
report["update_compiled"] = len(stepper.update.stats.cache_misses)
report["compiled"] = sum(len(k.stats.cache_misses)
                         for k in (stepper.advance, stepper._fluxes_of, stepper.update))
report["signatures"] = [len(k.signatures)
                        for k in (stepper.advance, stepper._fluxes_of, stepper.update)]
report["again"] = ahead(st)
report["state"] = hashlib.sha256(st.h.tobytes() + st.q.tobytes()).hexdigest()
print(json.dumps(report))
"""


def _probe(scene: str, mode: str, tmp_path: Path, cache: str | None = None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / f"cache-{cache or mode}"))
    env.pop("GRAFLOW_COMPILE_AHEAD", None)
    proc = subprocess.run([sys.executable, "-c", PROBE, str(SCENES / scene), mode], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


# a frictionless fluid on a flat bed; μ(I) grains on a bed whose inclination varies (the
# well-balanced reconstruction and its bed coefficients: another face-flux entry)
@pytest.mark.parametrize("scene", ["dam_break_wet.yaml", "chute_with_runout.yaml"])
def test_compiling_ahead_gives_the_serial_numbers(scene, tmp_path):
    ahead = _probe(scene, "ahead", tmp_path)
    serial = _probe(scene, "serial", tmp_path)
    # A: the helper compiled the face fluxes and the cell update for the time loop's
    # signatures, and this process loaded both from the cache (a signature in layer_loop
    # that differed from what the time loop calls would have made it compile its own)
    assert ahead["first"] == "parallel", ahead
    assert ahead["helper"]["compile_s"] > 0 and ahead["helper"]["update_s"] > 0, ahead
    assert (ahead["fluxes_loaded"], ahead["fluxes_compiled"]) == (1, 0), ahead
    assert (ahead["update_loaded"], ahead["update_compiled"]) == (1, 0), ahead
    assert ahead["signatures"] == [1, 1, 1], ahead
    # B: no head start when it is off, on one core or beside a two-phase helper; a failing
    # helper is reported, and the run compiles the face fluxes itself
    assert (serial["off"], serial["one_core"], serial["busy"]) == ("off", "one core", "busy")
    assert serial["failing_helper"].startswith("serial: the helper failed (exit 3"), serial
    assert (serial["fluxes_loaded"], serial["fluxes_compiled"]) == (0, 1), serial
    assert (serial["update_loaded"], serial["update_compiled"]) == (0, 1), serial
    assert serial["signatures"] == [1, 1, 1], serial
    # both stepped alike, to the same state bit for bit
    assert ahead["steps"] == serial["steps"] == 30 and ahead["code"] == serial["code"] == 0
    assert ahead["state"] == serial["state"]
    # once compiled, nothing is compiled ahead again
    assert ahead["again"] == serial["again"] == "cached"
    if scene == "dam_break_wet.yaml":
        # C: a later run loads the three entries and compiles nothing (layer_loop.bind_kernels
        # binds both kernels for their signatures before the time loop's first call)
        warm = _probe(scene, "warm", tmp_path, cache="ahead")
        assert warm["first"] == "cached" and warm["compiled"] == 0, warm
        assert warm["state"] == serial["state"]


LOOP_ALONE = """
import json, sys
from graflow.numerics import layer_loop, stepper
from graflow.schemas.loading import load_scene
from graflow.solver import stepper_for
st = stepper_for(load_scene(sys.argv[1]))[0]
layer_loop.time_loop(st.records)
print(json.dumps([len(k.signatures) for k in (stepper.advance, stepper._fluxes_of,
                                              stepper.update)]))
"""


def test_the_time_loop_compiles_without_the_kernels_it_calls(tmp_path):
    # stepper.advance takes the face fluxes and the cell update as first-class functions:
    # it compiles from their signatures alone (calls of the globals would compile them, and
    # link their code in again), which lets the helper compile the face fluxes meanwhile
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", LOOP_ALONE, str(SCENES / "dam_break_wet.yaml")],
                          env=env, cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == [1, 0, 0]


def test_the_time_loop_is_called_without_looking_its_kernels_up(monkeypatch):
    # the kernels go to the time loop as their compiled entries (layer_loop.bind_kernels): a
    # dispatcher passed instead makes numba look its entry up on every call
    # (Dispatcher.get_compile_result, twice per kernel: 0.12 ms a call)
    from numba.core.dispatcher import Dispatcher

    from graflow.schemas.loading import load_scene
    from graflow.solver import stepper_for

    path = stepper_for(load_scene(SCENES / "dam_break_wet.yaml"))[0]
    path.compiled_ahead = "in this process"
    t, steps, _ = path.advance(0.0, 1.0, 1)  # binds the kernels
    lookups = []
    real = Dispatcher.get_compile_result
    monkeypatch.setattr(Dispatcher, "get_compile_result",
                        lambda self, sig: lookups.append(sig) or real(self, sig))
    for _ in range(3):
        t, k, code = path.advance(t, 1.0, 2)
        assert k == 2 and code == 0
    assert lookups == []
