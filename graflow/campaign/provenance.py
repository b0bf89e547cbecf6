"""Where and with what a campaign ran: versions, graflow's own git commit, machine,
timestamps."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from graflow._version import __version__

#: distributions whose versions are recorded (distribution name -> import name)
PACKAGES = {"numpy": "numpy", "numba": "numba", "xarray": "xarray", "netCDF4": "netCDF4",
            "pydantic": "pydantic"}


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def package_version(dist: str, module: str | None = None) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        pass
    try:
        return str(getattr(__import__(module or dist), "__version__"))
    except Exception:  # noqa: BLE001 - provenance never fails a campaign
        return None


def _git(args: list[str], cwd: Path) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                             timeout=10, check=False)
    except (OSError, subprocess.SubprocessError, ValueError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def source_dir() -> Path:
    """The directory of the graflow package actually imported (``graflow/``)."""
    return Path(__file__).resolve().parents[1]


def git_state(source: Path | None = None) -> tuple[str | None, bool | None]:
    """``(commit, dirty)`` of the git checkout that holds and tracks the graflow source in
    ``source`` (default: :func:`source_dir`, the package imported), ``(None, None)`` when
    that source is not tracked by git (an installed wheel, even one inside some other
    repository, e.g. a venv in a project's tree; no git executable). The current directory
    plays no part: a campaign run from inside another repository records graflow's commit.
    ``dirty`` is whether tracked files of that checkout differ from the commit."""
    where = source_dir() if source is None else Path(source)
    if not where.is_dir():
        return None, None
    # the package must be tracked by the repository around it, not merely lie inside one
    if _git(["ls-files", "--error-unmatch", "--", "__init__.py"], where) is None:
        return None, None
    commit = _git(["rev-parse", "HEAD"], where)
    if not commit:
        return None, None
    status = _git(["status", "--porcelain", "--untracked-files=no"], where)
    return commit, (None if status is None else bool(status))


def origin(commit: str | None) -> str:
    """How the graflow source was found, for the reader of a report."""
    if commit is not None:
        return "git checkout"
    return f"no git (installed graflow {__version__})"


def environment() -> dict:
    """Everything of the provenance that does not depend on the runs."""
    commit, dirty = git_state()
    return {
        "graflow_version": __version__,
        "graflow_source": str(source_dir()),
        "graflow_origin": origin(commit),
        "git_commit": commit,
        "git_dirty": dirty,
        "versions": {dist: package_version(dist, module) for dist, module in PACKAGES.items()}
        | {"python": platform.python_version()},
        "python_executable": sys.executable,
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "command": list(sys.argv),
    }
