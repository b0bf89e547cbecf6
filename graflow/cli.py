"""The ``graflow`` command line: run a scene, plot a run, print the schema and variables,
copy the example scenes (``graflow examples``), run validation experiments into a campaign
directory (``graflow experiment``), measure the speed–accuracy trade of a case
(``graflow tradeoff``).

Exit codes of ``graflow run`` (the other commands use 0, 2 and 3 alike):

* 0 success;
* 1 internal error: a short message and the file (in the temporary directory) holding the
  full traceback;
* 2 invalid input: the scene (the message names the field, the value and what is allowed),
  an unreadable or refused scene file, an unusable output path (missing or unwritable
  directory, a directory given as output); checked before the first step, nothing written;
* 3 the run blew up: the output is written up to the last good state (next to an existing
  output file, as OUT.failed.nc, unless --overwrite);
* 4 ``numerics.max_steps`` used up before ``numerics.end_time``: the message gives the time
  reached; nothing written;
* 5 the output could not be written: too little free space for the estimated size
  (checked before the first step) or an I/O error while writing: one line with the path;
* 130 / 143 stopped by SIGINT / SIGTERM: the file holds every output time reached and
  says ``interrupted``; the message names it and the ``--resume`` command.

``graflow run`` appends each output time to a working file as it is reached (NetCDF
classic, committed per output time: see :mod:`graflow.io.netcdf`), which the final
NetCDF-4 file replaces when the run ends; ``--resume`` continues an incomplete one.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.markup import escape

from graflow._version import __version__
from graflow.display import Display

EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3
EXIT_MAX_STEPS = 4
EXIT_IO = 5

app = typer.Typer(
    name="graflow",
    help="Depth-averaged grain-fluid flow simulations with CF-NetCDF output.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _error(message: str, code: int) -> typer.Exit:
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"graflow {__version__}")
        raise typer.Exit()


#: the commands that draw: matplotlib's non-interactive Agg backend before they start
PLOTTING_COMMANDS = ("plot", "experiment", "tradeoff", "sweep")


@app.callback()
def main(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option(
        "--version", callback=_version, is_eager=True, help="Show the version and exit.")
    ] = False,
) -> None:
    """Depth-averaged grain-fluid flow simulations with CF-NetCDF output."""
    if ctx.invoked_subcommand in PLOTTING_COMMANDS:  # files only, never a window
        import matplotlib

        matplotlib.use("Agg")


def _check_output(out: Path, scene: Path) -> None:
    """Everything about the output path that can be checked before the first step."""
    if out.resolve() == scene.resolve():
        raise _error(f"output {str(out)!r} would overwrite the scene file", EXIT_BAD_INPUT)
    if out.is_dir():
        raise _error(f"output {str(out)!r} is a directory; give a file name (e.g. "
                     f"{str(out / (scene.stem + '.nc'))!r})", EXIT_BAD_INPUT)
    if not out.parent.is_dir():
        raise _error(f"output directory {str(out.parent)!r} does not exist", EXIT_BAD_INPUT)
    if out.exists() and not out.is_file():
        raise _error(f"output {str(out)!r} exists and is not a regular file", EXIT_BAD_INPUT)
    try:  # the write goes through a temporary file in the same directory: try one
        fd, probe = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".probe", dir=out.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise _error(f"output directory {str(out.parent)!r} is not writable "
                     f"({exc.strerror or exc})", EXIT_BAD_INPUT) from None


def _beside(out: Path, tag: str) -> Path:
    """``OUT.<tag>.nc`` next to ``out`` (``OUT.<tag>-k.nc`` where that name is taken by
    something that is not a file)."""
    candidate = out.with_name(f"{out.stem}.{tag}{out.suffix}")
    k = 1
    while candidate.exists() and not candidate.is_file():
        candidate = out.with_name(f"{out.stem}.{tag}-{k}{out.suffix}")
        k += 1
    return candidate


def _failed_output(out: Path) -> Path:
    """Where a failed run writes when ``out`` already holds a file: next to it."""
    return _beside(out, "failed")


def _io_error(exc: OSError) -> typer.Exit:
    """One line naming the path and the operating system's reason, exit :data:`EXIT_IO`."""
    where = exc.filename if exc.filename is not None else "output"
    return _error(f"cannot write {str(where)!r}: {exc.strerror or exc}", EXIT_IO)


