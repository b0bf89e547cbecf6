"""graflow.compile_ahead: a first two-phase run compiles update_stack in a helper process
and then the diagnostics of the outputs, while it compiles the coupled μ(Iv) solve, the face
fluxes and the time loop itself (issue 17, item 3), and gets the same numbers.

Each check runs in a fresh process with an empty numba cache (a warm cache has nothing to
compile ahead). Process A compiles ahead and then steps; process B goes through every way of
not compiling ahead (one core, a failing helper) and then compiles serially as before;
process C starts the helper early (graflow.compile_ahead.start_early, as a campaign does
before its runs of one medium) and then compiles ahead with it; all step the same scene the
same 30 steps, whose state must agree bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import graflow.compile_ahead as compile_ahead

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "experiments" / "scenes" / "saturated_column_dense.yaml"

PROBE = """
import hashlib, json, os, sys
import graflow.compile_ahead as ca
from graflow.numerics import mixture_stepper as ms
from graflow.schemas.loading import load_scene
from graflow.two_phase import TwoPhaseStepper
st = TwoPhaseStepper(load_scene(sys.argv[1]))
report = {}
if sys.argv[2] == "early":
    report["started"] = ca.start_early(st)
    report["again_started"] = ca.start_early(TwoPhaseStepper(st.scene))
    report["first"] = ca.compile_two_phase_ahead(st)
elif sys.argv[2] in ("ahead", "warm"):
    report["first"] = ca.compile_two_phase_ahead(st)
if sys.argv[2] in ("ahead", "early"):
    report["helper"] = ca.LAST_HELPER_REPORT
    report["parent_signatures"] = [len(k.signatures) for k, _ in ca.parent_compiles(st)]
else:
    cpu_count = os.cpu_count
    os.cpu_count = lambda: 1
    report["one_core"] = ca.compile_two_phase_ahead(st)
    os.cpu_count = cpu_count
    ca.HELPER = "import sys; sys.exit(3)"
    report["failing_helper"] = ca.compile_two_phase_ahead(st)
