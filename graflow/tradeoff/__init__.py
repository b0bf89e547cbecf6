"""Work–precision studies: ``graflow tradeoff CASE`` (:func:`run_tradeoff`).

A study runs one scene (an experiment case's run or a scene file) over a grid of cells ×
Courant number × limiter θ × time integrator (:class:`TradeoffGrid`), measures each run's
wall time and its errors against a converged reference (a much finer run, written once to
``reference.nc`` and reused by later studies in the same directory when its configuration is
the same), and writes, atomically::

    out_dir/tradeoff.nc         one dimension per knob: wall time (min of k repeats) and its
                                spread, steps, status, every error
    out_dir/tradeoff.json       the same, one record per run, plus the summary
    out_dir/work_precision.png  error against wall time, the Pareto front marked
    out_dir/report.md           reference, recommendation, Pareto front
    out_dir/reference.nc        the reference run (graflow's NetCDF)
    out_dir/store/              every run with its timings (graflow.sweep.store): a rerun
                                after an interruption runs and times only what is missing

Everything is validated before the first file is written (:class:`TradeoffInputError`).
The timed runs run one after the other in this process (parallel runs would disturb each
other's timings); a setting read back from the store keeps the timings measured when it ran.

Each setting is timed ``repeat`` times (default :data:`DEFAULT_REPEAT`): its wall time is the
fastest, its spread the slowest minus the fastest, its noise the second fastest minus the
fastest (how well the fastest is known; one slow outlier of a shared machine does not make
it).  Two settings are ranked by speed only when their wall times differ by more than the
noise (:func:`graflow.tradeoff.pareto.timing_noise`: the larger noise of the two, at least
:data:`~graflow.tradeoff.pareto.NOISE_FLOOR` of the faster time); settings that meet the
target error within the noise of the cheapest are reported as tied, not ranked, and the most
accurate of them is recommended.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from graflow.tradeoff.errors import METRICS, errors
from graflow.binding import limiter_theta, needs_two_phase
from graflow.tradeoff.grid import KNOBS, TradeoffGrid, default_cells, variant
from graflow.tradeoff.pareto import NOISE_FLOOR, pareto_mask, recommend, timing_noise

__all__ = ["METRICS", "TradeoffGrid", "TradeoffInputError", "resolve_target", "run_tradeoff"]

Progress = Callable[[str, int, int], None]  # (label, done, total)
DEFAULT_REPEAT = 3  # timings of each setting; the fastest counts
RunProgress = Callable[[float, float, int], None]  # solver.run's (t, end time, steps)


class TradeoffInputError(ValueError):
    """A study that cannot start: unknown case or run, bad knob values, bad metric."""


def resolve_target(target: str, run: str | None = None):
    """``(label, scene)`` of an experiment case (``run``: which of its runs; default the
    first) or a scene file."""
    from graflow.schemas import SceneError, load_scene

    path = Path(target)
    if path.suffix.lower() in (".yaml", ".yml", ".toml", ".json") or path.is_file():
        if run is not None:
            raise TradeoffInputError(f"run: {run!r} given for the scene file {target!r}, "
                                     "which has one run")
        try:
            return path.stem, load_scene(path)
        except (SceneError, OSError) as exc:
            raise TradeoffInputError(str(exc)) from None
    from graflow.campaign import cases

    try:
        exp = cases.load_experiments()
        if target in exp.ALIASES:
            raise TradeoffInputError(
                f"CASE: {target!r} names several cases ({', '.join(exp.ALIASES[target])}); "
                "a study takes one")
        if target not in exp.REGISTRY:
            raise TradeoffInputError(f"CASE: {target!r} is neither a scene file nor an "
                                     f"experiment; known: {', '.join(sorted(exp.REGISTRY))}")
        built = cases.build_case(target, None, exp)
    except cases.CampaignInputError as exc:
        raise TradeoffInputError(str(exc)) from None
    runs = list(built.scenes)
    name = runs[0] if run is None else run
    if name not in built.scenes:
        raise TradeoffInputError(f"run: {name!r} is not a run of {target}; its runs: "
                                 f"{', '.join(runs)}")
    return f"{target}/{name}", built.scenes[name]


def _datasets(result):
    from graflow.io import to_datasets

    return to_datasets(result)


def _reference(scene, path: Path, engine, progress: Progress | None):
    """The reference run's datasets: read from ``path`` when it holds this exact scene
    (completed), else from the study's store or run by ``engine`` (untimed: in this
    process, or on its dask scheduler) and written there. Returns ``(datasets, how)``,
    ``how`` one of ``"file"``, ``"store"``, ``"ran"``."""
    from graflow.io import open_run, write_netcdf

    if path.is_file():
        main, gauges = open_run(path)
        if main.attrs.get("graflow_scene") == scene.to_json() and \
                main.attrs.get("graflow_status") == "completed":
            return (main, gauges), "file"
    if progress:
        progress("reference", 0, 1)
    record = engine.run({"reference": scene}, phase="reference runs")["reference"]
    if record.status != "completed" or record.result is None:
        raise RuntimeError(f"the reference run failed: {record.diagnostic}")
    main, gauges = _datasets(record.result)
    write_netcdf(path, main, gauges)
    return (main, gauges), "store" if record.reused else "ran"


def _timed(scene, key: str, repeat: int, solve) -> tuple[bytes, list[float]]:
    """Run ``scene`` ``repeat`` times in this process, one after the other; the record
    archive of the last run with every timing, and the timings [s]."""
    from graflow.campaign.provenance import utc_now
    from graflow.sweep.store import record_bytes

    timings, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = solve(scene)
        timings.append(time.perf_counter() - t0)
    if result.status == "completed":
        status, diagnostic = "completed", ""
    else:
        status = "blew_up"
        diagnostic = result.failure.message if result.failure is not None else "run failed"
    extra = {"timings": timings, "repeat": repeat, "timed_at": utc_now()}
    return record_bytes(key, status, diagnostic, min(timings), result, extra), timings


def _stored_timings(record, repeat: int) -> list[float] | None:
    """The timings of a stored setting when it was timed ``repeat`` times (else None:
    run and timed again)."""
    if record is None or record.result is None:
        return None
    timings = record.extra.get("timings")
    if not isinstance(timings, list) or len(timings) != repeat:
        return None
    return [float(t) for t in timings]


def _estimate_reference_error(grid, table, metric, ref_cells, ref_setting) -> float | None:
    """The reference's own error, extrapolated from the two finest grids of the setting
    nearest the reference's at their observed order (None when it cannot be)."""
    if len(grid.cells) < 2:
        return None
    pick = []
    for k in ("courant", "limiter_theta", "time_integrator", "flux"):
        values = list(getattr(grid, k))
        target = ref_setting[k]
        pick.append(values.index(target) if target in values else (
            int(np.argmin([abs(v - target) for v in values]))
            if k not in ("time_integrator", "flux") else len(values) - 1))
    e1, e2 = (table[metric][(i, *pick)] for i in (-2, -1))
    n1, n2 = grid.cells[-2], grid.cells[-1]
    if not (np.isfinite(e1) and np.isfinite(e2)) or e2 <= 0 or e1 <= e2:
        return None
    order = np.log(e1 / e2) / np.log(n2 / n1)
    return float(e2 * (n2 / ref_cells) ** order)