def _internal_error(exc: BaseException) -> typer.Exit:
    """A short message and the full traceback in a file of the temporary directory."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    text = "".join(traceback.format_exception(exc))
    try:
        fd, name = tempfile.mkstemp(prefix=f"graflow-crash-{stamp}-", suffix=".txt")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"graflow {__version__}\n{' '.join(sys.argv)}\n\n{text}")
        where = f"full traceback in {name}"
    except OSError:
        where = "the traceback could not be saved"
    summary = " ".join(f"{type(exc).__name__}: {exc}".split())
    if len(summary) > 200:
        summary = summary[:197] + "..."
    return _error(f"internal error ({summary}); {where}; please report it", EXIT_INTERNAL)


@app.command()
def run(
    scene: Annotated[Path, typer.Argument(help="Scene file (YAML, TOML or JSON).")],
    output: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--output", "-o", help="Output NetCDF file.",
        show_default="SCENE with suffix .nc")] = None,
    overwrite: Annotated[bool, typer.Option(
        "--overwrite", help="Let this run replace an existing output file from its start "
                            "(without it, the run writes OUT.partial.nc and replaces OUT "
                            "when it completes; a failed run writes OUT.failed.nc).")] = False,
    resume: Annotated[bool, typer.Option(
        "--resume", help="Continue the incomplete run in OUT (or OUT.partial.nc) from its "
                         "last output time or checkpoint; the scene must be the one it "
                         "was started with.")] = False,
    checkpoint_interval: Annotated[Optional[float], typer.Option(  # noqa: UP007
        "--checkpoint-interval", min=0.001, metavar="SECONDS",
        help="Also save the state every SECONDS of wall time between output times (for "
             "--resume of runs with sparse output).", show_default="off")] = None,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress display (the final summary is still printed).")] = False,
) -> None:
    """Run SCENE and write the CF-NetCDF output (appended as the run goes: a killed or
    interrupted run keeps every output time reached, and --resume continues it)."""
    from graflow.controller import StopRequests

    with StopRequests() as stop:
        try:
            _run(scene, output, overwrite, quiet, resume, checkpoint_interval, stop)
        except typer.Exit as exc:
            if stop.signum is not None and exc.exit_code == 128 + stop.signum:
                _end_interrupted(exc.exit_code)
            raise
        except typer.Abort:
            raise
        except Exception as exc:  # noqa: BLE001 - every failure is a clear exit, never a traceback
            raise _internal_error(exc) from None


def _end_interrupted(code: int) -> None:
    """End an interrupted run now: its file is closed and its message written, and the
    interpreter's teardown (numba, xarray, HDF5: up to a second) would only delay the exit
    a signal asked for.  Only when the command writes to the process's own streams (not
    inside a test runner that captures them)."""
    if sys.stdout is sys.__stdout__ and sys.stderr is sys.__stderr__:
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


def _partial_output(out: Path) -> Path:
    """Where a run writes as it goes while ``out`` holds an earlier file: next to it."""
    return _beside(out, "partial")


#: (time, x) variables of the output of a path, and rows of its stepper state (an upper
#: bound for the free-space estimate)
_SIZE_SINGLE, _SIZE_TWO_PHASE = (8, 2), (24, 8)


def _size_estimate(scene_obj) -> int:
    """Bytes a run needs while it ends: its working file and its final file (uncompressed,
    an upper bound) side by side: cells × output times × (variables + state rows)."""
    from graflow import solver

    variables, rows = _SIZE_TWO_PHASE if solver.needs_two_phase(scene_obj) else _SIZE_SINGLE
    cells = scene_obj.domain.cells + 4
    times = len(scene_obj.numerics.output_time_array())
    stations = len(scene_obj.gauges.stations) if scene_obj.gauges else 0
    gauge_times = (int(scene_obj.numerics.end_time / scene_obj.gauges.interval) + 1
                   if scene_obj.gauges else 0)
    per_time = cells * (2 * variables + rows) * 8
    return times * per_time + stations * gauge_times * (2 * variables + rows) * 8 + 1_000_000


def _check_free_space(out: Path, scene_obj) -> None:
    import shutil

    try:
        need = _size_estimate(scene_obj)
    except AttributeError:  # a stand-in scene without domain or numerics (tests)
        return
    try:
        free = shutil.disk_usage(out.parent).free
    except OSError:
        return
    if free < need:
        raise _error(f"not enough free space for {str(out)!r}: the run needs about "
                     f"{need / 1e6:.3g} MB (cells × output times × variables), "
                     f"{str(out.parent)!r} has {free / 1e6:.3g} MB free", EXIT_IO)


def _scene_difference(stored: str, given: str) -> str:
    """The first field whose value differs between two scene JSON texts."""
    def walk(a, b, path):
        if isinstance(a, dict) and isinstance(b, dict):
            for key in list(a) + [k for k in b if k not in a]:
                found = walk(a.get(key), b.get(key), (*path, str(key)))
                if found:
                    return found
            return None
        if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
            for i, (x, y) in enumerate(zip(a, b)):
                found = walk(x, y, (*path, str(i)))
                if found:
                    return found
            return None
        if a != b:
            return f"{'.'.join(path) or 'scene'}: {json.dumps(a)[:80]} in the file, " \
                   f"{json.dumps(b)[:80]} given"
        return None

    try:
        return walk(json.loads(stored), json.loads(given), ()) or "the scenes differ"
    except ValueError:
        return "the file's scene is not readable"


def _resume_source(out: Path, scene_obj):
    """The working file to resume for ``out`` (``out`` itself or ``OUT.partial.nc``) and
    its :class:`~graflow.io.netcdf.RunFileInfo`; (None, None) when there is nothing to
    resume; exits for a file that cannot be resumed."""
    from graflow.io.netcdf import inspect_run

    infos = []
    for path in (out, _partial_output(out)):
        if not path.is_file():
            continue
        try:
            info = inspect_run(path)
        except OSError as exc:
            raise _error(f"--resume: {exc}", EXIT_BAD_INPUT) from None
        if info is None:
            raise _error(f"--resume: {str(path)!r} is not a graflow output file",
                         EXIT_BAD_INPUT)
        infos.append(info)
        if info.incomplete:
            if info.scene_json != scene_obj.to_json():
                raise _error(f"--resume: {str(path)!r} was written by another scene "
                             f"({_scene_difference(info.scene_json, scene_obj.to_json())}); "
                             "resume with the scene it was started with", EXIT_BAD_INPUT)
            return path, info
    if infos and infos[0].status == "completed":
        return "complete", infos[0]
    if infos and infos[0].status == "blew_up":
        raise _error(f"--resume: {str(out)!r} holds a run that blew up; it cannot be resumed "
                     "(run without --resume to start over)", EXIT_BAD_INPUT)
    return None, None


def _run(scene: Path, output: Path | None, overwrite: bool, quiet: bool, resume: bool = False,
         checkpoint_interval: float | None = None, stop=None) -> None:
    from graflow.controller import RunInterrupted, StopRequests

    stop = stop if stop is not None else StopRequests()
    out = output if output is not None else scene.with_suffix(".nc")
    state = {"output": None, "out": out, "scene": scene}
    try:
        _run_steps(scene, out, overwrite, quiet, resume, checkpoint_interval, stop, state)
    except RunInterrupted as exc:
        with stop.ignoring():
            raise _interrupted(exc.signum or stop.signum or 0, state) from None


def _interrupted(signum: int, state: dict) -> typer.Exit:
    """Close the working file as interrupted; the message says where the output is."""
    import signal as _signal

    name = _signal.Signals(signum).name if signum else "a stop request"
    code = 128 + signum if signum else 130
    sink = state["output"]
    if sink is None or sink.records == 0:
        typer.echo(f"interrupted by {name} before the first output time; nothing written",
                   err=True)
        return typer.Exit(code)
    sink.close("interrupted")
    where, out = sink.path, state["out"]
    kept = f"; {out} is kept" if where != out else ""
    typer.echo(f"interrupted by {name}: {where} holds {sink.records} of {sink.planned_times} "
               f"output times (t ≤ {sink.last_time:.6g} s){kept}; continue with: graflow "
               f"run {state['scene']} -o {out} --resume", err=True)
    return typer.Exit(code)


def _run_steps(scene: Path, out: Path, overwrite: bool, quiet: bool, resume: bool,
               checkpoint_interval: float | None, stop, state: dict) -> None:
    from graflow.schemas import SceneError, load_scene

    _check_output(out, scene)
    try:
        scene_obj = load_scene(scene)
    except SceneError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except OSError as exc:
        raise _error(f"cannot read scene {str(scene)!r}: {exc}", EXIT_BAD_INPUT) from None
    warnings = getattr(scene_obj, "input_warnings", list)()
    for warning in warnings:
        typer.echo(f"warning: {warning}", err=True)

    from graflow import solver
    from graflow.controller import RunHooks, hooks_installed
    from graflow.io import gauge_dataset, netcdf, to_dataset

    for name in (out, _partial_output(out), _failed_output(out)):
        netcdf.remove_stale_temps(name)  # of runs killed while they wrote these
    working, resumed = None, None
    if resume:
        working, info = _resume_source(out, scene_obj)
        if working == "complete":
            typer.echo(f"{out} is complete (status completed); nothing to resume")
            return
        if working is None:
            typer.echo(f"note: no incomplete run in {out}; starting from t = 0", err=True)
        elif info.times == 0:  # created, killed before its first output time
            resume = False
    elif out.is_file():
        try:
            info = netcdf.inspect_run(out)
        except OSError:
            info = None
        if info is not None and info.incomplete:
            typer.echo(f"note: {out} holds an incomplete run ({info.summary()}); --resume "
                       "continues it; this run starts from t = 0", err=True)
    if working is None:
        working = out if overwrite or not out.exists() else _partial_output(out)
    existing = out.exists() and working != out
    _check_free_space(out, scene_obj)
    attrs = {"graflow_warnings": "; ".join(warnings)} if warnings else {}
    try:
        planned = len(scene_obj.numerics.output_time_array())
    except AttributeError:  # a stand-in scene (tests)
        planned = 0
    if working.exists() and resume:
        try:
            resumed = netcdf.RunFile.reopen(working)
            resume_state = resumed.resume_state()
        except (OSError, KeyError, ValueError, IndexError) as exc:
            if resumed is not None:
                resumed.close()
            raise _error(f"--resume: cannot resume {str(working)!r}: {exc}",
                         EXIT_BAD_INPUT) from None
        typer.echo(f"resuming {working} ({info.summary()}) from t = "
                   f"{resume_state.time:.6g} s", err=True)
    else:
        resume_state = None
    sink = netcdf.RunOutput(working, planned, stop, attrs, resumed)
    state["output"] = sink
    hooks = RunHooks(on_output=sink.record, on_checkpoint=sink.checkpoint,
                     checkpoint_interval=checkpoint_interval, resume=resume_state)
    try:
        with Display(quiet) as display, hooks_installed(hooks):
            display.compiling([scene_obj])
            result = solver.run(scene_obj, progress=display.run_callback(scene.stem))
    except solver.UnsupportedSceneError as exc:
        sink.discard()
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except solver.MaxStepsExceeded as exc:
        sink.discard()
        raise _error(f"{exc} (nothing written)", EXIT_MAX_STEPS) from None
    except OSError as exc:
        with stop.deferred():
            sink.close("failed")
        held = (f" ({sink.path} keeps {sink.records} output times; free space, then "
                "--resume)" if sink.records else "")
        if not sink.records:
            sink.discard()
        raise _error(f"cannot write output {str(sink.path)!r}: {exc.strerror or exc}{held}",
                     EXIT_IO) from None
    except Exception:
        with stop.deferred():
            sink.close("failed")
        raise
    with stop.deferred():
        sink.close()
    failed = result.status == "failed"
    target = _failed_output(out) if failed and existing and not overwrite else out
    ds = to_dataset(result)
    ds.attrs.update(attrs)
    ds.attrs[netcdf.RUN_STATUS] = "blew_up" if failed else "completed"
    import graflow.io

    try:
        with stop.abandoning(lambda signum: _abandon_final_write(signum, sink, out, scene)):
            graflow.io.write_netcdf(target, ds, gauge_dataset(result))
    except OSError as exc:
        held = ""
        if sink.records:
            netcdf.mark_status(sink.path, "failed")
            held = (f" ({sink.path} keeps all {sink.records} output times: free space, then "
                    "--resume)")
        raise _error(f"cannot write output {str(target)!r}: {exc.strerror or exc}{held}",
                     EXIT_IO) from None
    with stop.ignoring():  # the final file is in place: the run has completed
        if sink.file is not None and sink.path != target and sink.path.exists():
            sink.path.unlink()
    if failed:
        message = result.failure.message if result.failure is not None else "run failed"
        typer.echo(f"run failed: {message}", err=True)
        kept = f"; {out} is kept (--overwrite replaces it)" if target != out else ""
        typer.echo(f"wrote {target} (up to the last good state){kept}", err=True)
        raise typer.Exit(EXIT_RUN_FAILED)
    typer.echo(f"wrote {out} ({result.steps} steps, {result.wall_time:.3g} s wall time)")


def _abandon_final_write(signum: int, sink, out: Path, scene: Path) -> bool:
    """A signal while the final file is written: if it is not in place yet, abandon the
    write (remove its temporary file, mark the working file interrupted: it holds every
    output time, --resume finishes it) and end the process at once (an exception inside
    the NetCDF library's write can hang on its lock); if it is, let the run end normally."""
    import signal as _signal

    from graflow.io import netcdf

    pending = [p for p in netcdf.LIVE_TEMPS if p.exists()]
    if not pending:
        return False
    for tmp in pending:
        with contextlib.suppress(OSError):
            tmp.unlink()
    name = _signal.Signals(signum).name
    message = f"interrupted by {name} while writing the final file; nothing written\n"
    if sink.file is not None and sink.path.exists():
        marked = netcdf.mark_status(sink.path, "interrupted")
        message = (f"interrupted by {name} while writing the final file: {sink.path} holds "
                   f"all {sink.records} output times"
                   + (" (status interrupted)" if marked else "")
                   + f"; finish with: graflow run {scene} -o {out} --resume\n")
    with contextlib.suppress(OSError):
        os.write(2, message.encode("utf-8", "replace"))
    os._exit(128 + signum)


@app.command()
def plot(
    path: Annotated[Path, typer.Argument(help="A graflow NetCDF output file.")],
    out_dir: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--out-dir", "-d", help="Directory for the images.",
        show_default="PATH without suffix + '_plots'")] = None,
    animate: Annotated[bool, typer.Option("--animate", help="Also write a GIF.")] = False,
) -> None:
    """Plot profiles (PNG) and optionally an animation (GIF) of a run."""
    from graflow.io import open_run

    try:
        ds, _gauges = open_run(path)
    except OSError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    missing = [n for n in ("time", "bed_elevation", "free_surface_elevation") if n not in ds]
    if missing:
        raise _error(f"{str(path)!r} is not a graflow output file (no {missing[0]})",
                     EXIT_BAD_INPUT)

    from graflow.plotting import animate as make_gif
    from graflow.plotting import plot_profiles

    directory = out_dir if out_dir is not None else path.with_name(f"{path.stem}_plots")
    try:
        written = plot_profiles(ds, directory)
        if animate:
            written.append(make_gif(ds, directory / f"{path.stem}.gif"))
    except (ValueError, OSError) as exc:  # e.g. no output times, unwritable directory
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    for p in written:
        typer.echo(str(p))


