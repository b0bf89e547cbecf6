"""A small dummy experiment registered for the campaign tests (pure-fluid dam breaks)."""

from __future__ import annotations

import contextlib
import json
import subprocess
from pathlib import Path
from typing import ClassVar

import pytest

import graflow.experiments as experiments
from graflow.experiments.base import ExperimentCase, Measurement, Signature
from graflow.schemas import parse_scene

REPO = Path(__file__).resolve().parents[2]

DUMMY = "dummy-dam-break"
DUMMY_ALIAS = "dummies"


class DummyDamBreak(ExperimentCase):
    """Two frictionless pure-fluid dam breaks (deep and shallow reservoir), 50 cells, 0.05 s."""

    name: ClassVar[str] = DUMMY
    title: ClassVar[str] = "Dummy wet dam break"
    reference: ClassVar[str] = "Stoker (1957), Water Waves"
    profile_times: ClassVar[tuple[float, ...]] = (0.0, 0.03, 0.05, 9.0)  # 9 s: beyond the end
    measurements: ClassVar[tuple[Measurement, ...]] = (
        Measurement("gauge_downstream.csv", "deep", "gauge", "flow height at x = 0.5 m"),
    )

    cells: int = 50
    upstream_depth: float = 1.0

    def _scene(self, depth: float) -> object:
        return parse_scene({
            "title": f"dummy dam break h0 = {depth} m",
            "domain": {"origin": -1.0, "length": 2.0, "cells": self.cells,
                       "left": "wall", "right": "wall"},
            "fluid": {"manning_n": 0.0},
            "initial": {"fluid_layer": {
                "thickness": {"background": 0.1,
                              "shapes": [{"kind": "box", "start": -1.0, "end": 0.0,
                                          "value": depth - 0.1}]},
                "velocity": {"background": 0.0}}},
            "numerics": {"end_time": 0.05, "output_interval": 0.01},
            "gauges": {"interval": 0.005, "stations": [{"name": "downstream", "x": 0.5}]},
        })

    def runs(self) -> dict:
        return {"deep": self._scene(self.upstream_depth),
                "shallow": self._scene(0.5 * self.upstream_depth)}

    def signatures(self, results: dict) -> list[Signature]:
        front = {run: float(ds["fluid_layer_thickness"].isel(time=-1).values.max())
                 for run, ds in results.items()}
        return [
            Signature("deep_is_deeper", "the deeper reservoir stays deeper",
                      front["deep"] > front["shallow"],
                      f"max depth deep {front['deep']:.4f} m, shallow {front['shallow']:.4f} m"),
            Signature("front_position", "front position against the measured one", None,
                      "no measured front position"),
        ]

    def gauges(self) -> dict[str, float]:
        return {"downstream": 0.5}


class BrokenRuns(DummyDamBreak):
    """A case whose scenes do not validate (negative end time)."""

    name: ClassVar[str] = "dummy-broken"
    title: ClassVar[str] = "Broken dummy"

    def runs(self) -> dict:
        return {"bad": parse_scene({"domain": {"length": 1.0, "cells": self.cells},
                                    "fluid": {}, "initial": {"fluid_layer": {
                                        "thickness": {"background": 0.1}}},
                                    "numerics": {"end_time": -1.0}})}


@contextlib.contextmanager
def registered(*cases):
    """Register ``cases`` (default: the dummy, with alias ``dummies``); restore after."""
    registry, aliases = experiments.REGISTRY, experiments.ALIASES
    saved = dict(registry), dict(aliases)
    for cls in cases or (DummyDamBreak,):
        registry[cls.name] = cls
    aliases[DUMMY_ALIAS] = (DUMMY,)
    try:
        yield
    finally:
        registry.clear()
        registry.update(saved[0])
        aliases.clear()
        aliases.update(saved[1])


@pytest.fixture
def dummy_case():
    with registered(DummyDamBreak, BrokenRuns):
        yield DummyDamBreak


def foreign_git_repo(path: Path) -> str | None:
    """Make ``path`` an unrelated git repository with one commit; its commit (None when
    no git executable is at hand)."""
    try:
        subprocess.run(["git", "init", "-q", str(path)], check=True, capture_output=True)
        subprocess.run(["git", "-C", str(path), "-c", "user.name=t", "-c", "user.email=t@t",
                        "commit", "-q", "--allow-empty", "-m", "unrelated"], check=True,
                       capture_output=True)
        return subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def graflow_commit() -> str | None:
    """The commit of the graflow source imported by the tests, straight from git (None
    when that source is not a git checkout, e.g. an installed wheel)."""
    import graflow

    src = Path(graflow.__file__).resolve().parent
    try:
        tracked = subprocess.run(["git", "-C", str(src), "ls-files", "--error-unmatch",
                                  "__init__.py"], capture_output=True)
        head = subprocess.run(["git", "-C", str(src), "rev-parse", "HEAD"],
                              capture_output=True, text=True)
    except OSError:
        return None
    return head.stdout.strip() if tracked.returncode == 0 == head.returncode else None


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    """One campaign of the dummy case (module-wide: the tests below only read it), run
    from inside an unrelated git repository: its provenance must name graflow's commit."""
    from graflow.campaign import run_campaign

    out = tmp_path_factory.mktemp("campaign") / "dummy"
    data = tmp_path_factory.mktemp("data")  # empty: no measured data
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    foreign_git_repo(elsewhere)
    with registered(), pytest.MonkeyPatch.context() as mp:
        mp.chdir(elsewhere)
        run_campaign([DUMMY], out, data_dir=data)
    return out


def write_gauge_curve(data_dir: Path, sidecar: bool = True) -> Path:
    """A measured flow height at the dummy's gauge (CSV in cm + provenance sidecar)."""
    folder = data_dir / DUMMY
    folder.mkdir(parents=True, exist_ok=True)
    csv = folder / "gauge_downstream.csv"
    csv.write_text("# test curve\nt,h\n0.0,10.0\n0.025,10.0\n0.05,10.5\n")
    if sidecar:
        (folder / "gauge_downstream.meta.json").write_text(json.dumps({
            "source": "made up", "figure": "none", "quantity": "gauge_flow_height",
            "x_units": "s", "y_units": "cm", "station": "downstream",
            "digitisation_uncertainty": {"x": 0.001, "y": 0.1}}))
    return csv