def timing_summary(wall_time: np.ndarray, spread: np.ndarray, noise: np.ndarray,
                   repeat: int) -> dict:
    """How well the timings resolve: repeats, noise floor, the spread and the noise
    relative to the wall time (median and largest over the settings; None when timed
    once)."""
    ok = np.isfinite(wall_time) & (wall_time > 0)
    out: dict = {"repeat": int(repeat), "noise_floor": NOISE_FLOOR}
    for name, values in (("spread", spread), ("noise", noise)):
        rel = values[ok] / wall_time[ok] if ok.any() and repeat > 1 else np.zeros(0)
        out[f"median_relative_{name}"] = float(np.median(rel)) if rel.size else None
        out[f"max_relative_{name}"] = float(np.max(rel)) if rel.size else None
    return out


def front_ties(wall_time: np.ndarray, noise: np.ndarray, front: np.ndarray) -> list[bool]:
    """For the Pareto-front points in order of wall time: whether each one's wall time is
    within the timing noise of the point before it (the two are not ranked by speed)."""
    w, s = np.ravel(wall_time), np.ravel(noise)
    order = [int(i) for i in np.flatnonzero(np.ravel(front)) if np.isfinite(w[i])]
    order.sort(key=lambda i: w[i])
    return [k > 0 and w[i] - w[order[k - 1]] <= timing_noise(w[i], s[i], w[order[k - 1]],
                                                              s[order[k - 1]])
            for k, i in enumerate(order)]