@app.command()
def schema(
    sweep_spec: Annotated[bool, typer.Option(
        "--sweep", help="Print the JSON Schema of sweep spec files (graflow sweep) instead.")
    ] = False,
) -> None:
    """Print the JSON Schema of scene files (or, with --sweep, of sweep specs)."""
    if sweep_spec:
        from graflow.sweep.spec import sweep_json_schema

        typer.echo(json.dumps(sweep_json_schema(), indent=2, ensure_ascii=False))
        return
    from graflow.schemas import scene_json_schema

    typer.echo(json.dumps(scene_json_schema(), indent=2, ensure_ascii=False))


@app.command()
def variables(
    markdown: Annotated[bool, typer.Option(
        "--markdown", help="Print docs/output-format.md (Markdown) instead.")] = False,
) -> None:
    """List the output variables (name, dims, units, long name)."""
    from graflow.variables import VARIABLES, markdown_table

    if markdown:
        typer.echo(markdown_table(), nl=False)
        return
    from rich.console import Console
    from rich.table import Table

    table = Table("name", "dims", "units", "symbol", "long_name", "standard_name")
    for s in VARIABLES.values():
        table.add_row(*(escape(v) for v in (s.name, f"({', '.join(s.dims)})", s.units,
                                            s.symbol, s.long_name, s.standard_name or "")))
    Console(width=200).print(table)


