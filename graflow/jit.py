"""How graflow's kernels are compiled (numba): the decorators, defined once.

Every kernel is ``@njit(cache=True, error_model="numpy")``; the small per-cell helpers add
``inline="always"`` (docs/contributing.md, "Kernels: what they look like"). A kernel that
only reads and writes arrays its caller owns, and allocates none, is :data:`borrowing_kernel`:
compiled without numba's reference counting (NRT).

Why: numba increments and decrements an atomic reference count for each array a function
holds, and its pruning pass removes those pairs only where they meet in straight-line code
(numba issues #2345, #2350). Each inlined helper that takes an array (the stage value ``e``
of a cell, the state ``U``) inside a branchy per-cell loop kept a pair, about a dozen
per cell and stage: 33 % of the two-phase kernel's samples were in ``NRT_incref`` and
``NRT_decref`` (``perf``, saturated benchmark scene, N = 1e4; docs/numerics.md). Without
NRT the arrays are borrowed: the caller (a Python object or an allocating kernel) keeps
them alive for the whole call, which is true of every kernel below ``advance`` and
``advance_stack``. A borrowing kernel that allocates an array does not compile (numba's
typing has no ``np.empty`` without NRT: a TypingError), so that rule cannot be broken
silently. Nor may a borrowing kernel return an array: a view it hands back carries no
reference of its own, and a counting caller would release it once too often. None does.
``tests/unit/test_jit.py`` checks which kernels borrow, that none returns an array, and that
a borrowing kernel holds no NRT call where an ordinary one does.

``_nrt`` is numba's option for this (its maintainers' own fix in #2345 and #2350); it is
not in numba's public documentation, so :data:`HAS_NRT_OPTION` records whether the
installed numba accepts it, and without it a borrowing kernel is an ordinary kernel (same
numbers, the reference counts back).
"""

from numba import njit

KERNEL_OPTIONS = {"cache": True, "error_model": "numpy"}


def _accepts_nrt_option() -> bool:
    """Whether this numba maps the ``_nrt`` option onto its compiler flags (numba does not
    check a jit option until it compiles, so an option it dropped would pass unnoticed)."""
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:  # pragma: no cover - a numba that moved it
        return False
    return getattr(CPUTargetOptions, "_nrt", None) is not None


HAS_NRT_OPTION = _accepts_nrt_option()

#: the options of a borrowing kernel: a kernel's, without reference counting (module notes)
BORROWING_OPTIONS = {**KERNEL_OPTIONS, **({"_nrt": False} if HAS_NRT_OPTION else {})}

#: ``@njit(cache=True, error_model="numpy")`` without reference counting (module notes)
borrowing_kernel = njit(**BORROWING_OPTIONS)

#: the kernels that allocate their scratch and so keep reference counting: the two time loops
#: (numerics.stepper.advance, numerics.mixture_stepper.advance_stack) and the two-phase
#: diagnostics; every other non-inlined kernel of graflow.numerics and graflow.physics
#: borrows (tests/unit/test_jit.py)
ALLOCATING_KERNELS = ("graflow.numerics.stepper.advance",
                      "graflow.numerics.mixture_stepper.advance_stack",
                      "graflow.numerics.mixture_stepper.diagnostics")
