"""A first run compiles on two cores: two phases, and one medium (end of these notes).

numba compiles one kernel at a time, in one process, and the two-phase path's cell update
(``mixture_stepper.update_stack`` with the kernels below it: the friction batches, the
coupled μ(Iv) solve, the mass transfer) is about half of a cold first run. The time loop
``advance_stack`` takes ``update_stack`` and the face fluxes ``_stage`` as first-class
functions (``mixture_stepper.time_loop``): each of the three is compiled by itself, and the
time loop needs only the others' signatures. Where the cache holds no ``update_stack`` for
the run's records and the machine has two cores or more, :func:`compile_two_phase_ahead`
(``TwoPhaseStepper.prepare``, before the run's first output) splits the compile between
two processes:

* a helper process (``python -c`` :data:`HELPER`, the same graflow on ``PYTHONPATH``)
  compiles ``update_stack`` for the run's argument types, then the diagnostics of the
  outputs, and writes numba's cache, as any run does;
* meanwhile this process compiles the largest kernel below ``update_stack``, the coupled
  μ(Iv) solve of the friction batch (:func:`parent_compiles`), then the face fluxes
  (``mixture_stepper._stage`` and below) and the time loop (with the gauge kernels). When
  the helper's typing reaches the coupled solve it waits until this process has written it
  (the helper's standard input closes: :func:`_load_when_ready`) and loads it from the
  cache.

This process then waits for the helper, and the time loop's first call loads
``update_stack`` from the cache (and the first output the diagnostics). Which kernels go
where was measured (docs/contributing.md, "Two cores for a first two-phase run"): each
process should take about as long as the other. The numbers are the same: the same code
compiled for the same types (each cache entry is the one a serial compile would have
written). If the helper fails or takes longer than ``timeout``, the time loop compiles
``update_stack`` itself, as without this module; if this process cannot compile the coupled
solve, the helper compiles it. ``GRAFLOW_COMPILE_AHEAD=0`` turns it off. The helper reports
what it loaded and how long it took (:data:`LAST_HELPER_REPORT`).

One medium: the time loop ``stepper.advance`` takes the face fluxes ``stepper._fluxes_of``
and the cell update ``stepper.update`` as first-class functions as well
(``graflow.numerics.layer_loop``). Where the face fluxes are not cached (two cores or more,
no two-phase helper started early holding the other), :func:`start_layer_ahead`
(``solver._LayerStepper.prepare``) starts a helper (:data:`LAYER_HELPER`) that compiles both
kernels, while this process compiles the time loop and writes the run's first output;
:func:`finish_layer_ahead` waits for it before the first step, whose call of the time loop
loads both from the cache. The same fallbacks, ``GRAFLOW_COMPILE_AHEAD=0`` included.

:func:`is_cached` tells whether numba's on-disk cache holds an entry a process can load,
without compiling or loading it (graflow.kernel_cache builds the "compiling kernels" notice
on it).
"""

from __future__ import annotations

import atexit
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: the helper: the run's scene on the first line of stdin (JSON); compiles update_stack for
#: its records, what this process compiles loaded once stdin closes (:func:`_load_when_ready`)
HELPER = r"""
import json, sys, time
t0 = time.perf_counter()
from graflow.schemas import Scene
from graflow.two_phase import TwoPhaseStepper, diagnostics_types
from graflow.compile_ahead import stack_update_signature, parent_compiles, _load_when_ready
from graflow.numerics import mixture_stepper as ms
stepper = TwoPhaseStepper(Scene.from_json(sys.stdin.readline()))
theirs = [kernel for kernel, _ in parent_compiles(stepper)]
waited = _load_when_ready(sys.stdin, theirs)
t1 = time.perf_counter()
ms.update_stack.compile(stack_update_signature(stepper))
t2 = time.perf_counter()
ms.diagnostics.compile(diagnostics_types(stepper.grid, stepper.p))
print(json.dumps({"loaded": [k.py_func.__name__ for k in theirs
                             if sum(k.stats.cache_hits.values())],
                  "start_s": round(t1 - t0, 2), "compile_s": round(t2 - t1, 2),
                  "diagnostics_s": round(time.perf_counter() - t2, 2),
                  "waited_s": round(sum(waited), 2)}))
"""