@app.command()
def examples(
    dest: Annotated[Path, typer.Argument(
        help="Folder to copy the example scenes into (created if missing).",
        show_default=False)],
    overwrite: Annotated[bool, typer.Option(
        "--overwrite", help="Replace files of the same name in DEST.")] = False,
    data: Annotated[bool, typer.Option(
        "--data", help="Also copy the installed measurements into DEST/data (a starting "
                       "point for --data-dir or GRAFLOW_DATA_DIR).")] = False,
) -> None:
    """Copy the example scenes (YAML, for graflow run) into DEST.

    Exit 2, writing nothing, when DEST is not a folder or a file to write exists.

    Exit 5 when a file cannot be written."""
    from graflow.examples import ExamplesError, copy_examples

    try:
        written = copy_examples(dest, overwrite=overwrite, data=data)
    except ExamplesError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except OSError as exc:
        raise _error(f"cannot write into {dest}: {exc.strerror or exc}", EXIT_IO) from None
    scenes = [p for p in written if p.parent == dest]
    for path in scenes:
        typer.echo(str(path))
    extra = len(written) - len(scenes)
    typer.echo(f"wrote {len(scenes)} example scenes to {dest}"
               + (f" and {extra} measurement files to {dest / 'data'}" if extra else "")
               + (f" (try: graflow run {scenes[0]})" if scenes else ""))


