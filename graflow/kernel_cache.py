"""Whether a run will compile its numba kernels (the command line's "compiling kernels"
notice).

The solver's kernels are ``@njit(cache=True)``: the first process compiles them (tens of
seconds) and writes numba's on-disk cache, later processes load it (well under a second).
:func:`will_compile` tells the two apart without compiling or loading anything: it reads
numba's cache index of each kernel a scene's path calls from Python (``stepper.advance`` for
one medium; ``mixture_stepper.advance_stack`` and ``diagnostics`` for two phases) wherever
numba's cache locator puts it (``__pycache__`` beside the module, a user cache directory
when the package is not writable, or ``NUMBA_CACHE_DIR``), and accepts an entry only when
numba would: same source stamp, same bytecode, same CPU. The kernels these call are linked
into the cached code, so their own caches do not matter.
"""

from __future__ import annotations

from collections.abc import Iterable

#: the notice, for whoever shows it: the CPU time of a cold run's compile on the 2-core
#: development machine (workflows/first_run.py, workflows/results/first_run.json: pure
#: fluid and pure grains 29-31 s, the saturated column 103 s; a machine's single-core
#: speed scales it; under 80 characters, a console line)
MESSAGE = "compiling kernels (first run only: about 40 s, 60 s with two phases)"


def kernels(scene) -> tuple:
    """The jitted kernels a run of ``scene`` calls from Python."""
    from graflow.solver import needs_two_phase

    if needs_two_phase(scene):
        from graflow.numerics import mixture_stepper

        return (mixture_stepper.advance_stack, mixture_stepper.diagnostics)
    from graflow.numerics import stepper

    return (stepper.advance,)


def is_cached(kernel) -> bool | None:
    """True when ``kernel`` is compiled in this process or numba's cache holds an entry this
    process can load; False when it will be compiled; None when that cannot be told (a
    kernel without an on-disk cache, a numba whose cache internals differ)."""
    try:
        if kernel.overloads:
            return True
        cache = kernel._cache
        index = cache._cache_file._load_index()  # {} when missing or stale
        codegen = kernel.targetctx.codegen()
        return any(cache._index_key(key[0], codegen) == key for key in index)
    except Exception:  # noqa: BLE001 - a notice is never worth a failed run
        return None


def will_compile(scenes: Iterable) -> bool:
    """True when some kernel the runs of ``scenes`` need is known not to be cached (a
    scene whose path cannot be told counts as cached: the notice never fails a run)."""
    checked: dict[int, bool | None] = {}
    for scene in scenes:
        try:
            needed = kernels(scene)
        except Exception:  # noqa: BLE001 - not a scene the solver knows: no notice
            continue
        for kernel in needed:
            if id(kernel) not in checked:
                checked[id(kernel)] = is_cached(kernel)
    return any(v is False for v in checked.values())
