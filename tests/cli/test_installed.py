"""The built wheel, installed in a fresh virtual environment outside the repository, as a user
gets it: the example scenes, the cases and the measurements come with it.

The wheel is built from a copy of the working tree (``pip wheel --no-deps
--no-build-isolation``, offline) and installed with ``--no-deps --no-index`` into a new venv
that sees this environment's dependencies through a ``.pth`` file (fast, no network). From a
temporary directory the test runs ``graflow examples``, ``graflow run`` on a copied scene,
``graflow experiment taylor-noonan`` and ``graflow experiment webb-2024`` with the
installed console script. numba's cache of the repository's kernels is copied beside the
installed modules, with the source stamps numba checks, so the runs load the compiled kernels
instead of compiling them for minutes; a stale or missing cache only makes the test slower.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SKIP = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__",
                              ".hypothesis", ".pytest_cache", "campaigns", "out")
CELLS = "40"


def _setuptools_ok() -> bool:
    try:
        major = int(importlib.metadata.version("setuptools").split(".")[0])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return False
    return major >= 77


pytestmark = [
    pytest.mark.skipif(not (REPO / "pyproject.toml").is_file(), reason="not a source tree"),
    pytest.mark.skipif(not _setuptools_ok(),
                       reason="building the wheel offline needs setuptools>=77 (the test "
                              "extra)"),
]


def _run(args, cwd: Path, env: dict | None = None, timeout: float = 600):
    return subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def _seed_numba_cache(site: Path) -> None:
    """Copy the repository's numba cache files beside the installed modules and give each
    installed module the repository source's modification time (numba's source stamp is
    its mtime and size; the index also checks the bytecode)."""
    for cache in (REPO / "graflow").rglob("__pycache__"):
        entries = [p for p in cache.iterdir() if p.suffix in (".nbi", ".nbc")]
        if not entries:
            continue
        rel = cache.parent.relative_to(REPO)
        target = site / rel / "__pycache__"
        target.mkdir(parents=True, exist_ok=True)
        for p in entries:
            shutil.copy2(p, target / p.name)
        for src in cache.parent.glob("*.py"):
            installed = site / rel / src.name
            if installed.is_file() and installed.read_bytes() == src.read_bytes():
                st = src.stat()
                os.utime(installed, ns=(st.st_atime_ns, st.st_mtime_ns))


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel path, the venv's bin directory, its site-packages, an environment for it)."""
    root = tmp_path_factory.mktemp("installed")
    src, dist, env_dir = root / "src", root / "dist", root / "venv"
    shutil.copytree(REPO, src, symlinks=True, ignore=SKIP)
    res = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                "--no-index", "-q", "-w", dist, src], cwd=root)
    assert res.returncode == 0, res.stdout + res.stderr
    wheel, = dist.glob("graflow-*.whl")

    venv.EnvBuilder(with_pip=False).create(env_dir)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=root).stdout.strip())
    # this environment's dependencies, after the venv's own site-packages
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (site / "_graflow_test_dependencies.pth").write_text("\n".join(sorted(deps)) + "\n")
    # --ignore-installed: the graflow of this environment (a non-editable install, as in CI)
    # is on the .pth path and would count as already installed
    res = _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps",
                "--no-index", "--ignore-installed", "-q", wheel], cwd=root)
    assert res.returncode == 0, res.stdout + res.stderr
    _seed_numba_cache(site)

    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "GRAFLOW_DATA_DIR", "VIRTUAL_ENV", "PYTHONHOME")}
    env["PATH"] = str(bindir) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return wheel, bindir, site, env


def test_the_wheel_holds_graflow_only_with_scenes_data_and_licences(installed):
    wheel = installed[0]
    name, version = wheel.name.split("-")[:2]
    info = f"{name}-{version}.dist-info"
    names = zipfile.ZipFile(wheel).namelist()
    assert {n.split("/")[0] for n in names} == {"graflow", info}  # no top-level experiments
    assert not any(n.startswith("experiments/") or n.startswith("data/") for n in names)
    for member in ("graflow/experiments/__init__.py", "graflow/experiments/webb_2024.py",
                   "graflow/experiments/scenes/dam_break_wet.yaml",
                   "graflow/data/README.md", "graflow/data/webb-2024/README.md",
                   "graflow/data/webb-2024/Experimental_Conditions.txt",
                   "graflow/data/webb-2024/LICENSE_CC-BY-4.0.txt",
                   "graflow/datadir.py", "graflow/examples.py",
                   # the Webb calibration the case report shows
                   "graflow/experiments/calibration/webb-2024.yaml",
                   "graflow/experiments/calibration/webb-2024/calibration.json"):
        assert member in names, member
    scenes = {Path(n).name for n in names if n.startswith("graflow/experiments/scenes/")}
    assert scenes == {p.name for p in (REPO / "experiments" / "scenes").glob("*.yaml")}
    records = [n for n in names if n.startswith("graflow/data/webb-2024/Runout_Output_Files/")]
    assert len(records) == len(list((REPO / "data/webb-2024/Runout_Output_Files").glob("*.txt")))
    for folder in (REPO / "data").iterdir():
        if folder.is_dir():
            assert f"graflow/data/{folder.name}/README.md" in names, folder.name
    licences = {n for n in names if n.startswith(f"{info}/licenses/")}
    assert {f"{info}/licenses/LICENSE", f"{info}/licenses/NOTICE"} <= licences
    meta = zipfile.ZipFile(wheel).read(f"{info}/METADATA").decode()
    assert "License-Expression: MIT AND CC-BY-4.0" in meta
    assert "Classifier: Intended Audience :: Science/Research" in meta


