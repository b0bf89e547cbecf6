"""Whether a run will compile its numba kernels (the command line's "compiling kernels"
notice).

The solver's kernels are ``@njit(cache=True)``: the first process compiles them (tens of
seconds) and writes numba's on-disk cache, later processes load it (well under a second).
:func:`will_compile` tells the two apart without compiling or loading anything: it reads
numba's cache index of each kernel a scene's path calls from Python (``stepper.advance``
and the kernels it takes as first-class functions, ``_fluxes_of`` and ``update``, for one
medium; ``mixture_stepper.advance_stack``, the kernels it takes, ``update_stack`` and
``_stage``, and ``diagnostics`` for two phases), for the
time loop the entry of the scene's own records (a law, a face flux, a bed: each compiles
its own entry, graflow.numerics.records), wherever
numba's cache locator puts it (``__pycache__`` beside the module, a user cache directory
when the package is not writable, or ``NUMBA_CACHE_DIR``), and accepts an entry only when
numba would: same source stamp, same bytecode, same CPU. The kernels these call as globals
are linked into the cached code, so their own caches do not matter.
"""

from __future__ import annotations

from collections.abc import Iterable

from graflow.compile_ahead import is_cached
from graflow.compile_ahead import leading_types as stepper_leading_types

#: the notice, for whoever shows it: the compile part of a cold first run on the 2-core
#: development machine (AMD EPYC, 2026-12-25; workflows/first_run.py, the cold run's wall
#: time less the warm run's: workflows/results/first_run_layer_ahead.json, both media
#: compiling on two cores, pure fluid 4.3-7.0 s, pure grains 5.1-6.7 s;
#: first_run_first_class.json, the saturated column 17.0-18.7 s; a machine's single-core
#: speed scales it; under 80 characters, a console line)
MESSAGE = "compiling kernels (first run only: about 5 s, 18 s with two phases)"


def entries(path) -> list[tuple]:
    """``(kernel, leading argument types)`` of each cache entry a run of the path object
    ``path`` loads: the time loop for its records and the kernels it takes as first-class
    functions, each for its whole signature (graflow.numerics.layer_loop,
    graflow.numerics.mixture_stepper.time_loop); for two phases also the diagnostics for
    any types (None)."""
    if hasattr(path, "U"):  # graflow.two_phase.TwoPhaseStepper
        from graflow.numerics import mixture_stepper as ms

        return [(ms.advance_stack, stepper_leading_types(path)),
                (ms.update_stack, tuple(ms.update_signature(path.U, path.records).args)),
                (ms._stage, tuple(ms.stage_signature(path.U, path.records).args)),
                (ms.diagnostics, None)]
    from graflow.numerics import layer_loop, stepper

    return [(stepper.advance, stepper_leading_types(path)),
            (stepper._fluxes_of, tuple(layer_loop.fluxes_signature(path.records).args)),
            (stepper.update, tuple(layer_loop.update_signature(path.records).args))]


def kernels(scene) -> tuple:
    """The jitted kernels a run of ``scene`` calls from Python (:func:`entries`)."""
    from graflow.solver import stepper_for

    return tuple(kernel for kernel, _ in entries(stepper_for(scene)[0]))


def will_compile(scenes: Iterable) -> bool:
    """True when some kernel the runs of ``scenes`` need is known not to be cached for
    their records (a scene whose path cannot be told counts as cached: the notice never
    fails a run)."""
    checked: dict[tuple, bool | None] = {}
    for scene in scenes:
        try:
            from graflow.solver import stepper_for

            needed = entries(stepper_for(scene)[0])
        except Exception:  # noqa: BLE001 - not a scene the solver knows: no notice
            continue
        for kernel, first in needed:
            key = (id(kernel), first)
            if key not in checked:
                checked[key] = is_cached(kernel, first)
    return any(v is False for v in checked.values())
