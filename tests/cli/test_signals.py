"""SIGINT and SIGTERM stop graflow run cleanly: at random points from the moment the run
command has its handlers in place (the interpreter's start and the imports, well under a
second, come before: a SIGINT there is Python's KeyboardInterrupt), during a record's
write and during the final write, the process exits 130 / 143 within 2 s, the file opens
and holds every committed output time with the uninterrupted run's values, says
``interrupted``, and the message says where the output is and how to continue.

The runs are real ``graflow run`` processes forked from a warm server (_run_server.py),
and one started as ``python -m graflow.cli``.
"""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

from _run_server import RunServer
from graflow.io import netcdf
from test_resume import SINGLE, assert_same_file

LIMIT = 2.0  # seconds from the signal to the end of the process


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    directory = tmp_path_factory.mktemp("signals")
    scene = directory / "scene.yaml"
    scene.write_text(yaml.safe_dump(SINGLE))
    srv = RunServer([scene], directory)
    try:
        ref = directory / "ref.nc"
        code, err = srv.run(["run", scene, "-o", ref, "-q"])
        assert code == 0, err
        with xr.open_dataset(ref, decode_times=False) as ds:
            yield srv, directory, scene, ref, ds.load()
    finally:
        srv.close()


def _records(path: Path) -> int:
    with contextlib.suppress(OSError, KeyError):
        if path.exists():
            with netCDF4.Dataset(path) as nc:
                return len(nc.dimensions["time"])
    return 0


def _signal_and_wait(srv, child, sig) -> tuple[int, float]:
    sent = time.monotonic()
    with contextlib.suppress(ProcessLookupError):
        os.kill(child["pid"], sig)
    code, ended = srv.wait()
    return code, ended - sent


def _check_interrupted(out: Path, ref: xr.Dataset, err: str, sig: int, scene: Path) -> int:
    info = netcdf.inspect_run(out)
    assert info.status == "interrupted", err
    with xr.open_dataset(out, decode_times=False) as ds:
        n = ds.sizes["time"]
        for name, var in ref.variables.items():
            expected = var.values[:n] if "time" in var.dims else var.values
            np.testing.assert_array_equal(ds[name].values, expected, err_msg=name)
    assert f"interrupted by {signal.Signals(sig).name}" in err, err
    assert str(out) in err and f"graflow run {scene} -o {out} --resume" in err, err
    return n


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_at_random_points_stops_the_run_cleanly(server, sig):
    srv, directory, scene, ref, ref_ds = server
    rng = random.Random(f"signals-{sig}")
    planned = ref_ds.sizes["time"]
    held = []
    for k in range(5):
        out = directory / f"{sig.name}-{k}.nc"
        target = 0 if k == 0 else rng.randint(1, planned - 2)  # k = 0: before any record
        child = srv.start(["run", scene, "-o", out, "-q"])
        armed = Path(f"{child['stderr']}.armed")
        while not armed.exists() or _records(out) < target:
            time.sleep(0.002)
        time.sleep(rng.uniform(0.0, 0.02))
        code, took = _signal_and_wait(srv, child, sig)
        err = child["stderr"].read_text()
        assert "Traceback" not in err, err
        assert took < LIMIT, (took, err)
        if code == 0:  # it had completed
            assert netcdf.inspect_run(out).status == "completed"
            continue
        assert code == 128 + sig, (code, err)
        if not out.exists():
            assert "before the first output time; nothing written" in err, err
            held.append(0)
            continue
        held.append(_check_interrupted(out, ref_ds, err, sig, scene))
        assert [p.name for p in directory.glob(f".{out.name}*")] == []
    assert len({n for n in held if n > 0}) >= 2, held


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_a_record_write_lets_it_finish(server, sig):
    srv, directory, scene, ref, ref_ds = server
    out = directory / f"{sig.name}-commit.nc"
    # each record's commit sleeps 0.2 s before its sync: the signal lands inside one
    child = srv.start(["run", scene, "-o", out, "-q"], slow_commit=0.2)
    while _records(out) < 3:
        time.sleep(0.002)
    time.sleep(0.05)
    code, took = _signal_and_wait(srv, child, sig)
    err = child["stderr"].read_text()
    assert code == 128 + sig and took < LIMIT, (code, took, err)
    assert _check_interrupted(out, ref_ds, err, sig, scene) >= 4  # the record being written


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_the_final_write_abandons_it_and_resume_finishes(server, sig):
    srv, directory, scene, ref, ref_ds = server
    out = directory / f"{sig.name}-final.nc"
    child = srv.start(["run", scene, "-o", out, "-q"], slow_final=5.0)
    deadline = time.monotonic() + 60
    planned = ref_ds.sizes["time"]
    while time.monotonic() < deadline and not (  # all records in, the final file begun
            _records(out) == planned and list(directory.glob(f".{out.name}.*.tmp.nc"))):
        time.sleep(0.005)
    code, took = _signal_and_wait(srv, child, sig)
    err = child["stderr"].read_text()
    assert code == 128 + sig and took < LIMIT, (code, took, err)
    assert "while writing the final file" in err and "--resume" in err, err
    assert list(directory.glob(f".{out.name}*")) == []  # the temporary file is gone
    info = netcdf.inspect_run(out)
    assert info.status == "interrupted" and info.times == ref_ds.sizes["time"]
    code, err = srv.run(["run", scene, "-o", out, "-q", "--resume"])
    assert code == 0, err
    assert_same_file(out, ref)


def test_sigint_to_python_m_graflow_cli(server):
    """The command as users start it (no fork server)."""
    _, directory, scene, _, ref_ds = server
    out = directory / "python-m.nc"
    proc = subprocess.Popen([sys.executable, "-m", "graflow.cli", "run", str(scene), "-o",
                             str(out), "-q"], cwd=directory, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _records(out) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=30)[1]
    took = time.monotonic() - sent
    assert proc.returncode == 130 and took < LIMIT, (proc.returncode, took, err)
    assert "Traceback" not in err
    _check_interrupted(out, ref_ds, err, signal.SIGINT, scene)
