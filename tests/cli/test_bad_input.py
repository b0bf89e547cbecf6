"""Issue 14, items 4-7: every bad input is a clear exit, never a traceback, nothing left behind.

A catalogue of broken scenes and scene files through ``graflow run`` (the solver must not
run: it is replaced by a function that fails the test); the output-path checks made before
the first step; the other exits (max_steps used up, a blown-up run next to an existing file,
an I/O error while writing, an internal error).
"""

from __future__ import annotations

import copy
import errno
import importlib.util
import json
import os
import tempfile
import time
import tracemalloc
from pathlib import Path
from typing import Any

import pytest
import yaml
from typer.testing import CliRunner

import graflow.io
import graflow.schemas
import graflow.solver
from graflow.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_IO, EXIT_MAX_STEPS, EXIT_RUN_FAILED, app
from graflow.io import open_run
from graflow.schemas import SceneError, load_scene

HERE = Path(__file__).resolve().parent
runner = CliRunner()


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


validation = _module(HERE.parent / "unit" / "schemas" / "test_validation.py", "_graflow_validation_cases")
io_fixtures = _module(HERE.parent / "io" / "test_cf.py", "_graflow_io_fixtures_bad_input")

#: A small valid fluid scene (20 cells, 0.05 s) that the solver runs in a few steps.
TINY: dict[str, Any] = {
    "domain": {"length": 1.0, "cells": 20, "left": "wall", "right": "wall"},
    "fluid": {"density": 1000.0},
    "initial": {"fluid_layer": {"thickness": {"background": 0.1, "shapes": [
        {"kind": "box", "start": 0.0, "end": 0.5, "value": 0.1}]}}},
    "numerics": {"end_time": 0.05, "output_interval": 0.01},
}


def tiny(**changes: Any) -> dict[str, Any]:
    """TINY with dotted-path changes."""
    d = copy.deepcopy(TINY)
    for path, value in changes.items():
        *keys, last = path.split(".")
        node = d
        for k in keys:
            node = node.setdefault(k, {})
        node[last] = value
    return d


