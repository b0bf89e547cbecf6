"""graflow.compile_ahead: a first two-phase run compiles update_stack in a helper process
while it compiles the coupled μ(Iv) solve and the face fluxes itself (issue 17, item 3),
and gets the same numbers.

Each check runs in a fresh process with an empty numba cache (a warm cache has nothing to
compile ahead). Process A compiles ahead and then steps; process B goes through every way of
not compiling ahead (one core, a failing helper) and then compiles serially as before; both
step the same scene the same 30 steps, whose state must agree bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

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
if sys.argv[2] == "ahead":
    report["first"] = ca.compile_two_phase_ahead(st)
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
report["again"] = ca.compile_two_phase_ahead(st)
report["state"] = hashlib.sha256(st.U.tobytes()).hexdigest()
print(json.dumps(report))
"""


def _probe(mode: str, tmp_path: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / f"cache-{mode}"))
    env.pop("GRAFLOW_COMPILE_AHEAD", None)
    proc = subprocess.run([sys.executable, "-c", PROBE, str(SCENE), mode], env=env,
                          cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_compiling_ahead_gives_the_serial_compile_s_numbers(tmp_path):
    ahead = _probe("ahead", tmp_path)
    serial = _probe("serial", tmp_path)
    # A: the helper compiled update_stack, and the time loop loaded it from the cache
    assert ahead["first"] == "parallel", ahead
    assert ahead["update_stack_loaded"] == 1, ahead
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
    assert serial["update_stack_loaded"] == 0, serial
    # both stepped alike, to the same state bit for bit
    assert ahead["steps"] == serial["steps"] == 30 and ahead["code"] == serial["code"] == 0
    assert ahead["state"] == serial["state"]
    # once compiled, nothing is compiled ahead again
    assert ahead["again"] == serial["again"] == "cached"
