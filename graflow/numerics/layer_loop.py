"""The single-medium time loop with its kernels as first-class functions.

:func:`graflow.numerics.stepper.advance` takes the face fluxes (``stepper._fluxes_of``) and
the cell update (``stepper.update``) as arguments (numba ``FunctionType``), as the two-phase
time loop takes its own (:mod:`graflow.numerics.mixture_stepper`, "first-class"): called as
globals, numba would link both into the time loop's library and optimise and emit their code
there again. Called through their addresses, each kernel compiles once, by itself, and the
time loop compiles from their signatures alone, so that a first run can compile the face
fluxes in a second process meanwhile (graflow.compile_ahead). One indirect call per stage.

The signatures are the keys of the kernels' cache entries; :func:`bind_kernels` compiles or
loads both for them before the time loop's first call (numba before 0.61 looked a
first-class argument up by its argument types and compiled it for those again,
docs/contributing.md), and hands the time loop their compiled entries, whose addresses
numba reads from them instead of looking them up on every call.
"""

from __future__ import annotations

import numpy as np

from graflow.numerics import stepper


def fluxes_signature(records):
    """numba signature of ``stepper._fluxes_of`` as the time loop calls it for ``records``
    (state, work, bed, friction, scheme, gauges): h, q, the work, bed and scheme records,
    the bed's rest-profile coefficients, the varying cells, their count and whether the
    shorelines are balanced; returns the largest face speed (float64)."""
    from numba import boolean, float64, int64, typeof

    s, w, geo, _fr, sch, _gauges = records
    arr = typeof(s.h)
    return float64(arr, arr, typeof(w), typeof(geo), typeof(sch),
                   typeof(np.empty((2, 2))), typeof(np.empty(2, dtype=np.int64)), int64,
                   boolean)


def update_signature(records):
    """numba signature of ``stepper.update`` as the time loop calls it: the stage input and
    its start (h, q, h0, q0), weights, Δt, the output buffers, the work, bed, friction and
    scheme records, the drain flag and its two scratch arrays; returns the failure code."""
    from numba import float64, int64, typeof

    s, w, geo, fr, sch, _gauges = records
    arr = typeof(s.h)
    return int64(arr, arr, arr, arr, float64, float64, float64, arr, arr, typeof(w),
                 typeof(geo), typeof(fr), typeof(sch), int64, arr, arr)


def time_loop_signature(records) -> tuple:
    """Argument types of ``stepper.advance`` for ``records``: the records, t, t_end,
    max_steps, g_next and the two kernels as first-class functions."""
    from numba import float64, int64, typeof, types

    return (*(typeof(r) for r in records), float64, float64, int64, int64,
            types.FunctionType(fluxes_signature(records)),
            types.FunctionType(update_signature(records)))


def time_loop(records):
    """``stepper.advance`` compiled (or loaded from the cache) for ``records``: a callable
    of (*records, t, t_end, max_steps, g_next, stepper._fluxes_of, stepper.update). Without
    the JIT (NUMBA_DISABLE_JIT=1) the Python function itself. The kernels it calls are not
    compiled here (:func:`bind_kernels`)."""
    from numba import config

    if config.DISABLE_JIT:
        return stepper.advance
    sig = time_loop_signature(records)
    stepper.advance.compile(sig)
    return stepper.advance.overloads[sig].entry_point


def bind_kernels(records) -> tuple:
    """Compile, or load from the cache, the face fluxes and the cell update for their
    signatures, before the time loop's first call, and return them as the time loop takes
    them: each compiled entry as a first-class function value whose address numba reads
    from it (``numba.core.types.CompileResultWAP``); a dispatcher passed instead is looked up
    on every call of the time loop (0.12 ms a call, docs/contributing.md). Without the JIT
    the Python functions."""
    from numba import config
    from numba.core.types import CompileResultWAP

    if config.DISABLE_JIT:
        return stepper._fluxes_of, stepper.update
    entries = []
    for kernel, sig in ((stepper._fluxes_of, fluxes_signature(records)),
                        (stepper.update, update_signature(records))):
        kernel.compile(sig)
        entries.append(CompileResultWAP(kernel.overloads[sig.args]))
    return tuple(entries)