def _alias_bomb() -> str:
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for prev, name in zip("abcdefghi", "bcdefghij"):
        lines.append(f"{name}: &{name} [" + ",".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


BOMB = _alias_bomb()
assert len(BOMB) < 700  # the 601-byte kind: 9**10 values once expanded


def _under(key: str, text: str) -> str:
    return f"{key}:\n" + "".join(f"  {line}\n" for line in text.splitlines())


# (id, file suffix, file content (str, bytes, or a dict dumped in the suffix's format),
#  fragments of the error message: the field, or what names the problem)
STRICT = [
    ("courant-true", ".yaml", tiny(**{"numerics.courant": True}), ["numerics.courant", "not a boolean"]),
    ("theta-yes", ".yaml", yaml.safe_dump(TINY) + "", None),  # replaced below
    ("courant-string", ".yaml", tiny(**{"numerics.courant": "0.4"}), ["numerics.courant", "not a string", "'0.4'"]),
    ("cells-float", ".yaml", tiny(**{"domain.cells": 50.0}), ["domain.cells", "valid integer", "(got 50.0)"]),
    ("cells-float-json", ".json", tiny(**{"domain.cells": 50.0}), ["domain.cells", "(got 50.0)"]),
    ("cells-float-toml", ".toml", None, ["domain.cells", "(got 50.0)"]),  # written below
    ("cells-string-json", ".json", tiny(**{"domain.cells": "20"}), ["domain.cells", "not a string"]),
    ("cells-true", ".yaml", tiny(**{"domain.cells": True}), ["domain.cells", "not a boolean"]),
    ("max-steps-float", ".yaml", tiny(**{"numerics.max_steps": 1e6}), ["numerics.max_steps", "valid integer"]),
    ("halvings-bool", ".yaml", tiny(**{"numerics.max_step_halvings": False}), ["numerics.max_step_halvings"]),
    ("end-time-string", ".yaml", tiny(**{"numerics.end_time": "1"}), ["numerics.end_time", "not a string"]),
    ("end-time-null", ".yaml", tiny(**{"numerics.end_time": None}), ["numerics.end_time", "valid number"]),
    ("length-bool", ".json", tiny(**{"domain.length": True}), ["domain.length", "not a boolean"]),
    ("density-string", ".toml", tiny(**{"fluid.density": "1000"}), ["fluid.density", "not a string"]),
    ("diameter-string-exp", ".yaml", None, ["grains.diameter", "not a string"]),  # below
    ("background-list", ".yaml", tiny(**{"initial.fluid_layer.thickness.background": [0.1]}),
     ["initial.fluid_layer.thickness.background", "valid number"]),
    ("box-value-bool", ".yaml", tiny(**{"initial.fluid_layer.thickness.shapes": [
        {"kind": "box", "start": 0.0, "end": 0.5, "value": True}]}),
     ["initial.fluid_layer.thickness.shapes[0].value", "not a boolean"]),
    ("output-times-strings", ".yaml", tiny(**{"numerics.output_interval": None, "numerics.output_times": ["0.01"]}),
     ["numerics.output_times[0]", "not a string"]),
    ("dilatancy-int", ".yaml", tiny(**{"mixture.dilatancy": 1}), ["mixture.dilatancy", "valid boolean"]),
    ("dilatancy-string", ".json", tiny(**{"mixture.dilatancy": "yes"}), ["mixture.dilatancy", "not a string"]),
    ("bed-inclination-string", ".yaml", tiny(bed={"kind": "constant", "inclination": "10"}),
     ["bed.inclination", "not a string"]),
    ("station-x-string", ".yaml", tiny(gauges={"interval": 0.01, "stations": [{"name": "a", "x": "0.5"}]}),
     ["gauges.stations[0].x", "not a string"]),
    ("title-number", ".yaml", tiny(title=5), ["title", "valid string"]),
]
STRICT[1] = ("theta-yes", ".yaml", yaml.safe_dump(TINY).replace("numerics:\n", "numerics:\n  limiter_theta: yes\n"),
             ["numerics.limiter_theta", "not a boolean"])
STRICT[5] = ("cells-float-toml", ".toml", "[domain]\nlength = 1.0\ncells = 50.0\n[fluid]\n"
             "[initial.fluid_layer.thickness]\nbackground = 0.1\n[numerics]\nend_time = 0.05\n",
             ["domain.cells", "(got 50.0)"])
STRICT[14] = ("diameter-string-exp", ".yaml", yaml.safe_dump(TINY) + "grains:\n  diameter: '1e-3'\n  density: 2500.0\n"
              "  volume_fraction: 0.6\n  rheology: {kind: coulomb, friction_angle: 25.0}\n",
              ["grains.diameter", "not a string"])

_DEEP = 100_000
FILES = [
    ("duplicate-yaml-key", ".yaml", yaml.safe_dump(TINY) + "numerics: {end_time: 1.0}\n",
     ["duplicate key 'numerics'", "line"]),
    ("duplicate-nested-yaml-key", ".yaml", yaml.safe_dump(TINY).replace(
        "  end_time: 0.05\n", "  end_time: 0.05\n  end_time: 5.0\n"), ["duplicate key 'end_time'"]),
    ("duplicate-json-key", ".json", json.dumps(TINY)[:-1] + ', "numerics": {"end_time": 1.0}}',
     ["duplicate key 'numerics'"]),
    ("duplicate-toml-key", ".toml", "title = 'a'\ntitle = 'b'\n", ["could not parse", "line 2"]),
    ("deep-yaml-flow", ".yaml", "title: " + "[" * _DEEP + "]" * _DEEP + "\n", ["nested deeper than 64"]),
    ("deep-yaml-block", ".yaml", "- " * _DEEP + "1\n", ["nested deeper than 64"]),
    ("deep-json", ".json", '{"title": ' + "[" * _DEEP + "]" * _DEEP + "}", ["nested deeper than 64"]),
    ("deep-json-objects", ".json", '{"a": ' * _DEEP + "1" + "}" * _DEEP, ["nested deeper than 64"]),
    ("deep-toml", ".toml", "title = " + "[" * _DEEP + "]" * _DEEP + "\n", ["nested deeper than 64"]),
    ("alias-bomb-unknown-key", ".yaml", yaml.safe_dump(TINY) + _under("junk", BOMB), ["alias"]),
    ("alias-bomb-known-field", ".yaml", BOMB + yaml.safe_dump(TINY).replace(
        "length: 1.0", "length: *j"), ["alias"]),
    ("recursive-alias", ".yaml", yaml.safe_dump(TINY) + "junk: &x [1, *x]\n", ["recursive"]),
    ("file-too-large", ".yaml", yaml.safe_dump(TINY) + "description: '" + "x" * 4_100_000 + "'\n",
     ["bytes", "at most"]),
    ("huge-integer", ".yaml", yaml.safe_dump(TINY).replace("cells: 20", "cells: 1" + "0" * 5000),
     ["could not parse", "digits"]),
    ("long-unknown-value", ".yaml", tiny(junk=list(range(20_000))), ["junk: unknown field", "..."]),
    ("long-bad-value", ".yaml", tiny(**{"numerics.courant": list(range(20_000))}), ["numerics.courant", "..."]),
    ("yaml-syntax", ".yaml", "title: [unclosed\n", ["could not parse"]),
    ("json-syntax", ".json", '{"title": ', ["could not parse"]),
    ("toml-syntax", ".toml", "title = \n", ["could not parse"]),
    ("not-utf8", ".yaml", b"title: \xff\xfe\n", ["could not parse"]),
    ("empty-file", ".yaml", "", ["empty"]),
    ("top-level-list", ".yaml", "- 1\n- 2\n", ["must be a mapping"]),
    ("unsupported-suffix", ".txt", "title: x\n", ["unsupported scene file type '.txt'"]),
    ("unknown-top-level", ".yaml", tiny(solver={"x": 1}), ["solver: unknown field", "allowed fields"]),
    ("unknown-nested", ".yaml", tiny(**{"domain.lenght": 1.0}), ["domain.lenght: unknown field"]),
]


def _bounds_case(i: int, case: tuple) -> tuple:
    changes, loc, fragments = case
    return (f"bounds-{loc}-{i}", ".yaml", validation.scene(**changes), [f"{loc}:", *fragments])


# the existing schema-validation catalogue of tests/unit/schemas/test_validation.py, as files
BOUNDS = [_bounds_case(i, c) for i, c in enumerate(validation.BOUNDS)]
CATALOGUE = STRICT + FILES + BOUNDS
assert len(CATALOGUE) >= 60


def _write(path: Path, content: Any) -> None:
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    elif path.suffix == ".json":
        path.write_text(json.dumps(content), encoding="utf-8")
    elif path.suffix == ".toml":
        path.write_text(_toml(content), encoding="utf-8")
    else:
        path.write_text(yaml.safe_dump(content), encoding="utf-8")


def _toml(d: dict, prefix: str = "") -> str:
    """Enough TOML for these scenes: tables, scalars, lists of scalars or inline tables."""
    def value(v: Any) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return json.dumps(v)

    scalars = "".join(f"{k} = {value(v)}\n" for k, v in d.items() if not isinstance(v, dict) and v is not None)
    tables = "".join(_toml(v, f"{prefix}{k}.") for k, v in d.items() if isinstance(v, dict))
    head = f"[{prefix[:-1]}]\n" if prefix and scalars else ""
    return head + scalars + tables


@pytest.fixture
def no_solver(monkeypatch):
    def must_not_run(*args, **kwargs):
        raise AssertionError("the solver must not run for a bad scene")

    monkeypatch.setattr(graflow.solver, "run", must_not_run)


def _assert_clean_exit(res, code: int, fragments: list[str]) -> None:
    assert res.exit_code == code, res.output
    assert "Traceback" not in res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    for fragment in fragments:
        assert fragment in res.stderr, f"{fragment!r} not in {res.stderr!r}"


@pytest.mark.parametrize(("suffix", "content", "fragments"), [c[1:] for c in CATALOGUE],
                         ids=[c[0] for c in CATALOGUE])
def test_bad_scene_exits_2_names_the_problem_leaves_nothing(tmp_path, no_solver, suffix, content, fragments):
    scene = tmp_path / f"bad{suffix}"
    _write(scene, content)
    before = sorted(tmp_path.iterdir())
    t0 = time.process_time()  # this process's CPU time: other processes' load does not count
    res = runner.invoke(app, ["run", str(scene), "--output", str(tmp_path / "out.nc"), "-q"])
    elapsed = time.process_time() - t0
    _assert_clean_exit(res, EXIT_BAD_INPUT, ["error:", *fragments])
    assert sorted(tmp_path.iterdir()) == before  # no output, no temporary file
    assert max(len(line) for line in res.stderr.splitlines()) < 2000  # long values truncated
    assert elapsed < 5.0


def test_missing_scene_file(tmp_path, no_solver):
    res = runner.invoke(app, ["run", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "o.nc")])
    _assert_clean_exit(res, EXIT_BAD_INPUT, ["nope.yaml", "not found"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["deep-yaml-flow", "deep-yaml-block", "deep-json", "deep-toml",
                                  "alias-bomb-unknown-key", "alias-bomb-known-field"])
def test_bombs_exit_fast_and_small(tmp_path, name):
    """The issue's measure: the alias bomb and 10**5-deep nesting within 1 s and 100 MB."""
    _, suffix, content, _ = next(c for c in CATALOGUE if c[0] == name)
    path = tmp_path / f"bomb{suffix}"
    _write(path, content)
    t0 = time.process_time()  # CPU time: a loaded machine does not make it fail
    with pytest.raises(SceneError):
        load_scene(path)
    assert time.process_time() - t0 < 1.0
    tracemalloc.start()
    try:
        with pytest.raises(SceneError):
            load_scene(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6


def test_strict_numbers_still_take_what_users_write(tmp_path):
    """YAML 1.2 floats (1e-3, .5, 5E2), ints for floats, merge keys that override."""
    text = (yaml.safe_dump(TINY).replace("end_time: 0.05", "end_time: 5e-2")
            .replace("density: 1000.0", "density: 1E3").replace("length: 1.0", "length: 1"))
    path = tmp_path / "ok.yaml"
    path.write_text(text)
    s = load_scene(path)
    assert (s.numerics.end_time, s.fluid.density, s.domain.length) == (0.05, 1000.0, 1.0)
    merged = tmp_path / "merged.yaml"
    merged.write_text("defaults: &d {end_time: 1.0, courant: 0.3}\n"
                      + yaml.safe_dump({k: v for k, v in TINY.items() if k != "numerics"})
                      + "numerics:\n  <<: *d\n  end_time: 0.05\n")
    with pytest.raises(SceneError) as ei:  # 'defaults' is unknown; the merge itself is fine
        load_scene(merged)
    assert ei.value.errors[0].startswith("defaults: unknown field")
    assert not any("duplicate" in e for e in ei.value.errors)


# --- output path, checked before the first step ---------------------------------------------

@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


def test_directory_as_output(tmp_path, scene_file, no_solver):
    (tmp_path / "out.nc").mkdir()
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "out.nc")])
    _assert_clean_exit(res, EXIT_BAD_INPUT, [str(tmp_path / "out.nc"), "is a directory"])
    assert len(res.stderr.strip().splitlines()) == 1
    assert list((tmp_path / "out.nc").iterdir()) == []


