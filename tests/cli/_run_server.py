"""A warm fork server for tests that kill and signal real ``graflow run`` processes.

Starting ``graflow run`` costs seconds (imports, loading numba's cache); the tests need
dozens of runs to kill at random points.  This script imports graflow once, loads the
kernels a scene needs (``--warm SCENE``, repeatable), then forks one child per request:
each child is a real process that runs ``graflow.cli.app`` (the ``graflow`` command) with
its own stdout/stderr files and the default signal dispositions, and ends with the
command's exit code.

Protocol (one JSON object per line): the test writes ``{"argv": [...], "cwd": DIR,
"stdout": FILE, "stderr": FILE, "slow_commit": S, "slow_final": S}`` (``slow_*``: sleep S
seconds inside each record's commit, before the sync, or before the final file is
written); the child touches ``STDERR.armed`` once the command's signal handlers are in
place (the interpreter's start and the imports come before); the server answers ``{"pid": PID}`` at once and ``{"pid": PID, "code": CODE,
"ended": MONOTONIC}`` when the child has ended (``code`` negative: killed by that signal).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path


def _warm(scene_path: str) -> None:
    """Load the kernels a run of the scene calls (its first chunk and one output record)."""
    from graflow import solver
    from graflow.controller import RunHooks, RunInterrupted
    from graflow.io import to_dataset
    from graflow.schemas import load_scene

    def record(rec):
        to_dataset(rec.source.result([rec.time], [rec.state], 0, 0.0, None, gauges=False))

    try:
        solver.run(load_scene(scene_path),
                   hooks=RunHooks(on_output=record, should_stop=lambda: True))
    except RunInterrupted:
        pass


def _child(request: dict) -> None:
    os.chdir(request["cwd"])
    for fd, name in ((1, "stdout"), (2, "stderr")):
        f = os.open(request[name], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(f, fd)
        os.close(f)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.default_int_handler if sig == signal.SIGINT
                      else signal.SIG_DFL)
    from graflow.io import netcdf

    if request.get("slow_commit"):
        real_commit = netcdf.RunFile._commit

        def slow_commit(self):
            time.sleep(request["slow_commit"])
            real_commit(self)

        netcdf.RunFile._commit = slow_commit
    if request.get("slow_final"):
        real_write = netcdf._to_netcdf

        def slow_write(*args, **kwargs):
            time.sleep(request["slow_final"])
            real_write(*args, **kwargs)

        netcdf._to_netcdf = slow_write
    from graflow import controller

    real_enter = controller.StopRequests.__enter__

    def enter_and_say_so(self):  # the test may send signals from here on
        armed = real_enter(self)
        Path(request["stderr"] + ".armed").touch()
        return armed

    controller.StopRequests.__enter__ = enter_and_say_so
    from graflow.cli import app

    code = 0
    try:
        app(request["argv"], prog_name="graflow")
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:  # noqa: BLE001 - report it as the exit code of a crash
        import traceback

        traceback.print_exc()
        code = 99
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def main() -> None:
    args = sys.argv[1:]
    while args and args[0] == "--warm":
        _warm(args[1])
        args = args[2:]
    import graflow.cli  # noqa: F401 - imported once, here
    import graflow.io  # noqa: F401

    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            _child(request)
        print(json.dumps({"pid": pid}), flush=True)
        _, status = os.waitpid(pid, 0)
        ended = time.monotonic()
        code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        print(json.dumps({"pid": pid, "code": code, "ended": ended}), flush=True)


class RunServer:
    """The test side: start the server, run ``graflow ARGV`` in a forked child, wait."""

    def __init__(self, warm: list, cwd):
        import subprocess
        from pathlib import Path

        self.cwd = Path(cwd)
        cmd = [sys.executable, str(Path(__file__).resolve())]
        for scene in warm:
            cmd += ["--warm", str(scene)]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1)
        assert json.loads(self.proc.stdout.readline()) == {"ready": True}
        self.count = 0

    def start(self, argv: list, **options) -> dict:
        """Start ``graflow ARGV``; returns {"pid", "stdout", "stderr"} (the file paths)."""
        self.count += 1
        out = self.cwd / f"run{self.count}.out"
        err = self.cwd / f"run{self.count}.err"
        request = {"argv": [str(a) for a in argv], "cwd": str(self.cwd), "stdout": str(out),
                   "stderr": str(err), **options}
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        reply = json.loads(self.proc.stdout.readline())
        return {"pid": reply["pid"], "stdout": out, "stderr": err}

    def wait(self) -> tuple[int, float]:
        """The exit code of the child started last (negative: its signal) and when it ended
        (time.monotonic)."""
        reply = json.loads(self.proc.stdout.readline())
        return reply["code"], reply["ended"]

    def run(self, argv: list, **options) -> tuple[int, str]:
        """Run to the end: (exit code, stderr text)."""
        child = self.start(argv, **options)
        code, _ = self.wait()
        return code, child["stderr"].read_text()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


if __name__ == "__main__":
    main()