#: the helper of one medium: the run's scene on the first line of stdin (JSON); compiles the
#: face fluxes (``stepper._fluxes_of``) and the cell update (``stepper.update``) for the
#: signatures the time loop takes them with
LAYER_HELPER = r"""
import json, sys, time
t0 = time.perf_counter()
from graflow.schemas import Scene
from graflow.solver import stepper_for
from graflow.numerics import layer_loop, stepper
path = stepper_for(Scene.from_json(sys.stdin.readline()))[0]
t1 = time.perf_counter()
stepper._fluxes_of.compile(layer_loop.fluxes_signature(path.records))
t2 = time.perf_counter()
stepper.update.compile(layer_loop.update_signature(path.records))
print(json.dumps({"loaded": [], "start_s": round(t1 - t0, 2), "compile_s": round(t2 - t1, 2),
                  "update_s": round(time.perf_counter() - t2, 2)}))
"""

#: what the last helper printed, or None: ``loaded`` (what of :func:`parent_compiles` it
#: loaded from the cache), ``start_s`` (its imports and set-up), ``compile_s``
#: (update_stack's compile, waiting included), ``diagnostics_s`` (the diagnostics' compile),
#: ``waited_s`` (for this process) and
#: ``parent_waited_s`` (this process's wait for it), wall seconds; for tests and benchmarks
LAST_HELPER_REPORT: dict | None = None


def is_cached(kernel, leading=None) -> bool | None:
    """True when ``kernel`` is compiled in this process or numba's cache holds an entry this
    process can load (with ``leading``, one whose first argument types are those); False
    when it will be compiled; None when that cannot be told (a kernel without an on-disk
    cache, a numba whose cache internals differ)."""
    try:
        n = 0 if leading is None else len(leading)
        if any(tuple(sig[:n]) == tuple(leading or ()) for sig in kernel.signatures):
            return True
        cache = kernel._cache
        index = cache._cache_file._load_index()  # {} when missing or stale
        codegen = kernel.targetctx.codegen()
        # an entry compiled for a Signature (return type given: the first-class kernels of
        # mixture_stepper.time_loop) is keyed by it, one compiled for argument types by those
        return any(cache._index_key(key[0], codegen) == key
                   and tuple(getattr(key[0], "args", key[0])[:n]) == tuple(leading or ())
                   for key in index)
    except Exception:  # noqa: BLE001 - a notice or a head start is never worth a failed run
        return None


def leading_types(stepper) -> tuple:
    """The numba types of the records a path object (``solver._LayerStepper``,
    :class:`graflow.two_phase.TwoPhaseStepper`) passes first to its time loop
    (``stepper.advance``: state, work, bed, friction, scheme, gauges; ``advance_stack``: U and
    its records). Their classes select what is compiled (graflow.numerics.records), so each
    choice is its own cache entry."""
    from numba import typeof

    args = (stepper.U, *stepper.records) if hasattr(stepper, "U") else tuple(stepper.records)
    return tuple(typeof(a) for a in args)


def stack_update_signature(stepper):
    """The numba signature ``advance_stack`` calls ``update_stack`` with for ``stepper``
    (a :class:`graflow.two_phase.TwoPhaseStepper`): ``mixture_stepper.update_signature``,
    return type included, which is the key of its cache entry."""
    from graflow.numerics import mixture_stepper as ms

    return ms.update_signature(stepper.U, stepper.records)


def parent_compiles(stepper) -> list[tuple]:
    """``(dispatcher, argument types)`` of what this process compiles while the helper types
    ``update_stack``: the coupled μ(Iv) solve of the friction batch
    (``physics.coupled_friction.coupled_mu_iv_speeds``, the largest kernel below
    ``update_stack``), for the types ``mixture_stepper._coupled_batch`` calls it with: eight
    rows of the batch scratch ``kf``, eight floats, seven rows (each entry's relaxation time
    and the scratch), the count. Chosen by measurement (module notes): with the whole coupled
    batch, or both batch kernels, this process took longer than the helper, which then
    waited."""
    from numba import float64, int64, typeof

    from graflow.physics.coupled_friction import coupled_mu_iv_speeds

    row = typeof(stepper.records[0].kf[0])
    return [(coupled_mu_iv_speeds, (row,) * 8 + (float64,) * 8 + (row,) * 7 + (int64,))]


