"""What the command line shows while it works: one progress style for every command.

:class:`Display` draws one rich progress bar per task on stderr, all with the same columns
(label, bar, what is done, elapsed, left): simulations (``t = 0.31 / 2 s, 812 steps,
2619 steps/s``), counted phases (runs of a study, plots of a case: ``3/8``) and notes
(``compiling kernels …`` when numba's cache is cold). Labels are shown as given: square
brackets, as in ``case/run[variant]``, are escaped, never taken as rich markup. With
``quiet`` it shows nothing at all; the commands' final summary lines ("wrote …") are
theirs to print, quiet or not.
"""

from __future__ import annotations

from collections.abc import Iterable

from rich.markup import escape


class Display:
    """Progress on stderr (nothing when ``quiet``); a context manager."""

    def __init__(self, quiet: bool = False) -> None:
        self.quiet = quiet
        self.progress = None
        self.tasks: dict[str, int] = {}
        self._started: dict[str, float] = {}
        self._clock = 0.0  # when the display last heard of any task: the next one's start

    def __enter__(self) -> "Display":
        if not self.quiet:
            from rich.console import Console
            from rich.progress import (BarColumn, Progress, TextColumn, TimeElapsedColumn,
                                       TimeRemainingColumn)

            self.progress = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(),
                TextColumn("{task.fields[detail]}", markup=False),
                TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn(),
                console=Console(stderr=True), transient=False)
            self.progress.start()
            self._clock = self.progress.get_time()
        return self

    def __exit__(self, *exc) -> None:
        if self.progress is not None:
            self.progress.stop()
            self.progress = None

    # -- notes -----------------------------------------------------------------------------

    def note(self, text: str) -> None:
        """A line of text above the bars (shown as given, brackets and all)."""
        if self.progress is not None:
            self.progress.console.print(escape(text), highlight=False)

    def compiling(self, scenes: Iterable) -> bool:
        """Say "compiling kernels …" when a run of ``scenes`` will compile numba kernels
        (their on-disk cache is missing or stale); returns whether it said so."""
        if self.progress is None:
            return False
        from graflow import kernel_cache

        if kernel_cache.will_compile(scenes):
            self.note(kernel_cache.MESSAGE)
            return True
        return False

    # -- tasks -----------------------------------------------------------------------------

    def _task(self, label: str, total: float) -> int | None:
        """The task ``label`` (made on first sight, as begun when the display last heard of
        any task: a solver reports a run only after its first chunk of steps)."""
        if self.progress is None:
            return None
        now = self.progress.get_time()
        if label not in self.tasks:
            task = self.progress.add_task(escape(label), total=total, detail="")
            self.tasks[label] = task
            self._started[label] = self._clock
            for t in self.progress.tasks:
                if t.id == task:
                    t.start_time = self._clock
        self._clock = now
        return self.tasks[label]

    def simulation(self, label: str, t: float, end_time: float, steps: int) -> None:
        """A run's progress: simulated time ``t`` of ``end_time`` after ``steps`` steps."""
        task = self._task(label, float(end_time))
        if task is None:
            return
        rate = steps / max(self.progress.get_time() - self._started[label], 1e-9)
        self.progress.update(
            task, completed=min(float(t), float(end_time)), total=float(end_time),
            detail=f"t = {t:.4g} / {end_time:.4g} s, {steps} steps, {rate:.0f} steps/s")

    def count(self, label: str, done: int, total: int, detail: str = "") -> None:
        """A counted phase: ``done`` of ``total`` items (``detail``: the item under way)."""
        task = self._task(label, float(total))
        if task is None:
            return
        self.progress.update(task, completed=float(done), total=float(total),
                             detail=f"{done}/{total}" + (f" {detail}" if detail else ""))

    def run_callback(self, label: str):
        """``solver.run``'s progress callback, drawing the bar ``label``."""
        def callback(t: float, end_time: float, steps: int) -> None:
            self.simulation(label, t, end_time, steps)
        return callback
