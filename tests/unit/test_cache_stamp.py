"""graflow.jit's cache stamp: a kernel recompiles when any kernel source changes, not only
its own file (numba's own rule), so an edited closure never runs as its stale cached copy."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from numba import njit
from numba.core.registry import CPUDispatcher

from graflow import jit
from tests.unit.test_jit import _kernels


def test_every_kernel_carries_the_digest_of_all_kernel_sources():
    assert jit.SOURCES_STAMPED  # this numba's cache internals are the ones graflow knows
    sources = jit._sources(jit.KERNEL_DIRS, (Path(jit.__file__).resolve(),))
    names = {p.name for p in sources}
    assert {"jit.py", "elementary.py", "mixture_stepper.py", "stepper.py"} <= names
    digest = jit.sources_digest(sources)
    kernels = _kernels()
    assert len(kernels) > 40
    for name, k in kernels:
        locator = k._cache._impl._locator
        assert isinstance(locator, jit._SourcesStamp), name
        assert k._cache._cache_file._source_stamp[1] == digest, name


def test_a_function_outside_the_kernel_packages_keeps_numbas_stamp():
    @njit(cache=True)
    def here(x):
        return x + 1.0

    assert isinstance(here, CPUDispatcher)
    assert not isinstance(here._cache._impl._locator, jit._SourcesStamp)


def test_the_digest_changes_with_any_byte_of_any_source(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("K = 1.0\n")
    b.write_text("def f():\n    return 1\n")
    before = jit.sources_digest([a, b])
    assert jit.sources_digest([a, b]) == before  # the same files, the same digest
    a.write_text("K = 2.0\n")  # same size: the mtime tells the change
    os.utime(a, ns=(a.stat().st_atime_ns, a.stat().st_mtime_ns + 1_000_000))
    assert jit.sources_digest([a, b]) != before


KERNEL = """
import sys
from graflow import jit
sys.path.insert(0, sys.argv[1])
jit.install_sources_stamp([sys.argv[1]])
import kern
print(kern.g())
"""


def test_an_edited_helper_reaches_the_cached_kernel_that_inlines_it(tmp_path):
    # kern.g is cached and inlines helper.f, defined in another file (as the stepper inlines
    # physics.elementary.inverse_cube_root): after an edit of helper.py alone, numba's own
    # stamp would load g's stale code; the stamp of all sources recompiles it
    (tmp_path / "helper.py").write_text(textwrap.dedent("""
        from numba import njit
        K = 1.0
        @njit(inline="always")
        def f():
            return K
        """))
    (tmp_path / "kern.py").write_text(textwrap.dedent("""
        from numba import njit
        from helper import f
        @njit(cache=True)
        def g():
            return f() + 0.5
        """))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(jit.__file__).parents[1]),
                                                       os.environ.get("PYTHONPATH", "")])}
    env.pop("NUMBA_CACHE_DIR", None)  # the cache beside the sources, in tmp_path

    def value():
        out = subprocess.run([sys.executable, "-c", KERNEL, str(tmp_path)], env=env,
                             capture_output=True, text=True, check=True)
        return float(out.stdout.split()[-1])

    assert value() == 1.5
    assert list((tmp_path / "__pycache__").glob("kern.g-*.nbi"))  # g was cached
    assert value() == 1.5  # loaded from the cache
    helper = tmp_path / "helper.py"
    helper.write_text(helper.read_text().replace("K = 1.0", "K = 2.0"))
    os.utime(helper, ns=(helper.stat().st_atime_ns, helper.stat().st_mtime_ns + 1_000_000))
    assert value() == 2.5
