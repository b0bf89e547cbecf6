"""A first two-phase run compiles on two cores.

numba compiles one kernel at a time, in one process, and the two-phase path's cell update
(``mixture_stepper.update_stack`` with the kernels below it: the friction batches, the
coupled μ(Iv) solve, the mass transfer) is about half of a cold first run. Where the cache
holds no ``advance_stack`` for the run's records and the machine has two cores or more,
:func:`compile_two_phase_ahead` has a helper process compile ``update_stack`` for the run's
argument types (it writes numba's cache, as any run does) while this process compiles the
face fluxes (``mixture_stepper._stage`` and below); it then waits for the helper, and the
time loop's own compile loads ``update_stack`` from the cache instead of compiling it. The
numbers are the same: the same code compiled for the same types (the cache entry is the one
this process would have written). If the helper fails or takes longer than ``timeout``, the
time loop compiles ``update_stack`` itself, as without this module. ``GRAFLOW_COMPILE_AHEAD=0``
turns it off.

:func:`is_cached` tells whether numba's on-disk cache holds an entry a process can load,
without compiling or loading it (graflow.kernel_cache builds the "compiling kernels" notice
on it).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

#: the helper: the run's scene on stdin (JSON), compiles update_stack for its records
HELPER = r"""
import sys
from graflow.schemas import Scene
from graflow.two_phase import TwoPhaseStepper
from graflow.compile_ahead import stack_update_signature
from graflow.numerics import mixture_stepper as ms
ms.update_stack.compile(stack_update_signature(TwoPhaseStepper(Scene.from_json(sys.stdin.read()))))
"""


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
        return any(cache._index_key(key[0], codegen) == key
                   and tuple(key[0][:n]) == tuple(leading or ()) for key in index)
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


def stack_update_signature(stepper) -> tuple:
    """The argument types ``advance_stack`` calls ``update_stack`` with for ``stepper``
    (a :class:`graflow.two_phase.TwoPhaseStepper`): state, stage input, weights, Δt, output
    buffer and the records."""
    from numba import float64, typeof

    w, bed, sch, p, _gauges = stepper.records
    arr = typeof(stepper.U)
    return (arr, arr, float64, float64, float64, typeof(w.U1), typeof(w), typeof(bed),
            typeof(sch), typeof(p))


def _stage_signature(stepper) -> tuple:
    """The argument types ``advance_stack`` calls ``_stage`` with: the bed coefficients are
    None on a :class:`graflow.numerics.records.PlainStackBed` (mixture_stepper._stack_bed)."""
    import numpy as np
    from numba import int64, typeof

    from graflow.numerics.records import PlainStackBed

    w, bed, sch, p, _gauges = stepper.records
    if isinstance(bed, PlainStackBed):
        wb, var_idx = typeof(None), typeof(None)
    else:
        wb, var_idx = typeof(np.empty((2, 2))), typeof(np.empty(2, dtype=np.int64))
    return (typeof(stepper.U), typeof(w), typeof(bed), typeof(sch), typeof(p), wb, var_idx,
            int64)


def compile_two_phase_ahead(stepper, timeout: float = 600.0) -> str:
    """Compile the two-phase kernels of ``stepper`` on two cores where they are not cached
    (module notes); returns what was done: 'off', 'cached', 'one core', 'parallel', or
    'serial: <reason>' (the time loop then compiles what is missing itself)."""
    if os.environ.get("GRAFLOW_COMPILE_AHEAD", "1") == "0":
        return "off"
    from graflow.numerics import mixture_stepper as ms

    if is_cached(ms.advance_stack, leading_types(stepper)) is not False:
        return "cached"
    if (os.cpu_count() or 1) < 2:
        return "one core"
    try:
        update_sig = stack_update_signature(stepper)
        if is_cached(ms.update_stack, update_sig):
            return "cached"
        root = str(Path(__file__).resolve().parent.parent)  # the graflow this process runs
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [root, *filter(None, [os.environ.get("PYTHONPATH")])]))
        with tempfile.TemporaryFile("w+") as err:
            helper = subprocess.Popen([sys.executable, "-c", HELPER], stdin=subprocess.PIPE,
                                      stdout=subprocess.DEVNULL, stderr=err, env=env,
                                      text=True)
            try:
                helper.stdin.write(stepper.scene.to_json())
                helper.stdin.close()
                ms._stage.compile(_stage_signature(stepper))  # meanwhile, the face fluxes
                try:
                    code = helper.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    return "serial: the helper took longer than its timeout"
                if code != 0:
                    err.seek(0)
                    last = err.read().strip().splitlines()[-1:]
                    return f"serial: the helper failed (exit {code}: {' '.join(last)})"
                return "parallel"
            finally:
                if helper.poll() is None:
                    helper.kill()
                    helper.wait()
    except Exception as exc:  # noqa: BLE001 - no head start: the time loop compiles it all
        return f"serial: {type(exc).__name__}: {exc}"
