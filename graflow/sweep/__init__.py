"""Parameter sweeps: many scenes of one base, run on dask.distributed, gathered into one
labelled, resumable result.

``graflow.sweep(spec, output)`` (also ``graflow sweep SPEC``) expands a spec
(:mod:`graflow.sweep.spec`) into members, validates every member's scene before anything runs,
runs them through :class:`graflow.sweep.engine.Engine` (a local dask cluster by default,
a running scheduler with ``scheduler=``, this process with ``workers=0``), keeps each
member's result in a store next to the output (:mod:`graflow.sweep.store`; a rerun reuses
it), and returns the labelled dataset (:mod:`graflow.sweep.dataset`) it writes to
``output``. The package itself is callable: ``graflow.sweep(...)`` is :func:`sweep`.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

    from graflow.sweep.engine import EngineSummary
    from graflow.sweep.spec import SweepPlan, SweepSpec

__all__ = ["SweepOutcome", "default_store", "member_warnings", "plan_sweep", "run_sweep",
           "sweep"]

_LAZY = {
    "Engine": "graflow.sweep.engine", "SCHEDULER_ENV": "graflow.sweep.engine",
    "Store": "graflow.sweep.store", "member_key": "graflow.sweep.store",
    "SweepSpec": "graflow.sweep.spec", "SweepSpecError": "graflow.sweep.spec",
    "load_spec": "graflow.sweep.spec", "parse_spec": "graflow.sweep.spec",
    "sweep_json_schema": "graflow.sweep.spec", "gather": "graflow.sweep.dataset",
    "write_sweep": "graflow.sweep.dataset",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did: the datasets, the plan, the engine's summary, the files."""

    dataset: "xr.Dataset"
    gauges: "xr.Dataset | None"
    plan: "SweepPlan"
    summary: "EngineSummary"
    output: Path | None
    store: Path | None

    @property
    def statuses(self) -> dict[str, int]:
        """How many members completed, blew up, failed."""
        from graflow.sweep.variables import MEMBER_STATUSES

        values = self.dataset["member_status"].values.ravel().tolist()
        return {s: values.count(i) for i, s in enumerate(MEMBER_STATUSES)}


def default_store(output: str | Path) -> Path:
    """The store directory of an output file: ``OUT.nc`` -> ``OUT.store``."""
    out = Path(output)
    return out.with_name(f"{out.stem}.store")


def plan_sweep(spec: "SweepSpec | Mapping | str | Path") -> "SweepPlan":
    """Expand and validate ``spec`` (a spec, a mapping or a spec file); raises
    :class:`graflow.sweep.spec.SweepSpecError` naming every invalid member and field."""
    from graflow.sweep.spec import SweepSpec, expand, load_spec, parse_spec

    root = Path.cwd()
    if isinstance(spec, (str, Path)):
        root = Path(spec).resolve().parent
        spec = load_spec(spec)
    elif isinstance(spec, Mapping):
        spec = parse_spec(spec)
    elif not isinstance(spec, SweepSpec):
        raise TypeError(f"spec must be a SweepSpec, a mapping or a path, not "
                        f"{type(spec).__name__}")
    return expand(spec, root)


def _members_text(indices: list[int]) -> str:
    """``member 3`` or ``members 0-3, 7``: member indices as ranges."""
    spans: list[list[int]] = []
    for i in indices:
        if spans and i == spans[-1][1] + 1:
            spans[-1][1] = i
        else:
            spans.append([i, i])
    text = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in spans)
    return f"member{'s' if len(indices) > 1 else ''} {text}"


def member_warnings(plan: "SweepPlan") -> list[str]:
    """The warnings of the members' scenes (:meth:`graflow.schemas.Scene.input_warnings`:
    what ``graflow run`` would print for each), one line per distinct warning with the
    members it concerns (``members 0-3, 7: numerics.h_min = …``), in the order of their first
    member. :func:`run_sweep` records them in the dataset (``graflow_warnings``) and
    ``graflow sweep`` prints them."""
    where: dict[str, list[int]] = {}
    for m in plan.members:
        for text in m.scene.input_warnings():
            where.setdefault(text, []).append(m.index)
    return [f"{_members_text(indices)}: {text}" for text, indices in where.items()]