def test_missing_output_directory(tmp_path, scene_file, no_solver):
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "no" / "out.nc")])
    _assert_clean_exit(res, EXIT_BAD_INPUT, [str(tmp_path / "no"), "does not exist"])
    assert len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "no").exists()


def test_read_only_output_directory(tmp_path, scene_file, no_solver, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "out.nc").write_bytes(b"old")
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):
            # root writes anywhere: the directory refuses files as a read-only one would
            real = tempfile.mkstemp

            def refuse(*args, dir=None, **kwargs):
                if dir is not None and Path(dir) == ro:
                    raise PermissionError(errno.EACCES, "Permission denied")
                return real(*args, dir=dir, **kwargs)

            monkeypatch.setattr(tempfile, "mkstemp", refuse)
        res = runner.invoke(app, ["run", str(scene_file), "-o", str(ro / "out.nc")])
        _assert_clean_exit(res, EXIT_BAD_INPUT, [str(ro), "not writable"])
        assert len(res.stderr.strip().splitlines()) == 1
        assert sorted(p.name for p in ro.iterdir()) == ["out.nc"]
        assert (ro / "out.nc").read_bytes() == b"old"
    finally:
        ro.chmod(0o755)


def test_output_is_the_scene(tmp_path, scene_file, no_solver):
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(scene_file)])
    _assert_clean_exit(res, EXIT_BAD_INPUT, [str(scene_file), "overwrite the scene"])