@app.command()
def experiment(
    names: Annotated[Optional[list[str]], typer.Argument(  # noqa: UP007
        help="Experiment cases or aliases (see --list).", show_default=False,
        metavar="NAME")] = None,
    out: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--out", "-o", help="Campaign directory (default: campaigns/NAME+NAME...).")
    ] = None,
    cells: Annotated[Optional[int], typer.Option(  # noqa: UP007
        "--cells", help="Number of cells of every run (overrides the case default).")
    ] = None,
    data_dir: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--data-dir", help="Measured data, one folder per case.",
        show_default="$GRAFLOW_DATA_DIR, else the data installed with graflow")] = None,
    list_: Annotated[bool, typer.Option(
        "--list", help="List the experiments and aliases, then exit.")] = False,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress display (the final summary is still printed).")] = False,
    resolution_check: Annotated[bool, typer.Option(
        "--resolution-check/--no-resolution-check",
        help="Also run every case at twice its resolution and report the change.")] = True,
    time_step_check: Annotated[bool, typer.Option(
        "--time-step-check/--no-time-step-check",
        help="Also run every case at half its Courant number (same grid) and report the "
             "change beside that of twice the resolution.")] = True,
    runs: Annotated[Optional[list[str]], typer.Option(  # noqa: UP007
        "--runs", help="Runs of a case with a run selection (webb-2024: test codes of its "
                       "conditions table, or 'all'); repeat or separate by commas.",
        show_default=False)] = None,
    gravity: Annotated[Optional[list[float]], typer.Option(  # noqa: UP007
        "--gravity", help="Keep the runs at these gravity levels, in g (webb-2024).",
        show_default=False)] = None,
    bead_size: Annotated[Optional[list[int]], typer.Option(  # noqa: UP007
        "--bead-size", help="Keep the runs with these bead diameters, in mm; 0: fluid alone "
                            "(webb-2024).", show_default=False)] = None,
    fluid: Annotated[Optional[list[str]], typer.Option(  # noqa: UP007
        "--fluid", help="Keep the runs with these fluids: w (water), g (glycerol-water), "
                        "k (kaolin) (webb-2024).", show_default=False)] = None,
    workers: Annotated[int, typer.Option(
        "--workers", "-w", help="Run on a local dask cluster of this many worker processes "
                                "(0: one after the other in this process).", min=0)] = 0,
    scheduler: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--scheduler", help="Run on the dask scheduler at this address.",
        show_default="$GRAFLOW_SCHEDULER with --workers > 0")] = None,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Rerun the runs the directory's store recorded as failed or "
                               "blown up (the others are read back from it).")] = False,
) -> None:
    """Run validation experiments into a campaign directory (NetCDF, plots, metrics, report).

    Every run's result is kept in DIR/store: rerunning into the same directory (after an
    interruption) runs only what is missing."""
    options = {key: tuple(value) for key, value in (
        ("run_codes", [c.strip() for v in runs or () for c in v.split(",") if c.strip()]),
        ("gravity_levels", gravity), ("bead_sizes", bead_size), ("fluids", fluid)) if value}
    from graflow import campaign, datadir
    from graflow.sweep.engine import SchedulerUnreachable

    try:
        if list_:
            cases, aliases = campaign.listing()
            for case in cases:
                typer.echo(f"{case['name']}\t{case['title']}\t{case['reference']}")
            if aliases:
                typer.echo("aliases:")
                for alias, members in aliases.items():
                    typer.echo(f"{alias}\t{' '.join(members)}")
            return
        if not names:
            raise _error("name at least one experiment (graflow experiment --list); known: "
                         + ", ".join(campaign.known_names()), EXIT_BAD_INPUT)
        directory = out if out is not None else campaign.default_out_dir(names)
        with Display(quiet) as display, datadir.using(data_dir):
            if not quiet:
                display.compiling(scene for b in campaign.build_cases(names, cells, options)
                                  for scene in b.scenes.values())
            # builds every case and scene before it writes anything
            campaign.run_campaign(names, directory, cells=cells, data_dir=data_dir,
                                  progress=display.simulation,
                                  phase_progress=display.count,
                                  resolution_check=resolution_check,
                                  time_step_check=time_step_check, options=options,
                                  workers=workers, scheduler=scheduler,
                                  retry_failed=retry_failed, note=display.note)
    except campaign.CampaignInputError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except SchedulerUnreachable as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except OSError as exc:
        raise _io_error(exc) from None
    except (typer.Exit, typer.Abort):
        raise
    except Exception as exc:  # noqa: BLE001 - every failure is a clear exit, never a traceback
        raise _internal_error(exc) from None
    failed = campaign.failed_runs(directory)
    if failed:
        typer.echo(f"runs that failed or whose output is incomplete: {', '.join(failed)}",
                   err=True)
        typer.echo(f"wrote {directory} (see {directory / 'report.md'})", err=True)
        raise typer.Exit(EXIT_RUN_FAILED)
    typer.echo(f"wrote {directory} (report: {directory / 'report.md'})")


