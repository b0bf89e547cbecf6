"""Where graflow reads measured data: one resolution order for every case and campaign.

The data directory is the first of

1. the directory given explicitly (``graflow experiment --data-dir DIR``,
   ``run_campaign(..., data_dir=DIR)``); a relative path is taken from the current directory;
2. the environment variable ``GRAFLOW_DATA_DIR``;
3. the measurements installed with graflow (the package data ``graflow/data``: the
   repository's ``data/`` in a source checkout, a copy of it in an installed wheel).

Each case reads its own folder in it, ``<data directory>/<case>/`` (``data/README.md``
describes the layout). The first directory given is used alone: graflow does not fall back
to a later one for a case whose folder is missing there. ``graflow examples DEST --data``
copies the installed measurements into ``DEST/data`` as a starting point for a directory of
one's own.
"""

from __future__ import annotations

import atexit
import contextlib
import os
from collections.abc import Iterator
from importlib import resources
from pathlib import Path

ENV = "GRAFLOW_DATA_DIR"

_stack: list[Path] = []  # directories set by `using`, innermost last


def packaged() -> Path:
    """The folder of the measurements installed with graflow (package data ``graflow/data``)."""
    root = resources.files("graflow") / "data"
    if isinstance(root, Path):
        return root
    # a package imported from an archive: extract the folder once per process
    stack = contextlib.ExitStack()
    atexit.register(stack.close)
    return Path(stack.enter_context(resources.as_file(root)))


def data_dir(explicit: str | Path | None = None) -> Path:
    """The data directory: ``explicit``, else the one set by :func:`using`, else
    ``$GRAFLOW_DATA_DIR``, else :func:`packaged`."""
    if explicit is not None and str(explicit) != "":
        return Path(explicit).expanduser()
    if _stack:
        return _stack[-1]
    env = os.environ.get(ENV, "").strip()
    if env:
        return Path(env).expanduser()
    return packaged()


def case_dir(case: str, explicit: str | Path | None = None) -> Path:
    """``<data directory>/<case>``."""
    return data_dir(explicit) / case


@contextlib.contextmanager
def using(directory: str | Path | None) -> Iterator[Path]:
    """Within the block, :func:`data_dir` without an argument gives ``directory`` (a campaign
    sets the directory it was given for the cases it builds and scores); with None, the
    directory the resolution order gives."""
    resolved = data_dir(directory)
    _stack.append(resolved)
    try:
        yield resolved
    finally:
        _stack.pop()