def run_tradeoff(target: str, out_dir: str | Path, grid: TradeoffGrid | None = None,
                 run: str | None = None, reference_cells: int | None = None,
                 reference_courant: float = 0.2, reference_integrator: str = "ssp_rk3",
                 metric: str = "profile_rms", target_error: float | None = None,
                 repeat: int = DEFAULT_REPEAT, progress: Progress | None = None,
                 reference_progress: RunProgress | None = None,
                 scheduler: str | None = None,
                 note: Callable[[str], None] | None = None) -> dict:
    """Run the study into ``out_dir`` and return its summary (also in tradeoff.json).

    Every setting's run and timings, and the reference run, are kept in ``out_dir/store``
    (:class:`graflow.sweep.store.Store`, keyed by the resolved scene, the graflow version
    and the source fingerprint) as soon as each finishes: a study rerun after an
    interruption reads them back, runs and times only the settings that are missing (or
    were timed a different number of times), and says so through ``note``. The timed runs
    are run one after the other in this process (runs on parallel workers would disturb
    each other's timings); the reference is untimed and runs through
    :class:`graflow.sweep.engine.Engine`: in this process, or on the dask scheduler
    ``scheduler``.

    ``progress(label, done, total)`` is told of the reference (``"reference"``), of each
    timed run (its setting, then ``"done"``) and of the plot and report (``"plots"``);
    ``reference_progress`` follows the reference run when it runs in this process (the
    timed runs go untracked)."""
    from graflow.campaign.files import write_json, write_text
    from graflow.campaign.provenance import environment
    from graflow.schemas import SceneError
    from graflow.solver import run as solve
    from graflow.sweep.engine import Engine
    from graflow.sweep.store import Store, member_key, record_from_bytes
    from graflow.tradeoff import output

    if metric not in METRICS:
        raise TradeoffInputError(f"metric: {metric!r} is not one of {', '.join(METRICS)}")
    if target_error is not None and not target_error > 0:
        raise TradeoffInputError(f"target_error: must be > 0 m (got {target_error})")
    if repeat < 1:
        raise TradeoffInputError(f"repeat: must be >= 1 (got {repeat})")
    label, base = resolve_target(target, run)
    grid = grid or TradeoffGrid(cells=default_cells(base.domain.cells))
    if "flux" not in grid.model_fields_set:  # the base scene's own face flux
        grid = grid.model_copy(update={"flux": (base.numerics.flux,)})
    if len(grid.flux) > 1 and needs_two_phase(base):
        raise TradeoffInputError("flux: the two-phase path has one face flux "
                                 "(central_upwind; numerics.flux sets the single-medium "
                                 f"paths' only): give one value (got {', '.join(grid.flux)})")
    ref_cells = reference_cells or 4 * max(grid.cells)
    if ref_cells <= max(grid.cells):
        raise TradeoffInputError(f"reference_cells: must exceed the finest grid "
                                 f"({max(grid.cells)} cells; got {ref_cells})")
    try:  # every scene is validated before anything is written
        ref_setting = {"cells": ref_cells, "courant": reference_courant,
                       "limiter_theta": limiter_theta(base),  # 'auto' resolved by path
                       "time_integrator": reference_integrator,
                       "flux": base.numerics.flux}
        ref_scene = variant(base, **ref_setting)
        scenes = [(idx, s, variant(base, **s)) for idx, s in grid.combinations()]
    except (SceneError, ValueError) as exc:
        raise TradeoffInputError(f"a grid setting gives an invalid scene: {exc}") from None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    say = note or (lambda text: None)
    store = Store(out / "store")
    ref_callback = None if reference_progress is None else (
        lambda _label, t, end, steps: reference_progress(t, end, steps))
    with Engine(store, workers=0, scheduler=scheduler, progress=ref_callback,
                note=say) as engine:
        reference, how = _reference(ref_scene, out / "reference.nc", engine, progress)
        where = engine.describe() if how == "ran" else None
    keys = [member_key(scene) for _idx, _s, scene in scenes]
    stored = {}
    for key in dict.fromkeys(keys):
        record = store.load(key)
        timings = _stored_timings(record, repeat)
        if timings is not None:
            stored[key] = (record, timings)
    missing = len(set(keys) - set(stored))
    if stored:
        say(f"resuming from {store.root}: {len(set(keys)) - missing} of {len(set(keys))} "
            f"timed settings already done (their runs and timings are reused); "
            f"running {missing}")
    if missing:  # numba compilation (or cache load) outside the timed runs
        solve(next(s for (_i, _s, s), k in zip(scenes, keys) if k not in stored))
    shape = grid.shape()
    table = {k: np.full(shape, np.nan)
             for k in ("wall_time", "wall_time_spread", "wall_time_noise", *METRICS)}
    table["steps"] = np.zeros(shape, np.int64)
    table["status"] = np.zeros(shape, np.int8)
    table["from_store"] = np.zeros(shape, np.int8)
    ran = 0
    for count, ((idx, setting, scene), key) in enumerate(zip(scenes, keys)):
        if progress:
            progress(" ".join(f"{k}={v}" for k, v in setting.items()), count, len(scenes))
        if key in stored:
            record, timings = stored[key]
            result = record.result
            table["from_store"][idx] = 1 if record.reused else 0
        else:
            data, timings = _timed(scene, key, repeat, solve)
            store.write(key, data)  # at once: an interrupted study keeps this setting
            record = record_from_bytes(data)
            result = record.result
            stored[key] = (record, timings)  # a repeated setting is timed once
            ran += 1
        table["wall_time"][idx], table["steps"][idx] = min(timings), result.steps
        table["wall_time_spread"][idx] = max(timings) - min(timings)
        fastest = sorted(timings)
        table["wall_time_noise"][idx] = fastest[1] - fastest[0] if repeat > 1 else 0.0
        if result.status == "completed":
            table["status"][idx] = 1
            for k, v in errors(_datasets(result), reference).items():
                table[k][idx] = v
    if progress:
        progress("done", len(scenes), len(scenes))
    err = table[metric]
    front = pareto_mask(table["wall_time"], err).reshape(shape).astype(np.int8)
    best_flat, ties = recommend(table["wall_time"], table["wall_time_noise"], err,
                                target_error) if target_error is not None else (None, [])

    def setting(flat: int) -> dict:
        idx = np.unravel_index(flat, shape)
        return {k: getattr(grid, k)[i] for k, i in zip(KNOBS, idx)} | {
            "error_m": float(err[idx]), "wall_time_s": float(table["wall_time"][idx]),
            "wall_time_spread_s": float(table["wall_time_spread"][idx]),
            "wall_time_noise_s": float(table["wall_time_noise"][idx]),
            "steps": int(table["steps"][idx])}

    recommendation = None
    if best_flat is not None:
        recommendation = setting(best_flat) | {
            "ranked_by_time": len(ties) == 1,
            "timing_ties": [setting(i) for i in ties if i != best_flat]}
    summary = {
        "target": label, "metric": metric, "target_error_m": target_error,
        "recommendation": recommendation,
        "best_error_m": float(np.nanmin(err)) if np.isfinite(err).any() else None,
        "reference": ref_setting | {"reused": how != "ran", "from": how, "ran": where,
                                    "estimated_error_m":
                                    _estimate_reference_error(grid, table, metric, ref_cells,
                                                              ref_setting)},
        "grid": grid.model_dump(mode="json"), "repeat": repeat,
        "store": {"path": str(store.root), "settings_run": ran,
                  "settings_reused": int(table["from_store"].sum()),
                  "settings": len(scenes)},
        "timing": timing_summary(table["wall_time"], table["wall_time_spread"],
                                 table["wall_time_noise"], repeat),
        "command": "graflow tradeoff " + " ".join(sys.argv[2:]) if len(sys.argv) > 2 and
        sys.argv[1] == "tradeoff" else f"graflow tradeoff {target}",
        "environment": environment(),
    }
    attrs = {"title": f"graflow work-precision study: {label}", "graflow_target": label,
             "graflow_metric": metric, "graflow_scene": base.to_json(),
             "graflow_reference_scene": ref_scene.to_json(),
             "graflow_summary": output.attrs_json({k: v for k, v in summary.items()
                                                   if k != "environment"})}
    ds = output.dataset(grid, table, front, attrs)
    from graflow.io import write_netcdf

    write_netcdf(out / "tradeoff.nc", ds)
    write_json(out / "tradeoff.json", summary | {"runs": output.to_json(ds)})
    if progress:
        progress("plots", 0, 1)
    output.plot(ds, metric, out / "work_precision.png", target_error, recommendation)
    write_text(out / "report.md", output.report(ds, metric, summary))
    if progress:
        progress("plots", 1, 1)
    return summary