def _metric(plan, records) -> tuple[list[float] | None, str]:
    if plan.spec.metric is None:
        return None, "m"
    from graflow import comparison
    from graflow.io import gauge_dataset, to_dataset

    m = plan.spec.metric
    curve = comparison.load_curve(plan.metric_curve)
    values, units = [], "m"
    for record in records:
        if record.status != "completed" or record.result is None:
            values.append(float("nan"))
            continue
        ds = to_dataset(record.result)
        if m.kind == "gauge_error":
            score = comparison.gauge_error(gauge_dataset(record.result), curve, m.threshold)
        elif m.kind == "profile_error":
            score = comparison.profile_error(ds, curve)
        elif m.kind == "front_error":
            score = comparison.front_error(ds, curve, m.threshold)
        else:
            score = comparison.runout_error(ds, curve, m.threshold)
        units = score.get("units", units) or units
        value = score.get(m.statistic) if score.get("status") == "ok" else None
        values.append(float(value) if isinstance(value, (int, float)) else float("nan"))
    return values, units


def run_sweep(spec: "SweepSpec | Mapping | str | Path", output: str | Path | None = None,
              *, store: str | Path | None = None, workers: int | None = None,
              scheduler: str | None = None, retry_failed: bool = False,
              count: Callable[[str, int, int], None] | None = None,
              note: Callable[[str], None] | None = None,
              plan: "SweepPlan | None" = None) -> SweepOutcome:
    """Run the sweep ``spec`` and gather it (see :func:`sweep`); the full outcome."""
    from graflow.campaign.provenance import environment, utc_now
    from graflow.sweep.dataset import gather, write_sweep
    from graflow.sweep.engine import Engine
    from graflow.sweep.store import Store, source_fingerprint

    plan = plan if plan is not None else plan_sweep(spec)
    out = None if output is None else Path(output)
    if store is None and out is not None:
        store = default_store(out)
    start = utc_now()
    scenes = {str(m.index): m.scene for m in plan.members}
    with Engine(Store(store) if store is not None else None, workers=workers,
                scheduler=scheduler, retry_failed=retry_failed, count=count,
                note=note) as engine:
        records = engine.run(scenes, phase="members")
        summary, where = engine.summary, engine.describe()
    ordered = [records[str(m.index)] for m in plan.members]
    metrics, units = _metric(plan, ordered)
    provenance = environment() | {
        "start": start, "end": utc_now(), "engine": where,
        "store": None if store is None else str(store),
        "source_fingerprint": source_fingerprint(),
        "members": len(plan.members), "members_reused": summary.reused,
        "members_run": summary.ran, "members_retried": summary.retried,
        "members_lost": summary.lost}
    main, gauges = gather(plan, ordered, provenance, metrics, units)
    warnings = member_warnings(plan)
    if warnings:
        main.attrs["graflow_warnings"] = "; ".join(warnings)
    if out is not None:
        write_sweep(out, main, gauges)
    return SweepOutcome(main, gauges, plan, summary, out,
                        None if store is None else Path(store))


def sweep(spec: "SweepSpec | Mapping | str | Path", output: str | Path | None = None,
          **options: Any) -> "xr.Dataset":
    """Run the sweep ``spec`` (a :class:`~graflow.sweep.spec.SweepSpec`, a mapping or a
    spec file) and return its labelled dataset; with ``output`` also write it (CF NetCDF,
    the gauges as the group ``gauges``) and keep the members' results in
    ``default_store(output)`` so that a rerun does only what is missing.

    Options: ``store`` (the store directory), ``workers`` (0: in this process; default one
    dask worker per core), ``scheduler`` (a dask scheduler address; default the environment
    variable ``GRAFLOW_SCHEDULER``), ``retry_failed`` (rerun members recorded as failed or
    blown up), ``count`` and ``note`` (progress callbacks).
    """
    return run_sweep(spec, output, **options).dataset


class _CallableModule(types.ModuleType):
    """``graflow.sweep(...)`` calls :func:`sweep`."""

    def __call__(self, *args: Any, **kwargs: Any) -> "xr.Dataset":
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
