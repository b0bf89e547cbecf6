"""Campaigns: run validation experiments into a self-describing directory.

``run_campaign(names, out_dir)`` resolves the names (cases or aliases of the ``experiments``
package), builds every case and scene first (:class:`CampaignInputError` before anything is
written), then runs each scene and writes, atomically::

    out_dir/config.json          resolved case models and every run's full scene
    out_dir/provenance.json      versions, git commit, machine, timestamps, per-run stats
    out_dir/runs/<case>/<run>.nc each run's NetCDF (graflow.io.write_netcdf)
    out_dir/plots/<case>/<run>/  profiles at the case's times, regime map, gauge heights
    out_dir/metrics.json, .csv   one row per (case, run, metric) (graflow.campaign.metrics)
    out_dir/report.md            the human-readable summary
    out_dir/store/               every run's raw result, keyed by its scene (graflow.sweep.store):
                                 a rerun into the same directory runs only what is missing

The solver is deterministic, so two campaigns with the same input hold the same data (only
attributes such as history and wall time differ).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path

from graflow import datadir
from graflow.campaign.cases import (
    BuiltCase,
    CampaignInputError,
    CaseBuildError,
    ExperimentsUnavailableError,
    UnknownExperimentError,
    build_case,
    known_names,
    listing,
    load_experiments,
    resolve_names,
)
from graflow.campaign.files import canonical_json, write_json, write_text
from graflow.campaign.metrics import (
    COLUMNS,
    comparison_rows,
    conservation_rows,
    pore_pressure_rows,
    phase_volumes,
    signature_rows,
    to_csv,
)
from graflow.campaign.plots import plot_run
from graflow.campaign.provenance import environment, utc_now
from graflow.campaign.report import report

#: The campaign directory's store of run results (graflow.sweep.store)
STORE = "store"

__all__ = [
    "COLUMNS",
    "CampaignInputError",
    "CaseBuildError",
    "ExperimentsUnavailableError",
    "UnknownExperimentError",
    "build_cases",
    "canonical_json",
    "default_out_dir",
    "failed_runs",
    "known_names",
    "listing",
    "phase_volumes",
    "run_campaign",
]

#: progress(label "case/run", simulated time, end time, steps)
CampaignProgress = Callable[[str, float, float, int], None]
#: phase_progress(label "case/plots", done, total): the work after a case's runs
PhaseProgress = Callable[[str, int, int], None]


def default_out_dir(names: Sequence[str]) -> Path:
    """``campaigns/<names joined by +>``."""
    return Path("campaigns") / "+".join(names)


def build_cases(names: Sequence[str], cells: int | None = None,
                options: dict | None = None) -> list[BuiltCase]:
    """Resolve ``names`` and build every case and scene (nothing is run or written);
    ``options``: case fields set on every case (a run selection: --runs and its filters)."""
    experiments = load_experiments()
    return [build_case(n, cells, experiments, options)
            for n in resolve_names(list(names), experiments)]


def _config(built: list[BuiltCase], names: Sequence[str], cells: int | None,
            data_dir: Path, options: dict | None = None) -> dict:
    return {
        "requested": list(names),
        "cells_override": cells,
        "case_options": options or {},
        "data_dir": str(data_dir),
        "cases": {
            b.name: {
                "class": f"{b.cls.__module__}.{b.cls.__qualname__}",
                "title": str(b.cls.title),
                "reference": str(b.cls.reference),
                "profile_times": list(getattr(b.cls, "profile_times", ())),
                "gauges": dict(b.case.gauges()),
                "measurements": [
                    {"file": m.file, "run": m.run, "kind": m.kind,
                     "description": m.description}
                    for m in getattr(b.cls, "measurements", ())],
                "model": b.case.model_dump(mode="json"),
                "runs": {run: scene.model_dump(mode="json")
                         for run, scene in b.scenes.items()},
            }
            for b in built
        },
    }


def _run_one(engine, scene, label: str):
    """``(result, error)`` of ``scene`` through the campaign's engine: each scene runs once
    per campaign (a reference run two cases share, a sensitivity variant equal to the base
    reuse its result) and once ever per store (a rerun reads it back)."""
    record = engine.run({label: scene}, phase="runs")[label]
    if record.result is None:
        return None, record.diagnostic
    return record.result, None


def run_campaign(names: Sequence[str], out_dir: str | Path, cells: int | None = None,
                 data_dir: str | Path | None = None,
                 progress: CampaignProgress | None = None,
                 resolution_check: bool = True,
                 time_step_check: bool = True,
                 phase_progress: PhaseProgress | None = None,
                 options: dict | None = None, workers: int | None = 0,
                 scheduler: str | None = None, retry_failed: bool = False,
                 note: Callable[[str], None] | None = None) -> Path:
    """Run the experiments ``names`` (case names or aliases) into ``out_dir``; returns it.

    ``cells`` overrides each case's default resolution; measured curves are looked up in
    ``<data directory>/<case>/``, the data directory being ``data_dir``, else
    ``$GRAFLOW_DATA_DIR``, else the installed measurements (:mod:`graflow.datadir`).
    With ``resolution_check`` every run is repeated at twice the resolution and the change
    of its results is reported beside its error against the measurements
    (graflow.campaign.resolution); with ``time_step_check`` every run is repeated at half
    its Courant number, on its grid, and the change is reported beside the one of twice the
    resolution (:func:`graflow.campaign.resolution.time_step_rows`). Raises :class:`CampaignInputError` (unknown name, case or scene that
    does not build) before anything is written. A run that blows up is written up to its last
    good state and reported (status ``failed``); see :func:`failed_runs`. ``progress``
    follows each run, ``phase_progress`` the plots written after each case's runs.

    Every run (runs, resolution and time-step checks, sensitivity variants) goes through
    :class:`graflow.sweep.engine.Engine` and is kept in ``out_dir/store``: rerunning an
    interrupted campaign into the same directory runs only what is missing (``note`` says
    so; ``retry_failed`` reruns the runs recorded as failed). ``workers=0`` (default) runs
    them in this process, one after the other; ``workers`` N > 0 on a local dask cluster of
    N processes, None one per core; ``scheduler`` on a running dask scheduler.
    """
    out = Path(out_dir)
    data = datadir.data_dir(data_dir)
    with datadir.using(data):
        built = build_cases(names, cells, options)  # may raise: nothing written yet

    start = utc_now()
    env = environment()
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "config.json", _config(built, names, cells, data, options)
               | {"checks": {"resolution": resolution_check, "time_step": time_step_check}})
    with datadir.using(data), _engine(out, workers, scheduler, retry_failed, progress,
                                      phase_progress, note) as engine:
        _prefetch(engine, built, resolution_check, time_step_check)
        return _campaign(engine, built, names, out, cells, data, env, start,
                         resolution_check, time_step_check, phase_progress)


def _engine(out: Path, workers, scheduler, retry_failed, progress, phase_progress, note):
    from graflow.sweep.engine import Engine
    from graflow.sweep.store import Store

    engine = Engine(Store(out / STORE), workers=workers, scheduler=scheduler,
                    retry_failed=retry_failed, progress=progress, note=note)
    if not engine.in_process and phase_progress is not None:
        engine.count = lambda phase, done, total: phase_progress(phase, done, total)
    return engine


def _prefetch(engine, built: list[BuiltCase], resolution_check: bool,
              time_step_check: bool) -> None:
    """Hand the engine every run of the campaign in two batches (on dask, each batch runs
    in parallel): the cases' runs, then the resolution and time-step checks and sensitivity
    variants of the runs that gave a result."""
    engine.run({f"{b.name}/{run}": scene for b in built for run, scene in b.scenes.items()},
               phase="runs")
    if not (resolution_check or time_step_check):
        return
    checks = {}
    for b in built:
        done = {run for run, scene in b.scenes.items()
                if _run_one(engine, scene, f"{b.name}/{run}")[0] is not None}
        if resolution_check:
            checks |= {f"{b.name}/{run}@2x": scene for run, scene in _fine_scenes(b, done)}
            checks |= {f"{b.name}/{run}[{label}]": scene
                       for label, run, scene in _variant_scenes(b, done)[0]}
        if time_step_check:
            checks |= {f"{b.name}/{run}@dt/2": scene
                       for run, scene in _halved_step_scenes(b, done)}
    engine.run(checks, phase="checks")


def _campaign(engine, built, names, out, cells, data, env, start, resolution_check,
              time_step_check, phase_progress) -> Path:
    from graflow.campaign.resolution import resolution_rows
    from graflow.io import gauge_dataset, to_dataset, write_netcdf


    rows: list[dict] = []
    entries: list[dict] = []
    for b in built:
        results, gauges, runs, plots = {}, {}, {}, {}
        for run, scene in b.scenes.items():
            result, error = _run_one(engine, scene, f"{b.name}/{run}")
            if result is None:
                runs[run] = {"steps": 0, "wall_time_s": 0.0, "status": "error",
                             "paths": [], "failure": error, "file": None,
                             "output_error": None}
                plots[run] = []
                continue
            info = {"steps": int(result.steps), "wall_time_s": float(result.wall_time),
                    "status": result.status, "paths": list(result.paths),
                    "failure": result.failure.message if result.failure else None,
                    "file": None, "output_error": None}
            runs[run] = info
            plots[run] = []
            try:
                ds = to_dataset(result)
            except ValueError as exc:  # a solver/io inconsistency: report it, go on
                info["status"] = "error"
                info["output_error"] = f"output dataset: {exc}"
                continue
            try:
                gds = gauge_dataset(result)
            except ValueError as exc:  # keep the main output without its gauges
                gds = None
                info["output_error"] = f"gauge dataset (not written): {exc}"
            nc = out / "runs" / b.name / f"{run}.nc"
            nc.parent.mkdir(parents=True, exist_ok=True)
            write_netcdf(nc, ds, gds)
            results[run], gauges[run] = ds, gds
            info["file"] = nc.relative_to(out).as_posix()
        case_rows = signature_rows(b.name, b.case, results)
        case_rows += _case_rows(b, results, None)
        fine = _fine_results(engine, b, results) if resolution_check else {}
        if resolution_check:
            case_rows += resolution_rows(b.name, b.case, results, fine)
            case_rows += _sensitivity(engine, b, results)
        if time_step_check:
            case_rows += _time_step(engine, b, results, fine)
        comp, data_info = comparison_rows(b.name, b.case, results, gauges, data)
        case_rows += comp
        if phase_progress is not None and results:
            phase_progress(f"{b.name}/plots", 0, len(results))
        for done, (run, ds) in enumerate(results.items(), start=1):
            case_rows += conservation_rows(b.name, run, ds)
            case_rows += pore_pressure_rows(b.name, run, ds)
            measured = [c for r, c in data_info["curves"]
                        if r == run and getattr(c, "quantity", "") == "gauge_flow_height"]
            try:
                plots[run] = plot_run(ds, gauges[run], b.case,
                                      out / "plots" / b.name / run, measured)
            except (ValueError, OSError) as exc:  # a plot is not worth the campaign
                runs[run]["output_error"] = "; ".join(filter(None, (
                    runs[run]["output_error"], f"plots: {type(exc).__name__}: {exc}")))
            if phase_progress is not None:
                phase_progress(f"{b.name}/plots", done, len(results))
        for run, info in runs.items():
            if info["status"] != "completed" or info["output_error"]:
                case_rows.append({c: "" for c in COLUMNS} | {
                    "case": b.name, "run": run, "kind": "run", "metric": "run",
                    "status": "error" if info["status"] == "completed" else info["status"],
                    "passed": None, "value": None,
                    "detail": "; ".join(filter(None, (info["failure"],
                                                      info["output_error"])))})
        rows += case_rows
        entries.append({"name": b.name, "case": b.case, "scenes": b.scenes,
                        "cells_override": cells is not None, "runs": runs, "plots": plots,
                        "data": data_info})

    from graflow.sweep.store import source_fingerprint

    summary = engine.summary
    provenance = env | {
        "start": start, "end": utc_now(),
        "runs": {e["name"]: e["runs"] for e in entries},
        "store": {"path": STORE, "engine": engine.describe(),
                  "source_fingerprint": source_fingerprint(), "reused": summary.reused,
                  "ran": summary.ran, "retried": summary.retried, "lost": summary.lost},
    }
    write_json(out / "provenance.json", provenance)
    write_json(out / "metrics.json", {"columns": list(COLUMNS), "rows": rows})
    write_text(out / "metrics.csv", to_csv(rows))
    write_text(out / "report.md", report(entries, rows, out, data, provenance))
    return out


def _fine_scenes(b, runs) -> list[tuple[str, object]]:
    """``(run, scene)`` of the case at twice its cells, for the runs in ``runs``."""
    fine_case = b.case.model_copy(update={"cells": 2 * b.case.cells})
    return [(run, scene) for run, scene in fine_case.runs().items() if run in runs]


def _variant_scenes(b, runs) -> tuple[list[tuple[str, str, object]], dict[str, list[str]]]:
    """``([(label, run, scene)], unchanged)``: the case with each of its sensitivities()
    overrides, for the runs in ``runs``; ``unchanged[label]``: the runs the choice leaves
    unchanged (not run)."""
    variants, unchanged = [], {}
    base = b.case.runs()
    for label, update in getattr(b.case, "sensitivities", dict)().items():
        case = b.case.model_copy(update=update)
        unchanged[label] = []
        for run, scene in case.runs().items():
            if run not in runs:
                continue
            if scene == base.get(run):  # the choice cannot act on this run: not run
                unchanged[label].append(run)
                continue
            variants.append((label, run, scene))
    return variants, unchanged


def _halved_step_scenes(b, runs) -> list[tuple[str, object]]:
    """``(run, scene)`` of the runs in ``runs`` at half the Courant number they run with
    ('auto' resolved by path, graflow.binding.courant), on the same grid."""
    from graflow.binding import courant

    out = []
    for run, scene in b.scenes.items():
        if run in runs:
            numerics = scene.numerics.model_copy(update={"courant": 0.5 * courant(scene)})
            out.append((run, scene.model_copy(update={"numerics": numerics})))
    return out


def _completed(engine, b, scenes, suffix: str) -> dict:
    """The datasets of the check runs ``scenes`` ((run, scene) pairs) that completed."""
    from graflow.io import to_dataset

    out = {}
    for run, scene in scenes:
        result, _error = _run_one(engine, scene, f"{b.name}/{run}{suffix}")
        if result is not None and result.status == "completed":
            out[run] = to_dataset(result)
    return out


def _fine_results(engine, b, results: dict) -> dict:
    """The case at twice its cells (runs that completed only)."""
    return _completed(engine, b, _fine_scenes(b, results), "@2x")


def _time_step(engine, b, results: dict, fine: dict) -> list[dict]:
    """Rerun the case at half its Courant number (runs that completed only)."""
    from graflow.campaign.resolution import time_step_rows

    halved = _completed(engine, b, _halved_step_scenes(b, results), "@dt/2")
    return time_step_rows(b.name, b.case, results, halved, fine)


def _sensitivity(engine, b, results: dict) -> list[dict]:
    """Rerun the case with each of its sensitivities() overrides."""
    from graflow.campaign.resolution import sensitivity_rows

    scenes, unchanged = _variant_scenes(b, results)
    variants = {label: _completed(engine, b, [(run, scene) for other, run, scene in scenes
                                              if other == label], f"[{label}]")
                for label in unchanged}
    return sensitivity_rows(b.name, results, variants, unchanged) + _case_rows(
        b, results, variants)


def _case_rows(b, results: dict, variants: dict | None) -> list[dict]:
    """The case's own metric rows (ExperimentCase.metric_rows); a hook that raises is
    reported as one error row."""
    from graflow.campaign.metrics import row

    hook = getattr(b.case, "metric_rows", None)
    if hook is None:
        return []
    try:
        return [r | {"case": b.name} for r in hook(results, variants)]
    except Exception as exc:  # noqa: BLE001 - reported in the metrics, not fatal
        return [row(b.name, None, "comparison", "metric_rows", "error",
                    detail=f"metric_rows() raised {type(exc).__name__}: {exc}")]


def failed_runs(out_dir: str | Path) -> list[str]:
    """``case/run`` of every run of the campaign in ``out_dir`` that did not complete or
    whose output could not be written whole."""
    prov = json.loads((Path(out_dir) / "provenance.json").read_text(encoding="utf-8"))
    return [f"{case}/{run}" for case, runs in prov["runs"].items()
            for run, info in runs.items()
            if info["status"] != "completed" or info.get("output_error")]
