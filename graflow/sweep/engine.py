"""The engine that runs many scenes: in this process, or on dask.distributed workers.

:class:`Engine` runs a mapping ``label -> scene`` and returns each label's
:class:`~graflow.sweep.store.MemberRecord`. Members are keyed by their scene
(:func:`~graflow.sweep.store.member_key`): two labels with one scene run once, and a member
whose record is already in the store is read back instead of run (a member recorded as
failed or blown up only with ``retry_failed``). Each record is written to the store by this
process as soon as its member finishes, so a rerun after the process or a worker was killed
redoes only the members that had not finished.

Where the members run:

* ``workers=0``: one after the other in this process (with per-run progress);
* ``scheduler`` (or the environment variable ``GRAFLOW_SCHEDULER``): the dask.distributed
  scheduler at that address (any cluster: ``dask scheduler`` + ``dask worker``, a
  dask-jobqueue cluster, ...);
* otherwise a ``LocalCluster`` of ``workers`` single-threaded worker processes (default: one
  per core).

Every worker is a process of its own that loads the numba kernels from their on-disk cache;
when that cache is cold, one member runs first (its worker compiles and writes the cache) and
the rest follow.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from graflow.sweep.store import MemberRecord, Store, member_key, record_bytes, record_from_bytes

__all__ = ["SCHEDULER_ENV", "Engine", "EngineSummary", "SchedulerUnreachable",
           "compute_member"]

#: Environment variable naming the dask scheduler to submit to (``tcp://host:port``).
SCHEDULER_ENV = "GRAFLOW_SCHEDULER"

#: progress(label, simulated time, end time, steps) of a member run in this process
RunProgress = Callable[[str, float, float, int], None]
#: count(label, done, total): members finished of those to run
CountProgress = Callable[[str, int, int], None]


def _compute(scene, key: str, progress=None) -> bytes:
    """Run ``scene`` and return its record archive (a member that raises is recorded with
    its exception, never raised)."""
    from graflow import solver

    start = time.perf_counter()
    try:
        result = solver.run(scene, progress=progress)
    except Exception as exc:  # noqa: BLE001 - a member's failure is recorded, not raised
        return record_bytes(key, "failed", f"{type(exc).__name__}: {exc}",
                            time.perf_counter() - start, None)
    if result.status == "completed":
        status, diagnostic = "completed", ""
    else:
        status = "blew_up"
        diagnostic = result.failure.message if result.failure is not None else "run failed"
    return record_bytes(key, status, diagnostic, float(result.wall_time), result)


def compute_member(scene_json: str, key: str) -> bytes:
    """What a dask worker runs: the member of scene ``scene_json``; its record archive."""
    from graflow.schemas import Scene

    return _compute(Scene.from_json(scene_json), key)


class SchedulerUnreachable(RuntimeError):
    """The dask scheduler named by ``scheduler`` (or GRAFLOW_SCHEDULER) did not answer."""


@dataclass
class EngineSummary:
    """What an engine did so far: members read from the store, run, lost (a worker died
    and dask gave up on the member: not stored, a rerun redoes it)."""

    reused: int = 0
    ran: int = 0
    retried: int = 0
    lost: int = 0
    reused_failed: int = 0
    ran_labels: list[str] = field(default_factory=list)


def _has_dashboard() -> bool:
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


class Engine:
    """Runs members (see the module docstring); a context manager that closes the cluster
    it started."""

    def __init__(self, store: Store | None = None, workers: int | None = None,
                 scheduler: str | None = None, retry_failed: bool = False,
                 progress: RunProgress | None = None, count: CountProgress | None = None,
                 note: Callable[[str], None] | None = None):
        if workers is not None and workers < 0:
            raise ValueError(f"workers: must be >= 0 (got {workers})")
        if scheduler is None and workers != 0:
            scheduler = os.environ.get(SCHEDULER_ENV) or None
        self.store = store
        self.workers = workers
        self.scheduler = scheduler
        self.retry_failed = retry_failed
        self.progress = progress
        self.count = count
        self.note = note or (lambda text: None)
        self.summary = EngineSummary()
        self.dashboard: str | None = None
        self._client = None
        self._cluster = None
        self._done: dict[str, MemberRecord] = {}

    @property
    def in_process(self) -> bool:
        return self.workers == 0 and self.scheduler is None

    def describe(self) -> str:
        if self.in_process:
            return "in this process"
        if self.scheduler is not None:
            return f"on the dask scheduler {self.scheduler}"
        return f"on a local dask cluster of {self.workers or os.cpu_count() or 1} workers"

    # -- dask ------------------------------------------------------------------------------

    def client(self):
        """The dask client (the cluster is started on first use)."""
        if self._client is not None:
            return self._client
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:  # waits distributed.comm.timeouts.connect (dask config, 30 s by default)
                self._client = Client(self.scheduler)
            except (OSError, ValueError, TypeError) as exc:
                raise SchedulerUnreachable(
                    f"cannot reach the dask scheduler at {self.scheduler!r}: "
                    f"{type(exc).__name__}: {exc}") from None
        else:
            n = self.workers or os.cpu_count() or 1
            self._cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True,
                dashboard_address=":0",  # a free port: other clusters may hold 8787
                silence_logs=logging.ERROR)
            self._client = Client(self._cluster)
        link = None
        if self.scheduler is not None or _has_dashboard():
            try:
                link = self._client.dashboard_link
            except Exception:  # noqa: BLE001 - the dashboard is a convenience
                link = None
        self.dashboard = link
        self.note(f"dask dashboard: {link}" if link else
                  "dask dashboard: not available (it needs bokeh: "
                  "pip install 'graflow[dashboard]')")
        return self._client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> "Engine":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- running ---------------------------------------------------------------------------

    def run(self, scenes: Mapping[str, Any], phase: str = "members") -> dict[str, MemberRecord]:
        """Records of every label of ``scenes`` (label -> Scene), reused or run."""
        keys = {label: member_key(scene) for label, scene in scenes.items()}
        records: dict[str, MemberRecord] = {}
        todo: dict[str, tuple[str, Any]] = {}  # key -> (first label, scene)
        reused = retried = reused_failed = 0
        for label, scene in scenes.items():
            key = keys[label]
            if key in todo or key in records:
                continue
            if key in self._done:  # run (or read) earlier by this engine
                records[key] = self._done[key]
                continue
            record = self.store.load(key) if self.store is not None else None
            if record is not None and record.status != "completed" and self.retry_failed:
                retried += 1
                record = None
            if record is None:
                todo[key] = (label, scene)
            else:
                records[key] = record
                reused += 1
                reused_failed += record.status != "completed"
        total = len(todo) + reused
        if reused:
            where = f" from {self.store.root}" if self.store is not None else ""
            failed = (f"; {reused_failed} of them failed or blew up (--retry-failed reruns "
                      "them)" if reused_failed else "")
            self.note(f"resuming{where}: {reused} of {total} {phase} already done{failed}; "
                      f"running {len(todo)}")
        if retried:
            self.note(f"retrying {retried} {phase} that failed or blew up")
        self.summary.reused += reused
        self.summary.retried += retried
        self.summary.reused_failed += reused_failed
        if todo:
            runner = self._run_here if self.in_process else self._run_dask
            records |= runner(todo, phase)
        self._done |= {k: r for k, r in records.items() if not r.lost}
        return {label: records[keys[label]] for label in scenes if keys[label] in records}

    def _finish(self, key: str, label: str, data: bytes) -> MemberRecord:
        if self.store is not None:
            self.store.write(key, data)
        self.summary.ran += 1
        self.summary.ran_labels.append(label)
        return record_from_bytes(data)

    def _callback(self, label: str):
        def callback(t: float, end: float, steps: int) -> None:
            self.progress(label, t, end, steps)
        return callback

    def _run_here(self, todo: dict[str, tuple[str, Any]], phase: str) -> dict[str, MemberRecord]:
        out = {}
        _start_two_phase_early([scene for _label, scene in todo.values()])
        for done, (key, (label, scene)) in enumerate(todo.items()):
            if self.count is not None:
                self.count(phase, done, len(todo))
            callback = None if self.progress is None else self._callback(label)
            out[key] = self._finish(key, label, _compute(scene, key, callback))
        if self.count is not None:
            self.count(phase, len(todo), len(todo))
        return out

    def _run_dask(self, todo: dict[str, tuple[str, Any]], phase: str) -> dict[str, MemberRecord]:
        from distributed import as_completed

        from graflow import kernel_cache

        client = self.client()
        items = list(todo.items())
        out: dict[str, MemberRecord] = {}
        done = 0
        if self.count is not None:
            self.count(phase, 0, len(items))

        def submit(batch):
            return {client.submit(compute_member, scene.to_json(), key,
                                  key=f"graflow-member-{key}", retries=0): (key, label)
                    for key, (label, scene) in batch}

        def collect(futures):
            nonlocal done
            for future in as_completed(list(futures)):
                key, label = futures[future]
                try:
                    data = future.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker: recorded, not stored
                    self.summary.lost += 1
                    out[key] = MemberRecord(key, "failed",
                                            f"worker lost: {type(exc).__name__}: {exc}",
                                            0.0, None, lost=True)
                else:
                    out[key] = self._finish(key, label, data)
                future.release()
                done += 1
                if self.count is not None:
                    self.count(phase, done, len(items))

        first = 0
        if len(items) > 1 and kernel_cache.will_compile([s for _k, (_l, s) in items[:1]]):
            first = 1  # one worker compiles and writes the cache; the others load it
            collect(submit(items[:1]))
        collect(submit(items[first:]))
        return out


def _start_two_phase_early(scenes: list) -> str | None:
    """Where runs of one medium come first and a two-phase run later (a campaign's dry
    flume before its saturated one), start the helper that compiles the two-phase cell
    update now (:func:`graflow.compile_ahead.start_early`), so that it compiles beside
    the runs before it; returns what that did, or None where there is nothing to gain."""
    from graflow.solver import needs_two_phase

    if len(scenes) < 2 or needs_two_phase(scenes[0]):
        return None
    later = next((s for s in scenes[1:] if needs_two_phase(s)), None)
    if later is None:
        return None
    from graflow.compile_ahead import start_early
    from graflow.two_phase import TwoPhaseStepper

    try:
        stepper = TwoPhaseStepper(later)
    except Exception as exc:  # noqa: BLE001 - the run itself reports a scene that fails
        return f"not started: {type(exc).__name__}: {exc}"
    return start_early(stepper)