# --- the other exits ------------------------------------------------------------------------

def test_max_steps_used_up_exits_4_with_time_and_field(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(tiny(**{"numerics.max_steps": 2})))
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "out.nc"), "-q"])
    _assert_clean_exit(res, EXIT_MAX_STEPS, ["numerics.max_steps = 2 reached at t = ",
                                             "raise numerics.max_steps", "nothing written"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


def test_output_interval_longer_than_the_run_is_a_recorded_warning(tmp_path):
    scene = tmp_path / "scene.yaml"
    scene.write_text(yaml.safe_dump(tiny(**{"numerics.output_interval": 1.0})))
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "out.nc"), "-q"])
    assert res.exit_code == 0, res.output
    assert "warning: numerics.output_interval = 1 s is longer than numerics.end_time" in res.stderr
    main, _ = open_run(tmp_path / "out.nc")
    assert "numerics.output_interval" in main.attrs["graflow_warnings"]
    assert main.sizes["time"] == 2


def test_h_min_large_against_a_shallow_flow_is_a_recorded_warning(tmp_path):
    # a 5 mm flow at the default h_min = 1e-4 m (2 %; docs/numerics.md, "The dry threshold")
    scene = tmp_path / "scene.yaml"
    shallow = {"background": 0.0, "shapes": [{"kind": "box", "start": 0.0, "end": 0.5,
                                              "value": 0.005}]}
    scene.write_text(yaml.safe_dump(tiny(**{"initial.fluid_layer.thickness": shallow})))
    res = runner.invoke(app, ["run", str(scene), "-o", str(tmp_path / "out.nc"), "-q"])
    assert res.exit_code == 0, res.output
    assert "warning: numerics.h_min = 0.0001 m is 2 % of the deepest initial flow" in res.stderr
    main, _ = open_run(tmp_path / "out.nc")
    assert "numerics.h_min" in main.attrs["graflow_warnings"]