#: the cluster options of sweep and calibrate
_ClusterWorkers = Annotated[Optional[int], typer.Option(  # noqa: UP007
    "--workers", "-w", help="Worker processes of the local dask cluster (0: run in this "
                            "process).", show_default="one per core", min=0)]
_Scheduler = Annotated[Optional[str], typer.Option(  # noqa: UP007
    "--scheduler", help="Address of a running dask scheduler to submit to.",
    show_default="$GRAFLOW_SCHEDULER, else a local cluster")]


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(help="Sweep spec file (YAML, TOML or JSON; "
                                              "graflow schema --sweep).")],
    output: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--output", "-o", help="Output NetCDF file (its members' results are kept in "
                               "OUT.store next to it).",
        show_default="SPEC with suffix .nc")] = None,
    workers: _ClusterWorkers = None,
    scheduler: _Scheduler = None,
    retry_failed: Annotated[bool, typer.Option(
        "--retry-failed", help="Rerun the members recorded as failed or blown up.")] = False,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress display (the final summary is still printed).")] = False,
) -> None:
    """Run a parameter sweep into one labelled CF-NetCDF file (resumable)."""
    try:
        _sweep(spec, output, workers, scheduler, retry_failed, quiet)
    except (typer.Exit, typer.Abort):
        raise
    except Exception as exc:  # noqa: BLE001 - every failure is a clear exit, never a traceback
        raise _internal_error(exc) from None


def _sweep(spec: Path, output: Path | None, workers: int | None, scheduler: str | None,
           retry_failed: bool, quiet: bool) -> None:
    from graflow import sweep as sweeps
    from graflow.sweep.engine import SchedulerUnreachable
    from graflow.sweep.spec import SweepSpecError

    out = output if output is not None else spec.with_suffix(".nc")
    _check_output(out, spec)
    try:
        plan = sweeps.plan_sweep(spec)
    except SweepSpecError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    store = sweeps.default_store(out)
    if store.exists() and not store.is_dir():
        raise _error(f"store {str(store)!r} exists and is not a directory", EXIT_BAD_INPUT)
    for warning in sweeps.member_warnings(plan):
        typer.echo(f"warning: {warning}", err=True)
    with Display(quiet) as display:
        display.note(f"{len(plan.members)} members ({plan.design}: "
                     + " × ".join(f"{a.name} {len(a.values)}" for a in plan.axes) + ")"
                     if plan.design == "grid" else
                     f"{len(plan.members)} members ({plan.design} over "
                     + ", ".join(a.name for a in plan.axes) + ")")
        display.compiling(m.scene for m in plan.members)
        try:
            outcome = sweeps.run_sweep(spec, out, workers=workers, scheduler=scheduler,
                                       retry_failed=retry_failed, plan=plan,
                                       count=display.count, note=display.note)
        except SchedulerUnreachable as exc:
            raise _error(str(exc), EXIT_BAD_INPUT) from None
        except OSError as exc:
            raise _error(f"cannot write output {str(out)!r} or its store: "
                         f"{exc.strerror or exc}", EXIT_IO) from None
    counts = outcome.statuses
    summary = ", ".join(f"{n} {s.replace('_', ' ')}" for s, n in counts.items() if n)
    ran = (f"{outcome.summary.ran} run, {outcome.summary.reused} from the store"
           if outcome.summary.reused else f"{outcome.summary.ran} run")
    line = f"wrote {out} ({len(plan.members)} members: {summary}; {ran}; store {store})"
    if counts.get("completed", 0) != len(plan.members):
        bad = outcome.dataset["member_status"].values.ravel()
        diagnostics = outcome.dataset["member_diagnostic"].values.ravel()
        for member, (code, text) in enumerate(zip(bad, diagnostics)):
            if code != 0:
                typer.echo(f"member {member}: {text}", err=True)
        typer.echo(line, err=True)
        raise typer.Exit(EXIT_RUN_FAILED)
    typer.echo(line)


