"""One time loop for both solver paths (single medium and two-phase).

:func:`drive` advances a :class:`SteppedPath` from output time to output time in chunks of
steps (the kernels are chunk-invariant: a chunk boundary changes no value), reports
progress, keeps the snapshot of every output time, and offers what a long run needs:

* ``RunHooks.on_output`` is called with an :class:`OutputRecord` at every output time
  reached (t = 0 included, unless the run is resumed), ``on_checkpoint`` at wall-clock
  intervals between output times (``checkpoint_interval``);
* ``RunHooks.resume`` (a :class:`ResumeState`) starts the loop from a saved state instead
  of t = 0: the states of the completed output times, the state to continue from, the
  steps taken and the gauge samples recorded;
* ``RunHooks.should_stop`` is asked after every chunk; when it answers true the loop raises
  :class:`RunInterrupted`.

:class:`StopRequests` turns SIGINT and SIGTERM into :class:`RunInterrupted` at a safe
point: raised at once outside protected regions, after the region inside ``deferred()``
(a file append), or handed to an abandon callback inside ``abandoning()`` (a long write
that must not be interrupted by an exception).
"""

from __future__ import annotations

import contextlib
import contextvars
import signal
import threading
import time as _time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

ProgressCallback = Callable[[float, float, int], None]

#: wall time [s] above which a kernel call halves the steps of the next (a stop request
#: is answered between calls)
MAX_CALL_S = 0.5


class RunInterrupted(BaseException):
    """A run stopped on request (a signal); ``signum`` is the signal number (0: a request
    that is not a signal).  A BaseException, like KeyboardInterrupt: ``except Exception``
    blocks (numba's compiler, the CLI's internal-error guard) let it through."""

    def __init__(self, signum: int = 0):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self.signum else "a stop request"


@dataclass
class OutputRecord:
    """The stepper's state at an output time (or at a checkpoint between output times)."""

    index: int  # position among the scene's output times (a checkpoint: of the last one reached)
    time: float  # simulated time [s]
    steps: int  # steps taken since t = 0
    wall_time: float  # wall time of the run since t = 0 [s], resumed segments included
    state: np.ndarray  # the full stepper state, ghost cells included: (rows, cells)
    gauge_count: int  # gauge samples recorded so far
    gauge_state: np.ndarray  # raw gauge series: (rows, stations, gauge times)
    checkpoint: bool = False
    source: object = None  # the SteppedPath (its ``result`` builds the record's RunResult)


@dataclass
class ResumeState:
    """Where a resumed run continues: ``states`` are the full states of the output times
    ``times`` already completed; the loop continues from ``state`` at ``time`` (the last
    output time, or a later checkpoint)."""

    times: np.ndarray
    states: list[np.ndarray]
    time: float
    state: np.ndarray
    steps: int
    wall_time: float
    gauge_count: int
    gauge_state: np.ndarray


@dataclass
class RunHooks:
    """What the caller of a run can plug into its time loop (all optional)."""

    on_output: Callable[[OutputRecord], None] | None = None
    on_checkpoint: Callable[[OutputRecord], None] | None = None
    checkpoint_interval: float | None = None  # wall-clock seconds between checkpoints
    should_stop: Callable[[], bool] | None = None
    resume: ResumeState | None = None


_ACTIVE: contextvars.ContextVar[RunHooks | None] = contextvars.ContextVar(
    "graflow_run_hooks", default=None)


@contextlib.contextmanager
def hooks_installed(hooks: RunHooks) -> Iterator[RunHooks]:
    """Hand ``hooks`` to every run started in this context that is given none (the
    command line wraps its ``solver.run(scene, progress)`` call in it)."""
    token = _ACTIVE.set(hooks)
    try:
        yield hooks
    finally:
        _ACTIVE.reset(token)


def active_hooks(hooks: RunHooks | None = None) -> RunHooks:
    """``hooks``, else those of :func:`hooks_installed`, else none."""
    if hooks is not None:
        return hooks
    installed = _ACTIVE.get()
    if installed is not None:
        _ACTIVE.set(None)  # for one run only (a run inside a hook gets none)
        return installed
    return RunHooks()


class SteppedPath(Protocol):
    """What :func:`drive` needs of a solver path."""

    def prepare(self) -> None:
        """Called once before the first output: what the path does ahead of its run (the
        two-phase path compiles its kernels on two cores, graflow.compile_ahead)."""

    def advance(self, t: float, t_end: float, max_steps: int) -> tuple[float, int, int]:
        """Advance towards ``t_end`` by at most ``max_steps`` steps: ``(t, steps, code)``."""

    def state(self) -> np.ndarray:
        """A copy of the full state (rows, cells)."""

    def load(self, state: np.ndarray) -> None:
        """Set the full state."""

    gauge_next: int

    def gauge_state(self) -> np.ndarray:
        """The raw gauge series (rows, stations, gauge times), not a copy."""

    def load_gauges(self, raw: np.ndarray, count: int) -> None:
        """Set the raw gauge series and the number of samples taken."""