@pytest.fixture
def fake_run(monkeypatch):
    state = {"failed": True, "error": None}

    def run(scene, progress=None):
        if state["error"] is not None:
            raise state["error"]
        return io_fixtures.synthetic_result(failed=state["failed"])

    monkeypatch.setattr(graflow.schemas, "load_scene", lambda path: io_fixtures.StandInScene())
    monkeypatch.setattr(graflow.solver, "run", run)
    return state


def test_failed_run_keeps_an_existing_output(tmp_path, scene_file, fake_run):
    out = tmp_path / "out.nc"
    out.write_bytes(b"old")
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q"])
    _assert_clean_exit(res, EXIT_RUN_FAILED, ["out.failed.nc", "is kept"])
    assert out.read_bytes() == b"old"
    main, _ = open_run(tmp_path / "out.failed.nc")
    assert main.attrs["graflow_status"] == "failed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.failed.nc", "out.nc", "scene.yaml"]


def test_failed_run_replaces_the_output_with_overwrite(tmp_path, scene_file, fake_run):
    out = tmp_path / "out.nc"
    out.write_bytes(b"old")
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q", "--overwrite"])
    assert res.exit_code == EXIT_RUN_FAILED, res.output
    assert open_run(out)[0].attrs["graflow_status"] == "failed"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.nc", "scene.yaml"]


def test_io_error_while_writing_exits_5_with_the_path(tmp_path, scene_file, fake_run, monkeypatch):
    fake_run["failed"] = False

    def full_disk(path, *args, **kwargs):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(graflow.io, "write_netcdf", full_disk)
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "out.nc"), "-q"])
    _assert_clean_exit(res, EXIT_IO, [f"cannot write output {str(tmp_path / 'out.nc')!r}",
                                      "No space left on device"])
    assert len(res.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


def test_internal_error_short_message_and_traceback_file(tmp_path, scene_file, fake_run, monkeypatch):
    fake_run["error"] = ZeroDivisionError("a bug")
    crash_dir = tmp_path / "tmp"
    crash_dir.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(crash_dir))
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "out.nc"), "-q"])
    _assert_clean_exit(res, EXIT_INTERNAL, ["internal error (ZeroDivisionError: a bug)", "full traceback in"])
    crash, = crash_dir.iterdir()
    assert crash.name.startswith("graflow-crash-") and str(crash) in res.stderr
    assert "Traceback" in crash.read_text() and "ZeroDivisionError" in crash.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml", "tmp"]


def test_unwritable_output_directory_simulated(tmp_path, scene_file, no_solver, monkeypatch):
    """The same check where chmod cannot make it (root): the probe file cannot be created."""
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(tmp_path / "out.nc")])
    _assert_clean_exit(res, EXIT_BAD_INPUT, [str(tmp_path), "not writable", "Permission denied"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]
