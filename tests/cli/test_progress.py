"""What the command line shows: one progress style (graflow.display) for run, experiment and
tradeoff, labels and help texts shown whole (square brackets are not rich markup), the
"compiling kernels" notice only when numba will compile, ``-q`` keeping the summary."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import typer.main
from typer.testing import CliRunner

import graflow.solver
from graflow import kernel_cache
from graflow.cli import app
from graflow.display import Display
from graflow.schemas import load_scene

SCENES = Path(__file__).resolve().parents[2] / "experiments" / "scenes"
WIDE = {"COLUMNS": "400"}  # no wrapping: a text is found whole or not at all
FORMATS = {".yaml": "YAML", ".yml": "YAML", ".toml": "TOML", ".json": "JSON"}
runner = CliRunner()


def _synthetic_result():
    # the synthetic RunResults of tests/io/test_cf.py (as tests/cli/test_cli.py loads them)
    spec = importlib.util.spec_from_file_location(
        "_graflow_io_fixtures", Path(__file__).resolve().parents[1] / "io" / "test_cf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.synthetic_result()


def _commands():
    return typer.main.get_command(app).commands


@pytest.mark.parametrize("command", sorted(_commands()))
def test_every_help_text_is_shown_whole(command):
    res = runner.invoke(app, [command, "--help"], env=WIDE)
    assert res.exit_code == 0, res.output
    shown = " ".join(res.output.split())
    cmd = _commands()[command]
    texts = [cmd.help] + [p.help for p in cmd.params if getattr(p, "help", None)]
    texts += [p.show_default for p in cmd.params if isinstance(p.show_default, str)]
    for text in texts:
        assert " ".join(text.split()) in shown, text


def test_run_help_shows_its_default_output():
    res = runner.invoke(app, ["run", "--help"], env=WIDE)
    shown = " ".join(res.output.split())
    assert "Output NetCDF file ." not in shown  # "[default: …]" once eaten as markup
    assert "[default: (SCENE with suffix .nc)]" in shown


def test_run_help_names_exactly_the_formats_load_scene_reads(tmp_path):
    shown = runner.invoke(app, ["run", "--help"], env=WIDE).output
    help_text = re.search(r"Scene file \(([^)]*)\)", shown).group(1)
    assert help_text == "YAML, TOML or JSON"
    for suffix in (".yaml", ".yml", ".toml", ".json", ".txt"):
        path = tmp_path / f"scene{suffix}"
        path.write_text("{")  # broken in every format: parsed, not refused by its suffix
        res = runner.invoke(app, ["run", str(path), "-o", str(tmp_path / "o.nc")])
        assert res.exit_code == 2
        refused = "unsupported scene file type" in res.stderr
        assert refused == (suffix == ".txt"), (suffix, res.stderr)
        if not refused:
            assert FORMATS[suffix] in help_text


# -- the display itself -------------------------------------------------------------------


def test_display_shows_labels_with_brackets_and_one_style(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")
    labels = ["taylor-noonan-2022-dry/dry[bend radius 0.25 m]",
              "taylor-noonan-2022-saturated/saturated[uniform 1 m headbox]",
              "[bold]not markup[/bold]"]
    with Display() as d:
        d.note("note [with brackets]")
        for k, label in enumerate(labels):
            d.simulation(label, 0.5 + k, 4.0, 100)
        d.count("case/plots", 1, 3)
    err = capsys.readouterr().err
    for label in labels:
        assert label in err, label
    assert "note [with brackets]" in err
    assert "t = 0.5 / 4 s, 100 steps" in err and "1/3" in err
    lines = [li for li in err.splitlines() if "━" in li or "╸" in li]
    assert len(lines) == 4 and all("left" in li for li in lines)  # the same columns


def test_quiet_display_shows_nothing(capsys):
    with Display(quiet=True) as d:
        d.note("x")
        d.simulation("a", 1.0, 2.0, 3)
        d.count("b", 1, 2)
        assert d.compiling([object()]) is False  # not even asked
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


# -- graflow run ------------------------------------------------------------------------


@pytest.fixture
def fake_solver(monkeypatch):
    """graflow.solver.run reporting progress and returning a small real result."""
    result = _synthetic_result()

    def run(scene, progress=None):
        for k in range(5):
            progress(0.25 * k, 1.0, 10 * k)
        return result

    monkeypatch.setattr(graflow.solver, "run", run)


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "dam[1 m].yaml"  # a file name with brackets: the run's label
    path.write_text((SCENES / "dam_break_wet.yaml").read_text())
    return path


@pytest.mark.parametrize("cold", [True, False])
def test_run_says_compiling_only_when_numba_will(scene_file, fake_solver, monkeypatch,
                                                  cold):
    asked = []
    monkeypatch.setattr(kernel_cache, "will_compile",
                        lambda scenes: asked.append(list(scenes)) or cold)
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(scene_file.with_suffix(".nc"))],
                        env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert [type(s).__name__ for s in asked[0]] == ["Scene"]  # asked about this scene
    assert (kernel_cache.MESSAGE in res.stderr) is cold
    if cold:
        assert res.stderr.startswith(kernel_cache.MESSAGE)  # before the bar
    assert kernel_cache.MESSAGE not in res.stdout
    assert "dam[1 m]" in res.stderr and "t = 1 / 1 s, 40 steps" in res.stderr
    assert res.stdout.startswith(f"wrote {scene_file.with_suffix('.nc')} (")


def test_run_quiet_keeps_the_summary_and_no_notice(scene_file, fake_solver, monkeypatch):
    monkeypatch.setattr(kernel_cache, "will_compile", lambda scenes: True)
    out = scene_file.with_suffix(".nc")
    res = runner.invoke(app, ["run", str(scene_file), "-o", str(out), "-q"])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""
    assert res.stdout.startswith(f"wrote {out} (") and res.stdout.count("\n") == 1


# -- graflow tradeoff ---------------------------------------------------------------------


@pytest.fixture
def fake_study(monkeypatch, tmp_path):
    """graflow.tradeoff.run_tradeoff reporting like the real one, writing nothing."""
    import graflow.tradeoff as study

    def run_tradeoff(target, directory, grid, progress=None, reference_progress=None,
                     **kw):
        progress("reference", 0, 1)
        for k in range(3):
            reference_progress(0.05 * k, 0.1, 7 * k)
        settings = [f"cells={n} courant=0.4" for n in (50, 100)]
        for k, text in enumerate(settings):
            progress(text, k, len(settings))
        progress("done", len(settings), len(settings))
        progress("plots", 0, 1)
        progress("plots", 1, 1)
        return {"recommendation": None, "best_error_m": 0.01}

    monkeypatch.setattr(study, "run_tradeoff", run_tradeoff)


def test_tradeoff_progress_in_the_shared_style(fake_study, tmp_path, monkeypatch):
    monkeypatch.setattr(kernel_cache, "will_compile", lambda scenes: True)
    out = tmp_path / "study"
    res = runner.invoke(app, ["tradeoff", str(SCENES / "dam_break_wet.yaml"), "-o", str(out),
                              "--cells", "50,100"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    err = res.stderr
    assert err.startswith(kernel_cache.MESSAGE)
    assert re.search(r"reference .*t = 0\.1 / 0\.1 s, 14 steps", err)
    assert re.search(r"timed runs .* 2/2", err) and re.search(r"plot and report .* 1/1", err)
    assert "[1/2]" not in err and "[2/2]" not in err  # the old echo style is gone
    # the summary: the timing noise (unknown when each setting is timed once), then the files
    assert res.stdout.splitlines() == [
        "timing: each setting timed once, the timing noise is unknown (--repeat K measures it)",
        f"wrote {out} (report: {out / 'report.md'})"]


def test_tradeoff_quiet_keeps_the_summary(fake_study, tmp_path):
    out = tmp_path / "study"
    res = runner.invoke(app, ["tradeoff", str(SCENES / "dam_break_wet.yaml"), "-o", str(out),
                              "--cells", "50,100", "-q"])
    assert res.exit_code == 0, res.output
    assert res.stderr == ""  # -q keeps the summary only
    assert res.stdout.splitlines()[-1] == f"wrote {out} (report: {out / 'report.md'})"
    assert res.stdout.startswith("timing: ")


# -- the cache check itself -----------------------------------------------------------------


def test_kernels_follow_the_scene_path():
    from graflow.numerics import mixture_stepper, stepper

    # both time loops take the face fluxes and the cell update as first-class functions,
    # each with its own cache entry (layer_loop.time_loop, mixture_stepper.time_loop)
    assert kernel_cache.kernels(load_scene(SCENES / "dam_break_wet.yaml")) == (
        stepper.advance, stepper._fluxes_of, stepper.update)
    assert kernel_cache.kernels(load_scene(SCENES / "saturated_column_dense.yaml")) == (
        mixture_stepper.advance_stack, mixture_stepper.update_stack, mixture_stepper._stage,
        mixture_stepper.diagnostics)


def test_unknowable_is_not_cold():
    import numba

    @numba.njit  # no on-disk cache at all
    def plain(x):
        return x

    assert kernel_cache.is_cached(plain) is None
    assert kernel_cache.is_cached(object()) is None
    assert kernel_cache.will_compile([object()]) is False  # not a scene: no notice, no error


def test_cache_check_against_numba_itself(tmp_path):
    """Cold in a process whose NUMBA_CACHE_DIR is empty; warm, from the index files alone,
    in a fresh process after a run has written them (nothing compiled or loaded to tell)."""
    graflow.simulate(SCENES / "dam_break_wet.yaml")  # compiles or loads, writes the index
    assert kernel_cache.will_compile([load_scene(SCENES / "dam_break_wet.yaml")]) is False
    code = ("import json; from graflow import kernel_cache as kc; "
            "from graflow.schemas import load_scene; "
            f"s = load_scene({str(SCENES / 'dam_break_wet.yaml')!r}); "
            "ks = kc.kernels(s); "  # the time loop and the two kernels it takes
            "print(json.dumps([[len(k.overloads) for k in ks], [kc.is_cached(k) for k in ks], "
            "kc.will_compile([s])]))")
    cold = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env=os.environ | {"NUMBA_CACHE_DIR": str(tmp_path)})
    assert json.loads(cold.stdout) == [[0, 0, 0], [False] * 3, True]
    warm = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)  # this process's cache location
    assert json.loads(warm.stdout) == [[0, 0, 0], [True] * 3, False]


def test_two_phase_cache_check_follows_each_kernel_entry():
    """A two-phase run loads four entries of its own (the time loop, the two kernels it
    takes as first-class functions, the diagnostics); once a run has called them, the check
    finds each; the diagnostics were called with the types the compile-ahead helper
    compiles them for (graflow.two_phase.diagnostics_types)."""
    from graflow.numerics import mixture_stepper as ms
    from graflow.two_phase import TwoPhaseStepper, diagnostics_types

    scene = load_scene(SCENES / "saturated_column_dense.yaml")
    path = TwoPhaseStepper(scene)
    path.compiled_ahead = "not here"  # compiled in this process, whatever the cache holds
    t, steps, code = path.advance(0.0, 1.0, 2)
    assert (steps, code) == (2, ms.OK)
    path.result([0.0, t], [path.state(), path.state()], steps, 0.0, None)  # diagnostics
    assert kernel_cache.will_compile([scene]) is False
    assert diagnostics_types(path.grid, path.p) in ms.diagnostics.signatures
    for kernel, leading in kernel_cache.entries(path):
        assert kernel_cache.is_cached(kernel, leading) is True


def test_variables_table_shows_brackets(monkeypatch):
    import dataclasses

    import graflow.variables as variables

    name, spec = next(iter(variables.VARIABLES.items()))
    odd = dataclasses.replace(spec, long_name="thickness [of the bold layer]")
    monkeypatch.setattr(variables, "VARIABLES", {name: odd})
    res = runner.invoke(app, ["variables"])
    assert res.exit_code == 0, res.output
    assert "thickness [of the bold layer]" in res.output
