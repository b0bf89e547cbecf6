"""Resuming after a SIGKILL of the driver (sweep and experiment); --scheduler against a
cluster started here as a process of its own."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import xarray as xr

import graflow
from graflow.sweep.store import Store

from sweep_helpers import REPO, assert_same_data, base_scene, grid_spec, write

SLOW = {"cells": 40, "end_time": 150.0, "interval": 50.0}  # ~0.2 s a member


def _graflow(*args: str) -> list[str]:
    return [sys.executable, "-c", "from graflow.cli import app; app()", *args]


def _kill_when(proc: subprocess.Popen, ready, timeout: float = 120.0) -> None:
    """SIGKILL ``proc``'s process group (the driver and its workers) once ``ready()``."""
    deadline = time.monotonic() + timeout
    while not ready():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the driver ended before it was killed ({proc.returncode}): {err}")
        if time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail("nothing finished in time")
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


def _snapshot(root: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in root.glob("*.npz")}


def test_sweep_resumes_after_the_driver_is_killed(tmp_path):
    spec = grid_spec(tmp_path, **SLOW)
    out = tmp_path / "grid.nc"
    store = graflow.sweep.default_store(out)
    proc = subprocess.Popen(_graflow("sweep", str(spec), "-o", str(out), "-w", "1", "-q"),
                            start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _kill_when(proc, lambda: len(Store(store).keys()) >= 2)
    before = _snapshot(store)
    done = len(before)
    assert 2 <= done < 9 and not out.exists()

    res = subprocess.run(_graflow("sweep", str(spec), "-o", str(out), "-w", "1"),
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert f"resuming from {store}: {done} of 9 members already done; running {9 - done}" \
        in " ".join(res.stderr.split())
    assert f"{9 - done} run, {done} from the store" in res.stdout
    after = _snapshot(store)
    assert len(after) == 9
    assert {k: after[k] for k in before} == before  # the finished members were not redone

    reference = graflow.sweep.run_sweep(spec, tmp_path / "uninterrupted.nc", workers=0)
    assert reference.summary.ran == 9
    assert_same_data(xr.open_dataset(out, decode_times=False).load(),
                     xr.open_dataset(tmp_path / "uninterrupted.nc", decode_times=False).load())


def test_scheduler_option_gives_the_same_dataset(tmp_path):
    spec = grid_spec(tmp_path)
    address_file = tmp_path / "scheduler.txt"
    cluster = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import logging, pathlib, time
        from distributed import LocalCluster
        cluster = LocalCluster(host="127.0.0.1", n_workers=1, threads_per_worker=1,
                               processes=True, dashboard_address=":0", scheduler_port=0,
                               silence_logs=logging.ERROR)
        pathlib.Path({str(address_file)!r}).write_text(cluster.scheduler_address)
        while True:
            time.sleep(1)
        """)], start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not address_file.exists() or not address_file.read_text():
            assert cluster.poll() is None, cluster.communicate()
            assert time.monotonic() < deadline, "the cluster did not start"
            time.sleep(0.1)
        address = address_file.read_text()
        assert address.startswith("tcp://127.0.0.1:")
        out = tmp_path / "remote.nc"
        res = subprocess.run(_graflow("sweep", str(spec), "-o", str(out), "--scheduler",
                                      address), capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr
        assert "dask dashboard:" in res.stderr
        prov = xr.open_dataset(out).attrs["graflow_provenance"]
        assert f"on the dask scheduler {address}" in prov
        env = os.environ | {"GRAFLOW_SCHEDULER": address}
        by_env = tmp_path / "by_env.nc"
        res = subprocess.run(_graflow("sweep", str(spec), "-o", str(by_env), "-q"),
                             capture_output=True, text=True, timeout=300, env=env)
        assert res.returncode == 0, res.stderr
        assert address in xr.open_dataset(by_env).attrs["graflow_provenance"]
    finally:
        os.killpg(cluster.pid, signal.SIGKILL)
        cluster.wait(timeout=30)
    default = graflow.sweep.run_sweep(spec, tmp_path / "default.nc", workers=1)
    assert default.summary.ran == 9
    for path in (out, by_env):
        assert_same_data(xr.open_dataset(path, decode_times=False).load(),
                         xr.open_dataset(tmp_path / "default.nc", decode_times=False).load())


DRIVER = """
import sys, time
from pathlib import Path
sys.path.insert(0, {campaign_tests!r})
from conftest import DUMMY, registered
import graflow.solver as solver
from graflow.cli import app

real = solver.run
counter = None

def counted(scene, progress=None, **kw):
    with open(counter, "a") as fh:
        fh.write(scene.title + "\\n")
    time.sleep({delay})
    return real(scene, progress=progress, **kw)

solver.run = counted
with registered():
    for out in sys.argv[1:]:  # campaigns one after the other in this process
        counter = Path(out).with_suffix(".runs.txt")
        try:
            app(["experiment", DUMMY, "--out", out, "--cells", "20", "--data-dir",
                 {data!r}, "-q"])
        except SystemExit as exc:
            if exc.code:
                raise
"""


# the dummy campaign's runs: 2 runs, their 2 resolution checks and 2 time-step checks
RUNS = 6


def test_experiment_resumes_after_the_driver_is_killed(tmp_path):
    data = tmp_path / "data"
    data.mkdir()

    def driver(delay: float) -> Path:
        return write_text(tmp_path / f"driver_{delay}.py", DRIVER.format(
            campaign_tests=str(REPO / "tests" / "campaign"), delay=delay, data=str(data)))

    out = tmp_path / "campaign"
    counter = out.with_suffix(".runs.txt")
    proc = subprocess.Popen([sys.executable, str(driver(0.5)), str(out)],
                            start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    store = Store(out / "store")
    _kill_when(proc, lambda: len(store.keys()) >= 1)
    done = len(store.keys())
    started = len(counter.read_text().splitlines())
    assert 1 <= done < RUNS and not (out / "report.md").exists()

    # the interrupted campaign again, then an uninterrupted one, in one process
    reference = tmp_path / "uninterrupted"
    res = subprocess.run([sys.executable, str(driver(0.0)), str(out), str(reference)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    ran = len(counter.read_text().splitlines()) - started
    assert ran == RUNS - done  # the finished are not redone
    assert len(reference.with_suffix(".runs.txt").read_text().splitlines()) == RUNS
    import json

    prov = json.loads((out / "provenance.json").read_text())
    assert prov["store"]["reused"] == done and prov["store"]["ran"] == RUNS - done
    for run in ("deep", "shallow"):
        a, b = (xr.open_dataset(d / "runs" / "dummy-dam-break" / f"{run}.nc",
                                decode_times=False).load() for d in (out, reference))
        xr.testing.assert_equal(a, b)
        ga, gb = (xr.open_dataset(d / "runs" / "dummy-dam-break" / f"{run}.nc",
                                  group="gauges", decode_times=False).load()
                  for d in (out, reference))
        xr.testing.assert_equal(ga, gb)
    rows = [json.loads((d / "metrics.json").read_text())["rows"] for d in (out, reference)]
    strip = [[{k: v for k, v in r.items() if k != "detail"} for r in rs] for rs in rows]
    assert strip[0] == strip[1]
    assert re.search(r"^## ", (out / "report.md").read_text(), re.M)


def write_text(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_two_campaigns_in_one_process_share_no_run_cache():
    import graflow.campaign as campaign

    assert not any(isinstance(v, dict) and k.isupper() and "RUN" in k
                   for k, v in vars(campaign).items())
    base_scene()  # the helpers stay importable