def test_installed_graflow_runs_the_examples_and_both_cases(installed, tmp_path):
    _, bindir, site, env = installed
    graflow = bindir / ("graflow.exe" if os.name == "nt" else "graflow")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    work = tmp_path / "work"
    work.mkdir()

    probe = _run([python, "-c", "import graflow, graflow.experiments as e, graflow.datadir as d;"
                  "print(graflow.__file__); print(e.__file__); print(d.data_dir())"],
                 cwd=work, env=env)
    assert probe.returncode == 0, probe.stderr
    for line in probe.stdout.split():
        assert Path(line).resolve().is_relative_to(site.resolve()), probe.stdout
    top = _run([python, "-c", "import experiments"], cwd=work, env=env)
    assert top.returncode != 0 and "No module named 'experiments'" in top.stderr

    res = _run([graflow, "examples", "scenes"], cwd=work, env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    copied = sorted(p.name for p in (work / "scenes").iterdir())
    assert copied == sorted(p.name for p in (REPO / "experiments" / "scenes").glob("*.yaml"))
    assert (work / "scenes" / "dam_break_wet.yaml").read_bytes() == \
        (REPO / "experiments" / "scenes" / "dam_break_wet.yaml").read_bytes()
    again = _run([graflow, "examples", "scenes"], cwd=work, env=env)
    assert again.returncode == 2 and "--overwrite" in again.stderr
    assert _run([graflow, "examples", "scenes", "--overwrite"], cwd=work,
                env=env).returncode == 0

    res = _run([graflow, "run", "scenes/dam_break_wet.yaml", "--output", "dam.nc", "-q"],
               cwd=work, env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    assert (work / "dam.nc").stat().st_size > 0

    for name, out in (("taylor-noonan", "tn"), ("webb-2024", "webb")):
        res = _run([graflow, "experiment", name, "--cells", CELLS, "--no-resolution-check",
                    "-q", "--out", out], cwd=work, env=env)
        assert res.returncode == 0, (name, res.stdout + res.stderr)
        assert (work / out / "report.md").is_file()
        assert list((work / out / "runs").rglob("*.nc")), name
        config = json.loads((work / out / "config.json").read_text())
        assert Path(config["data_dir"]).resolve() == (site / "graflow" / "data").resolve()
    # the Webb case found and scored the installed measurements
    rows = json.loads((work / "webb" / "metrics.json").read_text())["rows"]
    scored = [r for r in rows if r["kind"] == "comparison"]
    assert scored and all(r["status"] == "ok" for r in scored)
    assert "graflow/data/webb-2024" in (work / "webb" / "report.md").read_text()
    assert not (work / "data").exists()  # nothing looked for ./data


# --- the same commands in this process (no wheel) ----------------------------------------

def test_examples_copies_refuses_and_overwrites(tmp_path):
    from typer.testing import CliRunner

    from graflow.cli import app
    from graflow.examples import measurements, scenes

    runner = CliRunner()
    dest = tmp_path / "new" / "scenes"
    res = runner.invoke(app, ["examples", str(dest)])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in dest.iterdir()) == sorted(scenes())
    assert f"wrote {len(scenes())} example scenes to {dest}" in res.stdout

    (dest / "dam_break_wet.yaml").write_text("# mine\n")
    res = runner.invoke(app, ["examples", str(dest), "--data"])
    assert res.exit_code == 2 and "dam_break_wet.yaml" in res.stderr
    assert (dest / "dam_break_wet.yaml").read_text() == "# mine\n"  # nothing written
    assert not (dest / "data").exists()

    res = runner.invoke(app, ["examples", str(dest), "--data", "--overwrite"])
    assert res.exit_code == 0, res.output
    assert (dest / "dam_break_wet.yaml").read_text() != "# mine\n"
    copied = {p.relative_to(dest / "data").as_posix()
              for p in (dest / "data").rglob("*") if p.is_file()}
    assert copied == set(measurements())
    assert (dest / "data" / "webb-2024" / "Experimental_Conditions.txt").is_file()

    a_file = tmp_path / "file"
    a_file.write_text("")
    res = runner.invoke(app, ["examples", str(a_file)])
    assert res.exit_code == 2 and "not a directory" in res.stderr


def test_the_data_directory_order(tmp_path, monkeypatch):
    """--data-dir > GRAFLOW_DATA_DIR > the installed data; a campaign's directory holds for
    the cases it builds (the Webb case reads its table and records from it)."""
    from graflow import datadir
    from graflow.experiments import webb_2024 as W

    monkeypatch.delenv(datadir.ENV, raising=False)
    installed = datadir.packaged()
    assert (installed / "webb-2024" / "Experimental_Conditions.txt").is_file()
    assert datadir.data_dir() == installed
    monkeypatch.setenv(datadir.ENV, str(tmp_path / "env"))
    assert datadir.data_dir() == tmp_path / "env"
    assert datadir.data_dir(tmp_path / "given") == tmp_path / "given"
    with datadir.using(tmp_path / "given"):
        assert datadir.data_dir() == tmp_path / "given"
        assert W.ROOT == tmp_path / "given" / "webb-2024"
        with pytest.raises(ValueError, match="conditions table"):
            W.conditions()
    assert datadir.data_dir() == tmp_path / "env"

    mine = tmp_path / "env" / "webb-2024"
    shutil.copytree(installed / "webb-2024", mine)
    (mine / "Runout_Output_Files" / f"{W.SHIPPED[0]}.txt").unlink()
    assert set(W.select()) == set(W.SHIPPED[1:])  # the records in $GRAFLOW_DATA_DIR
    monkeypatch.delenv(datadir.ENV)
    assert set(W.select()) == set(W.SHIPPED)