@app.command()
def calibrate(
    spec: Annotated[Path, typer.Argument(help="Calibration spec file (YAML, TOML or JSON; "
                                              "docs/sweep.md).")],
    out: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--out", "-o", help="Calibration directory (report.md, calibration.json, plots, "
                            "store).", show_default="SPEC without suffix + '_calibration'")
    ] = None,
    fit_runs: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--fit-runs", help="Comma-separated runs to fit (default: the spec's).")] = None,
    test_runs: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--test-runs", help="Comma-separated runs scored with the fitted values, not "
                            "fitted (default: the spec's).")] = None,
    workers: _ClusterWorkers = None,
    scheduler: _Scheduler = None,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress display (the final summary is still printed).")] = False,
) -> None:
    """Fit scene parameters to measured curves (a sweep, then scipy.optimize), with an
    uncertainty and the score on held-out runs."""
    from graflow.sweep.calibrate import calibrate as run_calibration
    from graflow.sweep.engine import SchedulerUnreachable
    from graflow.sweep.spec import SweepSpecError

    directory = out if out is not None else spec.with_name(f"{spec.stem}_calibration")

    def runs(text: str | None) -> list[str] | None:
        return None if text is None else [r.strip() for r in text.split(",") if r.strip()]

    try:
        with Display(quiet) as display:
            summary = run_calibration(spec, directory, workers=workers, scheduler=scheduler,
                                      fit_runs=runs(fit_runs), test_runs=runs(test_runs),
                                      note=display.note, count=display.count)
    except (SweepSpecError, SchedulerUnreachable) as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except ValueError as exc:  # a case that does not build (CampaignInputError)
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except RuntimeError as exc:
        raise _error(str(exc), EXIT_RUN_FAILED) from None
    fitted = ", ".join(f"{p} = {f['value']:.4g} ± {f['uncertainty']:.2g}"
                       for p, f in summary["parameters"].items())
    test = summary["test"]
    held = (f"; held-out RMS {test['rms']:.3g}" if test and test.get("rms") is not None
            else "")
    typer.echo(f"{fitted} (fit RMS {summary['fit']['rms']:.3g}{held})")
    typer.echo(f"wrote {directory} (report: {directory / 'report.md'})")


