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

Every kernel of graflow.numerics and graflow.physics also carries, in its numba cache stamp,
the digest of all their sources and of this module (:func:`install_sources_stamp`, below):
numba alone recompiles a kernel only when its own file changes, and would load a stale copy
of a closure edited in another file.
"""

import functools
import hashlib
from pathlib import Path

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


# --- one cache stamp for all kernel sources --------------------------------------------------
# numba keys a cached kernel by its own source file only. A kernel inlines, or links into its
# cached code, functions and constants of other modules (the stepper inlines
# physics.elementary.inverse_cube_root, update_stack links every source step), and when one of
# those changes numba loads the stale code without a word: an edited friction law would run
# as the old one. So every kernel of graflow.numerics and graflow.physics carries the digest
# of all their sources (and of this module, whose options they are compiled with) in its
# stamp: editing any of them recompiles every kernel once. An installed graflow's files do
# not change, so its caches stay valid; only a working tree pays for its own edits
# (docs/contributing.md, "The numba cache").

#: the directories whose modules define kernels (their .py files, with this one, make the
#: digest)
KERNEL_DIRS = (Path(__file__).resolve().parent / "numerics",
               Path(__file__).resolve().parent / "physics")


def _sources(dirs, extra) -> tuple:
    return tuple(sorted(p for d in dirs for p in Path(d).glob("*.py"))) + tuple(extra)


@functools.lru_cache(maxsize=None)
def _digest_of(stats: tuple) -> str:
    h = hashlib.sha256()
    for path, _mtime, _size in stats:
        h.update(Path(path).name.encode() + b"\0" + Path(path).read_bytes() + b"\0")
    return h.hexdigest()


def sources_digest(paths) -> str:
    """sha256 of the names and bytes of ``paths`` (hashed again once a file's mtime or size
    changes, as numba does for one file)."""
    stats = []
    for p in paths:
        st = Path(p).stat()
        stats.append((str(p), st.st_mtime_ns, st.st_size))
    return _digest_of(tuple(stats))


class _SourcesStamp:
    """Mixin for a numba cache locator: for a function defined in one of ``dirs``, the stamp
    is numba's own (its file) and the digest of every source of ``dirs`` and ``extra``."""

    dirs: tuple = ()
    extra: tuple = ()
    #: the digest, taken once per process at the first kernel decorated (all of graflow's
    #: are decorated at import; a glob and 20 stats for each of the 147 cached kernels took
    #: the import of the two steppers from 0.31 to 0.41 s)
    digest: str | None = None

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            parent = Path(py_file).resolve().parent
        except (OSError, TypeError):
            return None
        if not any(parent == Path(d).resolve() for d in cls.dirs):
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        cls = type(self)
        if cls.digest is None:
            cls.digest = sources_digest(_sources(self.dirs, self.extra))
        return (super().get_source_stamp(), cls.digest)


def _numba_locators():
    """numba's cache implementation and the three file-backed locators it tries first
    (numba 0.68 names them without the leading underscore of earlier versions); None where
    this numba has none of them."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - a numba that moved it
        return None
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    names = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
    bases = [getattr(caching, n, None) or getattr(caching, "_" + n, None) for n in names]
    if impl is None or not hasattr(impl, "_locator_classes") or None in bases:
        return None
    return impl, bases


def install_sources_stamp(dirs, extra=()) -> bool:
    """Give every kernel defined in ``dirs`` the stamp of :class:`_SourcesStamp` (numba's
    locators, in numba's order, in front of its own list); False where this numba's cache
    internals differ (then numba's own stamp, as before). Must run before the kernels are
    decorated: numba picks a kernel's locator then."""
    found = _numba_locators()
    if found is None:
        return False
    impl, bases = found
    attrs = {"dirs": tuple(Path(d) for d in dirs), "extra": tuple(Path(p) for p in extra)}
    ours = [type("Stamped" + b.__name__.lstrip("_"), (_SourcesStamp, b), dict(attrs))
            for b in bases]
    impl._locator_classes = ours + list(impl._locator_classes)
    return True


#: whether graflow's kernels carry the digest of all kernel sources in their cache stamp
#: (graflow.numerics and graflow.physics import this module first, from their __init__)
SOURCES_STAMPED = install_sources_stamp(KERNEL_DIRS, extra=(Path(__file__).resolve(),))
