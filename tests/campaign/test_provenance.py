"""graflow.campaign.provenance: the commit of graflow's own source, whatever the current
directory (outside any repository, inside an unrelated one), "no git" for an installed copy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import foreign_git_repo, graflow_commit

import graflow
from graflow.campaign import provenance
from graflow.campaign.report import report

REPO = Path(__file__).resolve().parents[2]
SOURCE = Path(graflow.__file__).resolve().parent


def test_source_dir_is_the_imported_package():
    assert provenance.source_dir() == SOURCE
    assert (provenance.source_dir() / "campaign" / "provenance.py").is_file()


def test_outside_any_repository(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = provenance.environment()
    assert env["git_commit"] == graflow_commit()
    assert env["graflow_source"] == str(SOURCE)


def test_inside_an_unrelated_repository(tmp_path, monkeypatch):
    foreign = foreign_git_repo(tmp_path)
    if foreign is None:
        pytest.skip("no git executable")
    monkeypatch.chdir(tmp_path)
    commit, dirty = provenance.git_state()
    assert commit == graflow_commit()
    assert commit != foreign
    assert provenance.environment()["git_commit"] == commit
    if commit is not None:
        assert isinstance(dirty, bool)


def test_untracked_copy_inside_a_repository_is_no_git(tmp_path, monkeypatch):
    # an installed wheel in a venv that lies inside some project's repository: that
    # repository does not track the package, so its commit is not graflow's
    if foreign_git_repo(tmp_path) is None:
        pytest.skip("no git executable")
    installed = tmp_path / ".venv" / "lib" / "site-packages" / "graflow"
    installed.mkdir(parents=True)
    (installed / "__init__.py").write_text("")
    assert provenance.git_state(installed) == (None, None)
    monkeypatch.setattr(provenance, "source_dir", lambda: installed)
    env = provenance.environment()
    assert env["git_commit"] is None and env["git_dirty"] is None
    assert env["graflow_origin"] == f"no git (installed graflow {graflow.__version__})"
    assert env["graflow_source"] == str(installed)
    text = report([], [], tmp_path, tmp_path, env | {"start": "s", "end": "e"})
    assert f"graflow {graflow.__version__}, no git (installed graflow" in text
    assert "commit" not in text.splitlines()[2]


def test_a_fresh_process_in_an_unrelated_repository(tmp_path):
    """What a user does: `cd` into another project and run graflow from there."""
    foreign = foreign_git_repo(tmp_path)
    if foreign is None:
        pytest.skip("no git executable")
    code = ("import json; from graflow.campaign.provenance import environment; "
            "print(json.dumps(environment()))")
    # the same graflow as this process imports (the checkout, where the suite runs from one;
    # a plain subprocess would import an installed copy instead, which has no git)
    run_env = os.environ | {"PYTHONPATH": os.pathsep.join(
        [str(SOURCE.parent), *filter(None, [os.environ.get("PYTHONPATH")])])}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, check=True, env=run_env)
    env = json.loads(out.stdout)
    assert env["git_commit"] == graflow_commit() != foreign
    assert env["graflow_source"] == str(SOURCE)


def test_cwd_sensitive_tests_pass_from_another_directory(tmp_path):
    """Tests that once read paths relative to the current directory or asked the current
    directory's repository for the commit, run from an unrelated repository."""
    if foreign_git_repo(tmp_path) is None:
        pytest.skip("no git executable")
    nodes = [REPO / "tests/unit/tradeoff/test_tradeoff_parts.py"
             "::test_variant_changes_only_the_knobs",
             REPO / "tests/campaign/test_provenance.py::test_outside_any_repository",
             REPO / "tests/campaign/test_provenance.py::test_inside_an_unrelated_repository"]
    env = os.environ | {"PYTEST_ADDOPTS": ""}
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          *map(str, nodes)], cwd=tmp_path, capture_output=True, text=True,
                         env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "3 passed" in res.stdout