def _floats(text: str | None, name: str, kind=float) -> tuple | None:
    if text is None:
        return None
    try:
        return tuple(kind(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise _error(f"{name}: {text!r} is not a comma-separated list of "
                     f"{'integers' if kind is int else 'numbers'}", EXIT_BAD_INPUT) from None


@app.command()
def tradeoff(
    target: Annotated[str, typer.Argument(
        help="An experiment case (graflow experiment --list) or a scene file.",
        metavar="CASE")],
    run: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--run", help="Which run of the case (default: its first).")] = None,
    out: Annotated[Optional[Path], typer.Option(  # noqa: UP007
        "--out", "-o", help="Study directory (default: tradeoffs/CASE-RUN, or "
                            "tradeoffs/STEM for a scene file).")] = None,
    cells: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--cells", help="Comma-separated cell counts (default: N/4, N/2, N of the scene).")
    ] = None,
    courant: Annotated[str, typer.Option(
        "--courant", help="Comma-separated Courant numbers, in (0, 1].")] = "0.2,0.4,0.8",
    theta: Annotated[str, typer.Option(
        "--theta", help="Comma-separated limiter θ values, in [1, 2].")] = "1.0,1.3,2.0",
    integrator: Annotated[str, typer.Option(
        "--integrator", help="Comma-separated time integrators: forward_euler, ssp_rk2, "
                             "ssp_rk3.")] = "forward_euler,ssp_rk2,ssp_rk3",
    flux: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--flux", help="Comma-separated face fluxes of the single-medium paths: "
                       "central_upwind, low_dissipation_central_upwind.",
        show_default="the scene's numerics.flux")] = None,
    reference_cells: Annotated[Optional[int], typer.Option(  # noqa: UP007
        "--reference-cells", help="Cells of the reference run (default: 4 × the finest).")
    ] = None,
    reference_courant: Annotated[float, typer.Option(
        "--reference-courant", help="Courant number of the reference run.")] = 0.2,
    reference_integrator: Annotated[str, typer.Option(
        "--reference-integrator", help="Time integrator of the reference run.")] = "ssp_rk3",
    metric: Annotated[str, typer.Option(
        "--metric", help="Error of the plot and the recommendation: profile_rms, "
                         "profile_max, front_rms, runout, gauge_rms.")] = "profile_rms",
    target_error: Annotated[Optional[float], typer.Option(  # noqa: UP007
        "--target-error", help="Recommend the cheapest setting whose error (m) is at most "
                               "this.")] = None,
    repeat: Annotated[int, typer.Option(
        "--repeat", help="Time each setting this many times: its wall time is the fastest, "
                         "the gap to the second fastest is its timing noise.")] = 3,
    scheduler: Annotated[Optional[str], typer.Option(  # noqa: UP007
        "--scheduler", help="Address of a running dask scheduler to run the (untimed) "
                            "reference on; the timed runs stay in this process.",
        show_default="this process")] = None,
    quiet: Annotated[bool, typer.Option(
        "--quiet", "-q", help="No progress display (the final summary is still printed).")] = False,
) -> None:
    """Measure the speed–accuracy trade of a case over cells × Courant × θ × integrator
    × face flux (resumable: the runs and timings are kept in OUT/store)."""
    from pydantic import ValidationError

    from graflow import tradeoff as study
    from graflow.sweep.engine import SchedulerUnreachable

    knobs = {"courant": _floats(courant, "--courant"),
             "limiter_theta": _floats(theta, "--theta"),
             "time_integrator": tuple(v.strip() for v in integrator.split(",") if v.strip())}
    if cells is not None:
        knobs["cells"] = _floats(cells, "--cells", int)
    if flux is not None:
        knobs["flux"] = tuple(v.strip() for v in flux.split(",") if v.strip())
    try:
        label, scene = study.resolve_target(target, run)
        knobs.setdefault("cells", study.grid.default_cells(scene.domain.cells))
        grid = study.TradeoffGrid(**knobs)
    except study.TradeoffInputError as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except ValidationError as exc:
        problems = "; ".join(
            f"{study.grid.OPTIONS.get(str(e['loc'][0]), e['loc'][0])}: {e['msg']}"
            + ("" if "allowed" in e["msg"] else f" (got {e['input']!r})")
            for e in exc.errors())
        raise _error(problems.replace("Value error, ", ""), EXIT_BAD_INPUT) from None
    directory = out if out is not None else Path("tradeoffs") / label.replace("/", "-")

    try:
        with Display(quiet) as display:
            display.compiling([scene])

            def progress(text: str, done: int, total: int) -> None:
                if text == "reference":  # its own bar, from reference_progress
                    return
                if text == "plots":
                    display.count("plot and report", done, total)
                else:
                    display.count("timed runs", done, total,
                                  "" if text == "done" else text)

            summary = study.run_tradeoff(
                target, directory, grid, run=run, reference_cells=reference_cells,
                reference_courant=reference_courant,
                reference_integrator=reference_integrator, metric=metric,
                target_error=target_error, repeat=repeat, progress=progress,
                reference_progress=display.run_callback("reference"), scheduler=scheduler,
                note=display.note)
    except (study.TradeoffInputError, SchedulerUnreachable) as exc:
        raise _error(str(exc), EXIT_BAD_INPUT) from None
    except OSError as exc:
        raise _io_error(exc) from None
    except (typer.Exit, typer.Abort):
        raise
    except RuntimeError as exc:
        raise _error(str(exc), EXIT_RUN_FAILED) from None
    except Exception as exc:  # noqa: BLE001 - every failure is a clear exit, never a traceback
        raise _internal_error(exc) from None
    rec = summary["recommendation"]
    if target_error is not None:
        if rec is None:
            typer.echo(f"no setting meets {target_error:g} m ({metric}); the most accurate "
                       f"reaches {summary['best_error_m']:.3g} m: add finer grids")
        else:
            typer.echo("recommended: " + ", ".join(f"{k}={rec[k]}" for k in study.grid.KNOBS)
                       + f" ({metric} {rec['error_m']:.3g} m, {rec['wall_time_s']:.3g} s)")
            if rec.get("timing_ties"):
                typer.echo(f"not ranked by speed: {len(rec['timing_ties']) + 1} settings meet "
                           f"{target_error:g} m with wall times inside the timing noise; the "
                           "most accurate of them is recommended (see report.md)")
    timing = summary.get("timing") or {}
    if timing.get("median_relative_spread") is not None:
        typer.echo(f"timing: fastest of {timing['repeat']} per setting; noise (second "
                   f"fastest - fastest) median {timing['median_relative_noise']:.1%}, spread "
                   f"(slowest - fastest) median {timing['median_relative_spread']:.1%}, "
                   f"largest {timing['max_relative_spread']:.1%}")
    else:
        typer.echo("timing: each setting timed once, the timing noise is unknown "
                   "(--repeat K measures it)")
    store = summary.get("store") or {}
    if store.get("settings_reused"):
        typer.echo(f"resumed: {store['settings_reused']} of {store['settings']} settings "
                   f"and their timings read from {store['path']}; {store['settings_run']} "
                   "run and timed now")
    typer.echo(f"wrote {directory} (report: {directory / 'report.md'})")


if __name__ == "__main__":  # pragma: no cover
    app()
