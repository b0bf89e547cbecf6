"""The result store of a sweep or campaign: one file per member, keyed by its scene.

A member's key is the SHA-256 of its fully resolved scene (canonical JSON, defaults
included), the graflow version and a fingerprint of the source that computes a run
(:func:`source_fingerprint`), so a rerun finds exactly the members whose results it can
reuse, and an edited solver reuses nothing. Each record is a NumPy ``.npz`` archive (no pickles) written atomically
(temporary file + ``os.replace``): the solver's raw arrays of a run that completed or blew
up, or only the diagnostic of a member that raised. Files whose names start with a dot are
unfinished writes and are ignored.
"""

from __future__ import annotations

import functools
import hashlib
import io
import json
import os
import socket
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from graflow._version import __version__

__all__ = ["MemberRecord", "Store", "member_key", "record_bytes", "record_from_bytes"]

#: Status of a member: the run completed, blew up (NaN or negative thickness; its arrays
#: are kept up to the last good state) or raised (no arrays, only its diagnostic).
STATUSES = ("completed", "blew_up", "failed")
_STATIC = ("x", "bed_inclination", "bed_curvature", "bed_horizontal_position",
           "bed_elevation", "times", "gauge_x", "gauge_times")


#: Parts of the graflow package that cannot change a run's raw result given its scene
#: (presentation, output encoding, orchestration, the cases that build scenes, their data);
#: every other module is part of the source fingerprint.
_NOT_IN_FINGERPRINT = ("cli.py", "display.py", "plotting.py", "kernel_cache.py", "campaign",
                       "comparison", "io", "sweep", "tradeoff", "experiments", "data",
                       "examples.py", "datadir.py")


@functools.lru_cache(maxsize=1)
def source_fingerprint() -> str:
    """SHA-256 of the source of the graflow modules that compute a run (solver, numerics,
    physics, schemas, ...): a changed kernel changes every key, even at the same version."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in _NOT_IN_FINGERPRINT:
            continue
        digest.update(rel.as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def member_key(scene: Any) -> str:
    """Hash of the fully resolved scene, the graflow version and the source fingerprint."""
    text = json.dumps({"graflow": __version__, "source": source_fingerprint(),
                       "scene": json.loads(scene.to_json())},
                      sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass
class MemberRecord:
    """What a member left: its status, diagnostic, wall time and (unless it raised) the
    solver's :class:`graflow.result.RunResult`."""

    key: str
    status: str
    diagnostic: str
    wall_time: float
    result: Any = None  # RunResult, or None for a member that raised
    reused: bool = False  # read from the store instead of run
    lost: bool = False  # its worker died: not stored, a rerun redoes it
    extra: dict = field(default_factory=dict)  # what the caller stored with it (JSON)


def record_bytes(key: str, status: str, diagnostic: str, wall_time: float, result,
                 extra: dict | None = None) -> bytes:
    """The ``.npz`` archive of a member's outcome (``extra``: JSON-able data kept with it,
    e.g. the repeated timings of a work-precision study)."""
    meta: dict[str, Any] = {"key": key, "status": status, "diagnostic": diagnostic,
                            "wall_time": float(wall_time), "graflow_version": __version__,
                            "host": socket.gethostname(), "pid": os.getpid()}
    if extra:
        meta["extra"] = extra
    arrays: dict[str, np.ndarray] = {}
    if result is not None:
        meta |= {"scene": result.scene.to_json(), "gauge_names": list(result.gauge_names),
                 "paths": list(result.paths), "steps": int(result.steps),
                 "solver_wall_time": float(result.wall_time), "solver_status": result.status,
                 "failure": None if result.failure is None else asdict(result.failure),
                 "fields": list(result.fields), "gauge_fields": list(result.gauge_fields)}
        for name in _STATIC:
            arrays[name] = np.asarray(getattr(result, name))
        for i, (name, a) in enumerate(result.fields.items()):
            arrays[f"field_{i}"] = np.asarray(a)
        for i, (name, a) in enumerate(result.gauge_fields.items()):
            arrays[f"gauge_{i}"] = np.asarray(a)
    arrays["meta"] = np.array(json.dumps(meta))
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **arrays)
    return buffer.getvalue()


def record_from_bytes(data: bytes) -> MemberRecord:
    """The :class:`MemberRecord` of an archive made by :func:`record_bytes`."""
    from graflow.result import FailureDiagnostic, RunResult
    from graflow.schemas import Scene

    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        meta = json.loads(str(z["meta"][()]))
        result = None
        if "scene" in meta:
            failure = meta["failure"]
            result = RunResult(
                scene=Scene.from_json(meta["scene"]),
                **{name: z[name] for name in _STATIC if name not in ("gauge_x", "gauge_times")},
                fields={n: z[f"field_{i}"] for i, n in enumerate(meta["fields"])},
                gauge_names=list(meta["gauge_names"]),
                gauge_x=z["gauge_x"], gauge_times=z["gauge_times"],
                gauge_fields={n: z[f"gauge_{i}"] for i, n in enumerate(meta["gauge_fields"])},
                paths=tuple(meta["paths"]), steps=int(meta["steps"]),
                wall_time=float(meta["solver_wall_time"]), status=meta["solver_status"],
                failure=None if failure is None else FailureDiagnostic(**failure))
    return MemberRecord(key=meta["key"], status=meta["status"],
                        diagnostic=meta["diagnostic"], wall_time=float(meta["wall_time"]),
                        result=result, extra=dict(meta.get("extra") or {}))


class Store:
    """A directory of member records (created on the first write)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def path(self, key: str) -> Path:
        return self.root / f"{key}.npz"

    def keys(self) -> set[str]:
        if not self.root.is_dir():
            return set()
        return {p.stem for p in self.root.glob("*.npz") if not p.name.startswith(".")}

    def load(self, key: str) -> MemberRecord | None:
        """The record of ``key``, or None when there is none (or it cannot be read: a
        record damaged outside graflow is run again)."""
        path = self.path(key)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return None
        try:
            record = record_from_bytes(data)
        except Exception:  # noqa: BLE001 - an unreadable record is redone, never fatal
            return None
        record.reused = True
        return record

    def write(self, key: str, data: bytes) -> Path:
        """Store the archive ``data`` under ``key`` atomically."""
        from graflow.io.netcdf import atomic_path

        self.root.mkdir(parents=True, exist_ok=True)
        target = self.path(key)
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
        return target