def _load_when_ready(stream, kernels) -> list[float]:
    """In the helper: make the first cache lookup of any of ``kernels`` wait until
    ``stream`` (the parent's pipe) closes, so that it finds the entries the parent compiled
    meanwhile; returns the list that receives the seconds waited. Without numba's cache
    internals (another numba) nothing waits and the helper compiles them itself."""
    waited: list[float] = []

    def waiting(load):
        def load_overload(sig, target_context):
            if not waited:
                t0 = time.perf_counter()
                stream.read()  # blocks until the parent closes the pipe
                waited.append(time.perf_counter() - t0)
            return load(sig, target_context)
        return load_overload

    for kernel in kernels:
        cache = getattr(kernel, "_cache", None)
        if cache is not None and hasattr(cache, "load_overload"):
            cache.load_overload = waiting(cache.load_overload)
    return waited


def _stage_signature(stepper):
    """The numba signature ``advance_stack`` calls ``_stage`` with
    (``mixture_stepper.stage_signature``)."""
    from graflow.numerics import mixture_stepper as ms

    return ms.stage_signature(stepper.U, stepper.records)


class _Helper:
    """A helper process running ``code`` (:data:`HELPER`: ``update_stack`` for ``stepper``;
    :data:`LAYER_HELPER`: the face fluxes and the cell update of one medium), with the files
    its output and errors go to.

    The helper imports the graflow this process runs: its directory comes first on the
    helper's ``PYTHONPATH``, and ``-P`` keeps ``python -c`` from putting the working
    directory before it (a run started in a folder that holds another graflow, such as a
    second checkout, had the helper compile that one's kernels, which the run could not
    load: it compiled them again itself and took twice as long)."""

    def __init__(self, stepper, code: str | None = None):
        root = str(Path(__file__).resolve().parent.parent)  # the graflow this process runs
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [root, *filter(None, [os.environ.get("PYTHONPATH")])]))
        self.out, self.err = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
        code = HELPER if code is None else code  # the module's, as it is now
        self.proc = subprocess.Popen([sys.executable, "-P", "-c", code], stdin=subprocess.PIPE,
                                     stdout=self.out, stderr=self.err, env=env, text=True)
        self.proc.stdin.write(stepper.scene.to_json() + "\n")
        self.proc.stdin.flush()

    def release(self) -> None:
        """Close the helper's standard input: it stops waiting for this process and loads
        what is cached (or compiles it)."""
        try:
            self.proc.stdin.close()
        except BrokenPipeError:  # a helper that is gone: its exit code tells
            pass

    def finish(self, timeout: float) -> str:
        """Wait for the helper: 'parallel', or 'serial: <reason>'; keeps its report in
        :data:`LAST_HELPER_REPORT`."""
        global LAST_HELPER_REPORT
        t_wait = time.perf_counter()
        try:
            code = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return "serial: the helper took longer than its timeout"
        if code != 0:
            self.err.seek(0)
            last = self.err.read().strip().splitlines()[-1:]
            return f"serial: the helper failed (exit {code}: {' '.join(last)})"
        self.out.seek(0)
        lines = self.out.read().strip().splitlines()
        LAST_HELPER_REPORT = json.loads(lines[-1]) if lines else None
        if LAST_HELPER_REPORT is not None:  # this process's wait for the helper
            LAST_HELPER_REPORT["parent_waited_s"] = round(time.perf_counter() - t_wait, 2)
        return "parallel"

    def close(self) -> None:
        """Stop the helper if it still runs; drop its files."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.out.close()
        self.err.close()


#: helpers started before their run (:func:`start_early`), by update_stack's signature
_EARLY: dict[str, _Helper] = {}


def _stop_early() -> None:
    """At exit: stop the helpers started early whose run never came, and those of one
    medium whose run never stepped (:data:`_LAYER`)."""
    while _EARLY:
        _EARLY.popitem()[1].close()
    while _LAYER:
        _LAYER.popitem()[1].close()


atexit.register(_stop_early)


def _needs_ahead(stepper) -> str | None:
    """Why ``stepper`` needs no helper ('off', 'cached', 'one core'), or None."""
    if os.environ.get("GRAFLOW_COMPILE_AHEAD", "1") == "0":
        return "off"
    from graflow.numerics import mixture_stepper as ms

    if is_cached(ms.update_stack, tuple(stack_update_signature(stepper).args)) is not False:
        return "cached"
    if (os.cpu_count() or 1) < 2:
        return "one core"
    return None


def start_early(stepper) -> str:
    """Start the helper for ``stepper`` (a :class:`graflow.two_phase.TwoPhaseStepper`) now,
    ahead of its run: a campaign whose first runs are of one medium (the dry Taylor-Noonan
    flume before the saturated one) compiles those while the helper compiles
    ``update_stack``, coupled solve included (it waits for nothing). The run's
    :func:`compile_two_phase_ahead` then compiles the face fluxes and waits for this helper
    instead of starting one. Returns 'off', 'cached', 'one core', 'started', 'running' (one
    is already started for the same types) or 'not started: <reason>'."""
    try:
        why = _needs_ahead(stepper)
        if why is not None:
            return why
        key = str(stack_update_signature(stepper))
        if key in _EARLY:
            return "running"
        helper = _Helper(stepper)
        helper.release()
        _EARLY[key] = helper
        return "started"
    except Exception as exc:  # noqa: BLE001 - no head start: the run compiles as it would
        return f"not started: {type(exc).__name__}: {exc}"


def compile_two_phase_ahead(stepper, timeout: float = 600.0) -> str:
    """Compile the two-phase kernels of ``stepper`` on two cores where they are not cached
    (module notes); returns what was done: 'off', 'cached', 'one core', 'parallel',
    'parallel, started early' (a helper of :func:`start_early` for the same types), or
    'serial: <reason>' (the time loop then compiles what is missing itself)."""
    from graflow.numerics import mixture_stepper as ms

    try:
        why = _needs_ahead(stepper)
        if why is not None:
            return why
        early = _EARLY.pop(str(stack_update_signature(stepper)), None)
        helper = early or _Helper(stepper)
        try:
            if early is None:
                try:
                    for kernel, sig in parent_compiles(stepper):  # while the helper types
                        kernel.compile(sig)                          # update_stack
                finally:
                    helper.release()  # the helper loads what is cached and goes on
            ms._stage.compile(_stage_signature(stepper))  # meanwhile, the face fluxes
            ms.time_loop(stepper.U, stepper.records)  # and the time loop
            status = helper.finish(timeout)
            return status + (", started early" if early is not None and status == "parallel"
                             else "")
        finally:
            helper.close()
    except Exception as exc:  # noqa: BLE001 - no head start: the time loop compiles it all
        return f"serial: {type(exc).__name__}: {exc}"


def _layer_needs_ahead(path) -> str | None:
    """Why the single-medium ``path`` (``solver._LayerStepper``) needs no helper ('off',
    'cached', 'one core', 'busy': a two-phase helper started early holds the other core),
    or None."""
    if os.environ.get("GRAFLOW_COMPILE_AHEAD", "1") == "0":
        return "off"
    from graflow.numerics import layer_loop, stepper

    if is_cached(stepper._fluxes_of,
                 tuple(layer_loop.fluxes_signature(path.records).args)) is not False:
        return "cached"
    if (os.cpu_count() or 1) < 2:
        return "one core"
    if _EARLY:
        return "busy"
    return None


#: the helpers of one medium running (:func:`start_layer_ahead`), by their path's id
_LAYER: dict[int, _Helper] = {}


def start_layer_ahead(path) -> str:
    """Start compiling the single-medium kernels of ``path`` (a ``solver._LayerStepper``)
    on two cores where the face fluxes are not cached: a helper process
    (:data:`LAYER_HELPER`) compiles the face fluxes and the cell update while this process
    compiles the time loop (from their signatures, graflow.numerics.layer_loop) and then
    writes the run's first output; :func:`finish_layer_ahead` waits for the helper before
    the first step, whose call of the time loop then loads both kernels from the cache.
    Returns 'started', or why not: 'off', 'cached', 'one core', 'busy', 'serial: <reason>'
    (the run then compiles what is missing itself)."""
    from graflow.numerics import layer_loop

    try:
        why = _layer_needs_ahead(path)
        if why is not None:
            return why
        helper = _Helper(path, LAYER_HELPER)
        _LAYER[id(path)] = helper
        helper.release()  # it waits for nothing of this process
        layer_loop.time_loop(path.records)  # meanwhile, the time loop
        return "started"
    except Exception as exc:  # noqa: BLE001 - no head start: the run compiles it all
        return f"serial: {type(exc).__name__}: {exc}"


def finish_layer_ahead(path, timeout: float = 600.0) -> str:
    """Wait for the helper :func:`start_layer_ahead` started for ``path``: 'parallel', or
    'serial: <reason>' (none started, or it failed: the run compiles the kernels itself)."""
    helper = _LAYER.pop(id(path), None)
    if helper is None:
        return "serial: no helper started"
    try:
        return helper.finish(timeout)
    except Exception as exc:  # noqa: BLE001 - the run compiles what is missing itself
        return f"serial: {type(exc).__name__}: {exc}"
    finally:
        helper.close()