@dataclass
class LoopEnd:
    """How the loop ended: the time and steps reached, the kernel's code, the output times
    reached and their full states."""

    t: float
    steps: int
    code: int
    times: list[float]
    states: list[np.ndarray]
    wall_time: float = 0.0


def drive(path: SteppedPath, num, ok_code: int, progress: ProgressCallback | None,
          progress_interval: float, hooks: RunHooks | None) -> LoopEnd:
    """Run ``path`` through the scene's output times (``num``: the scene's numerics);
    ``hooks``: see :func:`active_hooks`."""
    hooks = active_hooks(hooks)
    wall0 = _time.perf_counter()
    path.prepare()
    out_times = num.output_time_array()
    resume = hooks.resume
    wall_before = 0.0
    if resume is not None:
        times = [float(v) for v in resume.times]
        states = [s.copy() for s in resume.states]
        path.load(resume.state)
        path.load_gauges(resume.gauge_state, resume.gauge_count)
        t, steps, wall_before = float(resume.time), int(resume.steps), float(resume.wall_time)
    else:
        times, states = [0.0], [path.state()]
        t, steps = 0.0, 0

    def record(index: int, state: np.ndarray, checkpoint: bool = False) -> OutputRecord:
        return OutputRecord(index=index, time=float(t), steps=steps,
                            wall_time=wall_before + _time.perf_counter() - wall0,
                            state=state, gauge_count=int(path.gauge_next),
                            gauge_state=path.gauge_state(), checkpoint=checkpoint,
                            source=path)

    if resume is None and hooks.on_output is not None:
        hooks.on_output(record(0, states[0]))
    code = ok_code
    chunk, last_report = 64, wall0
    last_checkpoint = _time.perf_counter()
    for index in range(len(times), len(out_times)):
        t_out = float(out_times[index])
        while t < t_out and code == ok_code and steps < num.max_steps:
            c0 = _time.perf_counter()
            t, k, code = path.advance(t, t_out, min(chunk, num.max_steps - steps))
            steps += k
            now = _time.perf_counter()
            if k > 0 and now - c0 < 0.5 * progress_interval:
                chunk = min(chunk * 2, 1 << 22)
            elif now - c0 > MAX_CALL_S and chunk > 1:
                chunk //= 2  # keep each kernel call short: stop requests wait for it
            if progress is not None and now - last_report >= progress_interval:
                progress(t, num.end_time, steps)
                last_report = _time.perf_counter()
            if hooks.should_stop is not None and hooks.should_stop():
                raise RunInterrupted(0)
            if (hooks.on_checkpoint is not None and hooks.checkpoint_interval is not None
                    and code == ok_code and t < t_out
                    and now - last_checkpoint >= hooks.checkpoint_interval):
                hooks.on_checkpoint(record(index - 1, path.state(), checkpoint=True))
                last_checkpoint = _time.perf_counter()
        if code != ok_code or t < t_out:
            break
        times.append(t_out)
        states.append(path.state())
        if hooks.on_output is not None:
            hooks.on_output(record(index, states[-1]))
        last_checkpoint = _time.perf_counter()
    if progress is not None:
        progress(t, num.end_time, steps)
    return LoopEnd(t=t, steps=steps, code=code, times=times, states=states,
                   wall_time=wall_before + _time.perf_counter() - wall0)


class StopRequests:
    """SIGINT and SIGTERM as :class:`RunInterrupted`, at safe points only.

    Use as a context manager (the previous handlers come back on exit).  Outside any
    region the exception is raised where the signal lands (between two kernel calls, in
    numba's compiler, ...); inside :meth:`deferred` it is raised when the region ends;
    inside :meth:`abandoning` the callback is called instead (it must not return into the
    interrupted write: it ends the process, or returns False to defer).  ``signum`` is the
    first signal received (None: none)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signum: int | None = None
        self._mode = "raise"
        self._abandon: Callable[[int], bool] | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopRequests:
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handle(self, signum, frame) -> None:
        first = self.signum is None
        if first:
            self.signum = signum
        if self._mode == "raise" and first:
            raise RunInterrupted(signum)
        if self._mode == "abandon" and self._abandon is not None:
            if not self._abandon(signum):
                self._mode = "defer"

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        """A region no signal interrupts; a signal received in it is raised at its end."""
        previous, self._mode = self._mode, "defer"
        try:
            yield
        finally:
            self._mode = previous
        if self.signum is not None and previous == "raise":
            raise RunInterrupted(self.signum)

    @contextlib.contextmanager
    def abandoning(self, callback: Callable[[int], bool]) -> Iterator[None]:
        """A region (a long write) that a signal abandons through ``callback(signum)``."""
        previous, self._mode, self._abandon = self._mode, "abandon", callback
        try:
            if self.signum is not None:  # received just before
                if not callback(self.signum):
                    self._mode = "defer"
            yield
        finally:
            self._mode, self._abandon = previous, None

    @contextlib.contextmanager
    def ignoring(self) -> Iterator[None]:
        """A region whose signals are recorded and nothing else (the run has completed)."""
        previous, self._mode = self._mode, "ignore"
        try:
            yield
        finally:
            self._mode = previous