st.compiled_ahead = "done"
t, steps, code = st.advance(0.0, 10.0, 30)
report["steps"], report["code"] = steps, code
report["update_stack_loaded"] = len(ms.update_stack.stats.cache_hits)
report["update_stack_compiled"] = len(ms.update_stack.stats.cache_misses)
st.result([0.0, t], [st.state(), st.state()], steps, 0.0, None)  # the outputs' diagnostics
report["diagnostics_loaded"] = len(ms.diagnostics.stats.cache_hits)
report["again"] = ca.compile_two_phase_ahead(st)
report["state"] = hashlib.sha256(st.U.tobytes()).hexdigest()
print(json.dumps(report))
"""


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """Process B of the module notes (shared by the tests: each probe is a cold compile)."""
    return _probe("serial", tmp_path_factory.mktemp("serial"))


def _probe(mode: str, tmp_path: Path, cache: str | None = None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / f"cache-{cache or mode}"))
    env.pop("GRAFLOW_COMPILE_AHEAD", None)
    proc = subprocess.run([sys.executable, "-c", PROBE, str(SCENE), mode], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_compiling_ahead_gives_the_serial_compile_s_numbers(tmp_path, serial):
    ahead = _probe("ahead", tmp_path)
    # A: the helper compiled update_stack, and the time loop loaded it from the cache
    assert ahead["first"] == "parallel", ahead
    assert ahead["update_stack_loaded"] == 1, ahead
    assert ahead["diagnostics_loaded"] == 1, ahead  # the helper compiled them too
    # this process compiled the coupled μ(Iv) solve once, for the types the batch calls it
    # with: the helper waited for it and loaded it from the cache (a signature in
    # compile_ahead.parent_compiles that differed from the batch's call would have left the
    # helper compiling its own, and this process a second signature)
    assert ahead["parent_signatures"] == [1], ahead
    assert ahead["helper"]["loaded"] == ["coupled_mu_iv_speeds"], ahead
    # B: no head start on one core; a failing helper is reported, and the run compiles
    # update_stack itself (no cache entry to load)
    assert serial["one_core"] == "one core", serial
    assert serial["failing_helper"].startswith("serial: the helper failed (exit 3"), serial
    assert serial["update_stack_loaded"] == serial["diagnostics_loaded"] == 0, serial
    # both stepped alike, to the same state bit for bit
    assert ahead["steps"] == serial["steps"] == 30 and ahead["code"] == serial["code"] == 0
    assert ahead["state"] == serial["state"]
    # once compiled, nothing is compiled ahead again
    assert ahead["again"] == serial["again"] == "cached"
    # a later run loads every entry: the time loop's first call finds update_stack bound
    # for its signature (mixture_stepper.bind_kernels; numba before 0.61 compiled it again
    # there, under another cache key) and compiles nothing
    warm = _probe("warm", tmp_path, cache="ahead")
    assert warm["first"] == "cached", warm
    assert (warm["update_stack_loaded"], warm["update_stack_compiled"]) == (1, 0), warm
    assert warm["state"] == serial["state"]


def test_a_helper_started_early_serves_its_run(tmp_path, serial):
    # a campaign starts the helper of its two-phase run before the runs of one medium that
    # come first (graflow.sweep.engine); the run then waits for that helper (which compiled
    # the coupled solve itself) instead of starting one, and gets the serial numbers
    early = _probe("early", tmp_path)
    assert early["started"] == "started", early
    assert early["again_started"] == "running", early  # one helper per signature
    assert early["first"] == "parallel, started early", early
    assert early["update_stack_loaded"] == 1, early
    assert early["helper"]["loaded"] == [], early  # it waited for no one
    assert early["steps"] == serial["steps"] == 30 and early["code"] == serial["code"] == 0
    assert early["state"] == serial["state"]


def test_a_campaign_starts_the_two_phase_helper_only_behind_runs_of_one_medium(monkeypatch):
    from graflow.schemas.loading import load_scene
    from graflow.sweep import engine

    calls = []
    monkeypatch.setattr(compile_ahead, "start_early",
                        lambda stepper: calls.append(stepper.scene) or "x")
    dry = load_scene(ROOT / "experiments" / "scenes" / "dam_break_wet.yaml")
    wet = load_scene(SCENE)
    assert engine._start_two_phase_early([dry, dry, wet, wet]) == "x" and calls == [wet]
    # a two-phase run first starts its own helper at once; nothing two-phase, one run:
    # nothing to start
    for scenes in ([wet, dry], [dry, dry], [dry], []):
        assert engine._start_two_phase_early(scenes) is None
    assert len(calls) == 1


LOOP_ALONE = """
import json, sys
from graflow.numerics import mixture_stepper as ms
from graflow.schemas.loading import load_scene
from graflow.two_phase import TwoPhaseStepper
st = TwoPhaseStepper(load_scene(sys.argv[1]))
ms.time_loop(st.U, st.records)
print(json.dumps([len(k.signatures) for k in (ms.advance_stack, ms.update_stack, ms._stage)]))
"""


def test_the_time_loop_compiles_without_the_kernels_it_calls(tmp_path):
    # advance_stack takes update_stack and _stage as first-class functions: it compiles from
    # their signatures alone, which is what lets the helper compile update_stack meanwhile
    # (a call of the global update_stack would compile it, and link its code in again)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", LOOP_ALONE, str(SCENE)], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout.strip().splitlines()[-1]) == [1, 0, 0]


def test_the_helper_imports_this_graflow_from_a_folder_that_holds_another(tmp_path,
                                                                         monkeypatch):
    # a run started in a checkout of another graflow (or any folder with a `graflow`
    # package): `python -c` would put that folder first on the helper's sys.path, and the
    # helper would compile the other tree's kernels, which this run cannot load
    decoy = tmp_path / "graflow"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("raise ImportError('the decoy graflow')\n")
    monkeypatch.chdir(tmp_path)

    class Stand:  # what _Helper reads of a stepper
        class scene:  # noqa: N801
            @staticmethod
            def to_json():
                return "{}"

    code = "import sys, graflow; sys.stdin.readline(); print(graflow.__file__)"
    helper = compile_ahead._Helper(Stand, code)
    try:
        assert helper.proc.wait(timeout=60) == 0
        helper.out.seek(0)
        imported = Path(helper.out.read().strip())
    finally:
        helper.close()
    assert imported == Path(compile_ahead.__file__).resolve().parent / "__init__.py"
