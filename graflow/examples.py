"""The example scenes and measurements installed with graflow, and copying them into a folder
(``graflow examples DEST``).

The scenes are the package data ``graflow/experiments/scenes/*.yaml`` (the repository's
``experiments/scenes/``), the measurements the package data ``graflow/data`` (the
repository's ``data/``, see :mod:`graflow.datadir`); both are read with
:mod:`importlib.resources`.
"""

from __future__ import annotations

from importlib import resources
from importlib.abc import Traversable
from pathlib import Path

SCENE_SUFFIXES = (".yaml", ".yml", ".toml", ".json")


class ExamplesError(Exception):
    """The destination cannot take the examples; nothing was written."""


def scenes() -> dict[str, Traversable]:
    """File name → the installed example scene, sorted by name."""
    folder = resources.files("graflow.experiments") / "scenes"
    found = {f.name: f for f in folder.iterdir()
             if f.is_file() and f.name.endswith(SCENE_SUFFIXES)}
    return dict(sorted(found.items()))


def _tree(folder: Traversable, prefix: str = "") -> dict[str, Traversable]:
    out: dict[str, Traversable] = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        name = f"{prefix}{entry.name}"
        if entry.is_dir():
            if entry.name != "__pycache__":
                out |= _tree(entry, f"{name}/")
        elif entry.is_file():
            out[name] = entry
    return out


def measurements() -> dict[str, Traversable]:
    """Relative path (``webb-2024/README.md``, ...) → the installed measurement file."""
    return _tree(resources.files("graflow") / "data")


def plan(dest: Path, data: bool = False) -> dict[Path, Traversable]:
    """Each destination file → its source: the scenes in ``dest``, with ``data`` the
    measurements under ``dest/data``."""
    out = {dest / name: src for name, src in scenes().items()}
    if data:
        out |= {dest / "data" / Path(name): src for name, src in measurements().items()}
    return out


def copy_examples(dest: str | Path, overwrite: bool = False, data: bool = False
                  ) -> list[Path]:
    """Copy the example scenes (with ``data`` also the measurements, into ``dest/data``) into
    ``dest``, created if missing; returns the files written.

    Raises :class:`ExamplesError` before writing anything when ``dest`` is not a directory
    or, without ``overwrite``, when a file to be written exists; OSError when writing fails.
    """
    dest = Path(dest)
    if dest.exists() and not dest.is_dir():
        raise ExamplesError(f"{dest} exists and is not a directory")
    files = plan(dest, data)
    clash = sorted(str(p) for p in files if p.exists() or p.is_symlink())
    if clash and not overwrite:
        shown = ", ".join(clash[:5]) + (f" and {len(clash) - 5} more" if len(clash) > 5 else "")
        raise ExamplesError(f"{shown} already exist{'s' if len(clash) == 1 else ''} "
                            "(--overwrite replaces them)")
    blocked = sorted(str(p) for p in files if p.is_dir())
    if blocked:
        raise ExamplesError(f"{', '.join(blocked)}: a directory where a file goes")
    written = []
    for path, src in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_symlink():
            path.unlink()
        path.write_bytes(src.read_bytes())
        written.append(path)
    return written
