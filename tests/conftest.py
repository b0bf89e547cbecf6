"""Settings shared by the whole suite."""

import importlib.util
import os
import sys
from pathlib import Path

from hypothesis import settings

# Hypothesis tests check values, not speed: a numba kernel compiled (or loaded from its cache)
# inside the first example, or a machine busy with other work, must not fail a test on
# hypothesis' default 200 ms deadline (seen: 383 ms for a cold Manning kernel, 0.03 ms warm).
settings.register_profile("graflow", deadline=None)
settings.load_profile("graflow")

# Every process a test starts (graflow run in a subprocess, the fork server of the kill tests,
# dask workers, `python -c` probes) imports the graflow this process imports. Without this, a
# subprocess whose working directory is not the repository imports the installed copy when
# graflow is installed non-editable (as in CI): the same code under another path, so numba
# compiles every kernel a second time for it (measured in CI: 184 s of the fork server's
# start and 149 s of the next two-phase test in this process). The wheel test
# (tests/cli/test_installed.py) builds its own environment without PYTHONPATH.
_GRAFLOW_ROOT = str(Path(importlib.util.find_spec("graflow").origin).resolve().parents[1])
_path = os.environ.get("PYTHONPATH", "")
if _GRAFLOW_ROOT not in _path.split(os.pathsep):
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (_GRAFLOW_ROOT, _path) if p)


# The workflow scripts (workflows/*.py) that tests exercise are imported by name
# (``import dt_convergence``), as the scripts import each other's helpers: one place instead of
# a spec loader in every test file.
_WORKFLOWS = str(Path(__file__).resolve().parents[1] / "workflows")
if _WORKFLOWS not in sys.path:
    sys.path.insert(0, _WORKFLOWS)


def pytest_collection_modifyitems(session, config, items):
    """The installed-wheel tests run last: they seed the installed copy's numba cache from
    the repository's (tests/cli/test_installed.py), which the rest of the suite has filled by
    then; run first on a cold cache they compiled every kernel again (259 s in CI)."""
    last = [item for item in items if item.path.name == "test_installed.py"]
    if last:
        items[:] = [item for item in items if item.path.name != "test_installed.py"] + last
