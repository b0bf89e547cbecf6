"""Calibration: fit named scene parameters to measured curves, with an uncertainty and a
score on runs not used for the fit.

A calibration spec (YAML, TOML or JSON) names a base (a scene file or a case), its runs
(the case's runs, or named variants of the base scene: dotted overrides), the parameters
with their bounds, and the measured curves each run is scored against::

    base: column.yaml
    runs: {low: {physics.gravity: 9.81}, high: {physics.gravity: 98.1}}
    parameters:
      grains.friction_angle: {low: 25, high: 40}
      mixture.dilatancy_k: {low: 1, high: 10}
    measurements:
      - {run: low, curve: front_low.csv, kind: front_error}
      - {run: high, curve: front_high.csv, kind: front_error}
    fit_runs: [low]
    test_runs: [high]

The objective is the RMS misfit over every measured point of the fit runs (each metric's
RMS weighted by its number of points). :func:`calibrate` samples the bounds with a Latin
hypercube (a sweep through :class:`graflow.sweep.engine.Engine`, in parallel and resumable
through the store), refines the best sample with ``scipy.optimize.minimize`` (bounded), then
samples a box around the optimum to map the confidence region of nonlinear least squares:
the parameters whose sum of squares is at most ``S_min (1 + p/(n - p) F(p, n - p; c))``
(``n`` points, ``p`` parameters, confidence ``c``). Each parameter's uncertainty is that
region's extent along it: over the evaluated points inside it, widened to the extent of the
region of a quadratic model of the sum of squares fitted to the evaluations nearest the
optimum (where that model has a minimum). The best
parameters are then scored on the test runs.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, StrictInt

from graflow.sweep.spec import (CaseBase, SweepSpecError, _base_mapping, _describe, _Model,
                                _set_path, load_mapping)

__all__ = ["CalibrationSpec", "Parameter", "calibrate", "calibration_json_schema",
           "load_calibration"]


class Parameter(_Model):
    low: float = Field(description="lower bound")
    high: float = Field(description="upper bound")
    scale: Literal["linear", "log"] = Field("linear", description="sampling scale")
    runs: list[str] | None = Field(None, description="the runs it acts on (default: every "
                                                     "run; e.g. not a pure-fluid run for a "
                                                     "grain parameter)")


class MeasurementSpec(_Model):
    run: str = Field(description="the run the curve belongs to")
    curve: str | None = Field(None, description="CSV of the measured curve (with its "
                                                "provenance sidecar), relative to the spec "
                                                "(not for case_fronts)")
    kind: Literal["front_error", "gauge_error", "profile_error", "runout_error",
                  "case_fronts"] = Field(
        description="graflow.comparison metric, or case_fronts: the case's own front scores "
                    "of the run against its measured record (CASE.scores)")
    threshold: float = Field(1e-3, gt=0, description="flow height of a front, in m")
    phases: list[Literal["fluid", "grain"]] = Field(
        ["fluid", "grain"], description="case_fronts: the fronts scored (a phase the run "
                                        "has no front of is left out)")


class DesignSpec(_Model):
    samples: StrictInt = Field(16, ge=2, le=10_000, description="Latin hypercube samples")
    seed: StrictInt = Field(0, ge=0, description="seed of the designs")
    refine_samples: StrictInt = Field(24, ge=0, le=10_000,
                                      description="samples of the box around the optimum")
    refine_width: float = Field(0.2, gt=0, le=1, description="half-width of that box, as a "
                                                             "fraction of each range")


class OptimizerSpec(_Model):
    method: Literal["Nelder-Mead", "Powell", "L-BFGS-B"] = Field(
        "Nelder-Mead", description="scipy.optimize.minimize method")
    max_evaluations: StrictInt = Field(60, ge=1, le=100_000, description="objective calls")


class CalibrationSpec(_Model):
    title: str = Field("graflow calibration", max_length=500)
    base: str | None = Field(None, description="base scene file, relative to the spec")
    case: CaseBase | None = Field(None, description="or an experiment case (its runs)")
    runs: dict[str, dict[str, Any]] | None = Field(
        None, description="named variants of the base scene: dotted path -> value "
                          "(default: the case's runs, or the base alone as 'base')")
    parameters: dict[str, Parameter] = Field(min_length=1, max_length=20,
                                             description="dotted scene path -> bounds")
    measurements: list[MeasurementSpec] = Field(min_length=1)
    fit_runs: list[str] | None = Field(None, description="runs fitted (default: all with "
                                                          "measurements but the test runs)")
    test_runs: list[str] = Field(default_factory=list, description="runs scored, not fitted")
    design: DesignSpec = Field(default_factory=DesignSpec)
    optimizer: OptimizerSpec = Field(default_factory=OptimizerSpec)
    confidence: float = Field(0.95, gt=0, lt=1, description="confidence of the region")


def calibration_json_schema() -> dict:
    return CalibrationSpec.model_json_schema()


def load_calibration(path: str | Path) -> CalibrationSpec:
    from pydantic import ValidationError

    data = load_mapping(path, what="calibration spec")
    if not isinstance(data, dict):
        raise SweepSpecError([f"{path}: a calibration spec must be a mapping"])
    try:
        return CalibrationSpec.model_validate(data)
    except ValidationError as exc:
        raise SweepSpecError(_describe(exc, f"{path}: ")) from None


class _Problem:
    """Scenes of every run for given parameter values, and the misfit of their results."""

    def __init__(self, spec: CalibrationSpec, root: Path):
        from graflow.comparison import CurveError, load_curve
        from graflow.schemas.loading import SceneError

        self.spec, self.paths = spec, list(spec.parameters)
        self.low = np.array([p.low for p in spec.parameters.values()], float)
        self.high = np.array([p.high for p in spec.parameters.values()], float)
        self.log = np.array([p.scale == "log" for p in spec.parameters.values()])
        problems = [f"parameters.{k}: low must be < high (got {p.low}, {p.high})"
                    for k, p in spec.parameters.items() if not p.low < p.high]
        problems += [f"parameters.{k}: a log scale needs low > 0"
                     for k, p in spec.parameters.items() if p.scale == "log" and p.low <= 0]
        if problems:
            raise SweepSpecError(problems)
        self.case = None  # the case instance, for case_fronts
        self.runs = self._run_maps(spec, root)
        problems = [f"parameters.{k}.runs: {', '.join(sorted(set(p.runs) - set(self.runs)))} "
                    f"not among the runs ({', '.join(self.runs)})"
                    for k, p in spec.parameters.items() if p.runs and set(p.runs) - set(self.runs)]
        problems += ["measurements: case_fronts needs a case (base is a scene file)"
                     for m in spec.measurements if m.kind == "case_fronts" and self.case is None]
        problems += [f"measurements: {m.kind} of run {m.run} needs a curve"
                     for m in spec.measurements if m.kind != "case_fronts" and not m.curve]
        if problems:
            raise SweepSpecError(problems)
        measured = [m.run for m in spec.measurements]
        unknown = sorted({r for r in measured + spec.test_runs + (spec.fit_runs or [])
                          if r not in self.runs})
        if unknown:
            raise SweepSpecError([f"runs: {', '.join(unknown)} not among the runs ("
                                  + ", ".join(self.runs) + ")"])
        self.fit = spec.fit_runs or [r for r in dict.fromkeys(measured)
                                     if r not in spec.test_runs]
        if not self.fit or not set(self.fit) & set(measured):
            raise SweepSpecError(["fit_runs: no fitted run has measurements"])
        self.curves = []
        for m in spec.measurements:
            if m.kind == "case_fronts":
                self.curves.append((m, None))
                continue
            path = Path(m.curve) if Path(m.curve).is_absolute() else root / m.curve
            try:
                self.curves.append((m, load_curve(path)))
            except (CurveError, OSError) as exc:
                raise SweepSpecError([f"measurements: {exc}"]) from None
        for corner in (self.low, self.high):  # the bounds give valid scenes
            for run in self.runs:
                try:
                    self.scene(run, corner)
                except SceneError as exc:
                    raise SweepSpecError([f"parameters at {dict(zip(self.paths, corner))}, "
                                          f"run {run}: {line}" for line in exc.errors]) from None

    def _run_maps(self, spec: CalibrationSpec, root: Path) -> dict[str, dict]:
        from graflow.sweep.spec import SweepSpec

        if spec.case is not None:
            from graflow.campaign.cases import build_case

            built = build_case(spec.case.name, spec.case.cells)
            self.case = built.case
            if spec.runs is None:
                return {run: scene.model_dump(mode="json")
                        for run, scene in built.scenes.items()}
        shim = SweepSpec(base=spec.base, case=spec.case, axes={"title": ["x"]})
        base, _label = _base_mapping(shim, root)
        out = {}
        for run, overrides in (spec.runs or {"base": {}}).items():
            data = copy.deepcopy(base)
            for path, value in overrides.items():
                try:
                    _set_path(data, path, value)
                except KeyError as exc:
                    raise SweepSpecError([f"runs.{run}: {exc.args[0]}"]) from None
            out[run] = data
        return out

    def scene(self, run: str, theta: np.ndarray):
        from graflow.schemas.loading import parse_scene

        data = copy.deepcopy(self.runs[run])
        for path, value in zip(self.paths, theta):
            if self.acts_on(path, run):
                _set_path(data, path, float(value))
        return parse_scene(data)

    def acts_on(self, path: str, run: str) -> bool:
        runs = self.spec.parameters[path].runs
        return runs is None or run in runs

    def default(self, path: str) -> float | None:
        """The value of ``path`` in the runs' own scenes (the unfitted default; None when
        the runs it acts on disagree or lack it)."""
        from graflow.schemas.loading import parse_scene

        values = set()
        for run in self.runs:
            if not self.acts_on(path, run):
                continue
            node: Any = json.loads(parse_scene(self.runs[run]).to_json())
            for part in path.split("."):
                if isinstance(node, list) and part.lstrip("-").isdigit():
                    node = node[int(part)] if -len(node) <= int(part) < len(node) else None
                elif isinstance(node, dict):
                    node = node.get(part)
                else:
                    node = None
            values.add(node)
        return float(values.pop()) if len(values) == 1 and isinstance(
            next(iter(values)), (int, float)) else None

    def to_unit(self, theta):
        t = np.where(self.log, np.log(np.maximum(theta, 1e-300)), theta)
        lo = np.where(self.log, np.log(np.maximum(self.low, 1e-300)), self.low)
        hi = np.where(self.log, np.log(np.maximum(self.high, 1e-300)), self.high)
        return (t - lo) / (hi - lo)

    def from_unit(self, u):
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        lo = np.where(self.log, np.log(np.maximum(self.low, 1e-300)), self.low)
        hi = np.where(self.log, np.log(np.maximum(self.high, 1e-300)), self.high)
        t = lo + u * (hi - lo)
        return np.where(self.log, np.exp(t), t)

    def misfit(self, records: dict, runs, detail: list | None = None) -> tuple[float, int]:
        """``(sum of squares, points)`` of the runs' results against their curves
        (``inf`` where a run did not complete or a metric could not be computed);
        ``detail`` gets one ``{run, kind, phase, rms, points}`` per score."""
        from graflow import comparison
        from graflow.io import gauge_dataset, to_dataset

        total, points = 0.0, 0
        for m, curve in self.curves:
            if m.run not in runs:
                continue
            record = records[m.run]
            if record.status != "completed" or record.result is None:
                return math.inf, 0
            ds = to_dataset(record.result)
            if m.kind == "case_fronts":
                sse, n = self._case_fronts(m, ds, detail)
                if not math.isfinite(sse):
                    return math.inf, 0
                total, points = total + sse, points + n
                continue
            if m.kind == "gauge_error":
                score = comparison.gauge_error(gauge_dataset(record.result), curve,
                                               m.threshold)
            elif m.kind == "front_error":
                score = comparison.front_error(ds, curve, m.threshold)
            elif m.kind == "profile_error":
                score = comparison.profile_error(ds, curve)
            else:
                score = comparison.runout_error(ds, curve, m.threshold)
            if score.get("status") != "ok":
                return math.inf, 0
            n = int(score.get("n_points", 1))
            rms = float(score.get("rms", score.get("max_abs", math.nan)))
            if not math.isfinite(rms):
                return math.inf, 0
            total, points = total + n * rms ** 2, points + n
            if detail is not None:
                detail.append({"run": m.run, "kind": m.kind, "phase": None, "rms": rms,
                               "points": n})
        return total, points

    def _case_fronts(self, m: MeasurementSpec, ds, detail) -> tuple[float, int]:
        """The case's front scores of run ``m.run``: the squared errors of every scored
        frame of each phase (camera mean), a frame where the measured front is seen but
        the model's has vanished counting with the front's whole travel as its error."""
        scores = self.case.scores(m.run, ds)
        if scores is None:
            return math.inf, 0
        total, points = 0.0, 0
        for phase in m.phases:
            score = scores.get(phase)
            if score is None:  # no such front in this run (a pure-fluid run's grains)
                continue
            if score.get("status") != "ok" or not math.isfinite(score["rms"]):
                return math.inf, 0
            n, vanished = int(score["n_scored"]), int(score.get("n_vanished", 0))
            sse = n * score["rms"] ** 2 + vanished * float(score["travel"]) ** 2
            total, points = total + sse, points + n + vanished
            if detail is not None:
                detail.append({"run": m.run, "kind": m.kind, "phase": phase,
                               "rms": math.sqrt(sse / (n + vanished)) if n + vanished else None,
                               "points": n + vanished, "vanished": vanished,
                               "rms_rel": score.get("rms_rel")})
        return (total, points) if points else (math.inf, 0)


def calibrate(spec: CalibrationSpec | str | Path, out_dir: str | Path, *,
              workers: int | None = None, scheduler: str | None = None,
              fit_runs: list[str] | None = None, test_runs: list[str] | None = None,
              note=None, count=None) -> dict:
    """Run the calibration ``spec`` into ``out_dir`` (calibration.json, report.md, one
    objective plot per parameter, the store); returns the summary written to JSON."""
    from scipy import optimize, stats

    from graflow.campaign.files import write_json, write_text
    from graflow.campaign.provenance import environment, utc_now
    from graflow.sweep.engine import Engine
    from graflow.sweep.store import Store

    root = Path.cwd()
    if isinstance(spec, (str, Path)):
        root = Path(spec).resolve().parent
        spec = load_calibration(spec)
    update = {k: v for k, v in (("fit_runs", fit_runs), ("test_runs", test_runs)) if v}
    spec = spec.model_copy(update=update)
    problem = _Problem(spec, root)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    start = utc_now()
    evaluations: list[dict] = []
    p = len(problem.paths)

    def evaluate_many(points: list[np.ndarray], phase: str) -> list[float]:
        scenes = {f"{i}/{run}": problem.scene(run, theta)
                  for i, theta in enumerate(points) for run in problem.fit}
        records = engine.run(scenes, phase=phase)
        values = []
        for i, theta in enumerate(points):
            sse, n = problem.misfit({run: records[f"{i}/{run}"] for run in problem.fit},
                                    problem.fit)
            evaluations.append({"phase": phase, "parameters": theta.tolist(), "sse": sse,
                                "points": n})
            values.append(sse)
        return values

    with Engine(Store(out / "store"), workers=workers, scheduler=scheduler, note=note,
                count=count) as engine:
        rng = np.random.default_rng(spec.design.seed)
        n = spec.design.samples
        unit = np.stack([(rng.permutation(n) + rng.random(n)) / n for _ in range(p)], 1)
        design = [problem.from_unit(u) for u in unit]
        values = evaluate_many(design, "design")
        best = design[int(np.argmin(values))]

        def objective(u):
            return min(evaluate_many([problem.from_unit(u)], "optimizer")[0], 1e300)

        result = optimize.minimize(
            objective, problem.to_unit(best), method=spec.optimizer.method,
            bounds=[(0.0, 1.0)] * p,
            options={"maxfev" if spec.optimizer.method != "L-BFGS-B" else "maxfun":
                     spec.optimizer.max_evaluations})
        finite = [e for e in evaluations if math.isfinite(e["sse"])]
        if not finite:
            raise RuntimeError("no parameter values gave a complete, scored fit run")
        best_eval = min(finite, key=lambda e: e["sse"])
        theta = np.array(best_eval["parameters"])
        if spec.design.refine_samples:
            m = spec.design.refine_samples
            rng = np.random.default_rng(spec.design.seed + 1)
            centre = problem.to_unit(theta)
            box = np.stack([(rng.permutation(m) + rng.random(m)) / m for _ in range(p)], 1)
            local = centre + (2 * box - 1) * spec.design.refine_width
            evaluate_many([problem.from_unit(u) for u in np.clip(local, 0, 1)], "refine")
        finite = [e for e in evaluations if math.isfinite(e["sse"])]
        best_eval = min(finite, key=lambda e: e["sse"])
        theta = np.array(best_eval["parameters"])
        s_min, points = best_eval["sse"], best_eval["points"]
        dof = max(points - p, 1)
        limit = s_min * (1 + p / dof * float(stats.f.ppf(spec.confidence, p, dof)))
        inside = np.array([e["parameters"] for e in finite if e["sse"] <= limit])
        lo, hi = inside.min(axis=0), inside.max(axis=0)
        quad = _quadratic_region(problem, finite, theta, limit)
        if quad is not None:  # the region of the quadratic model of S, where it has one
            lo, hi = np.minimum(lo, quad[0]), np.maximum(hi, quad[1])
        edge = [bool(np.isclose(lo[k], problem.low[k]) or np.isclose(hi[k], problem.high[k]))
                for k in range(p)]

        def score(runs: list[str], values: np.ndarray | None, phase: str) -> dict:
            """The runs scored with the fitted values (None: the runs' own scenes, the
            unfitted defaults)."""
            from graflow.schemas.loading import parse_scene

            scenes = {run: (problem.scene(run, values) if values is not None
                            else parse_scene(problem.runs[run])) for run in runs}
            records = engine.run(scenes, phase=phase)
            detail: list[dict] = []
            sse, n = problem.misfit(records, runs, detail)
            return {"runs": runs, "rms": math.sqrt(sse / n) if n and math.isfinite(sse)
                    else None, "points": n, "scores": detail}

        fit_scores = score(problem.fit, theta, "fit runs")
        test = score(spec.test_runs, theta, "test runs") if spec.test_runs else {}
        defaults = {"values": {path: problem.default(path) for path in problem.paths},
                    "fit": score(problem.fit, None, "default runs")}
        if spec.test_runs:
            defaults["test"] = score(spec.test_runs, None, "default runs")
        summary_engine = engine.summary

    fitted = {path: {"value": float(theta[k]), "low": float(lo[k]), "high": float(hi[k]),
                     "uncertainty": float(max(theta[k] - lo[k], hi[k] - theta[k])),
                     "region_reaches_a_bound": edge[k],
                     "bounds": [float(problem.low[k]), float(problem.high[k])]}
              for k, path in enumerate(problem.paths)}
    summary = {
        "title": spec.title, "spec": json.loads(spec.model_dump_json()),
        "fit_runs": problem.fit, "objective": "RMS misfit over the fit runs' measured points",
        "fit": {"rms": math.sqrt(s_min / points), "points": points, "sse": s_min,
                "confidence": spec.confidence, "sse_limit": limit,
                "scores": fit_scores["scores"]},
        "parameters": fitted, "test": test, "defaults": defaults,
        "optimizer": {"method": spec.optimizer.method, "success": bool(result.success),
                      "message": str(result.message), "evaluations": int(result.nfev)},
        "evaluations": evaluations,
        "provenance": environment() | {"start": start, "end": utc_now(),
                                       "members_run": summary_engine.ran,
                                       "members_reused": summary_engine.reused},
    }
    write_json(out / "calibration.json", summary)
    plots = _plots(problem, evaluations, fitted, limit, out)
    write_text(out / "report.md", _report(summary, plots))
    return summary


def _quadratic_region(problem, finite: list[dict], theta: np.ndarray, limit: float):
    """``(low, high)``: the extent along each parameter of ``S <= limit`` for a quadratic
    model of the sum of squares S fitted (in the unit cube) to the evaluations nearest the
    best; None where too few points or the model has no minimum."""
    p = len(theta)
    need = (p + 1) * (p + 2) // 2
    u0 = problem.to_unit(theta)
    near = sorted(finite, key=lambda e: e["sse"])[: max(3 * need, 12)]
    if len(near) < need + 2:
        return None
    du = np.array([problem.to_unit(np.array(e["parameters"])) for e in near]) - u0
    y = np.array([e["sse"] for e in near])
    pairs = [(i, j) for i in range(p) for j in range(i, p)]
    columns = [np.ones(len(du))] + [du[:, i] for i in range(p)] + [
        du[:, i] * du[:, j] * (0.5 if i == j else 1.0) for i, j in pairs]
    coef, *_ = np.linalg.lstsq(np.stack(columns, 1), y, rcond=None)
    c, g = coef[0], coef[1:1 + p]
    h = np.zeros((p, p))
    for (i, j), value in zip(pairs, coef[1 + p:]):
        h[i, j] = h[j, i] = value
    try:
        if np.any(np.linalg.eigvalsh(h) <= 0):
            return None
        inv = np.linalg.inv(h)
    except np.linalg.LinAlgError:
        return None
    centre = -inv @ g
    s_star = c + 0.5 * g @ centre
    room = limit - s_star
    if not room > 0:
        return None
    half = np.sqrt(2 * room * np.diag(inv))
    lo = problem.from_unit(u0 + centre - half)
    hi = problem.from_unit(u0 + centre + half)
    return np.minimum(lo, hi), np.maximum(lo, hi)


def _plots(problem, evaluations, fitted, limit, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    finite = [e for e in evaluations if math.isfinite(e["sse"]) and e["points"]]
    names = []
    for k, path in enumerate(problem.paths):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        x = [e["parameters"][k] for e in finite]
        y = [math.sqrt(e["sse"] / e["points"]) for e in finite]
        ax.scatter(x, y, s=10, c="0.4", label="evaluations")
        f = fitted[path]
        ax.axvspan(f["low"], f["high"], color="C0", alpha=0.2, label="confidence region")
        ax.axvline(f["value"], color="C3", label="best")
        ax.set_xlabel(path)
        ax.set_ylabel("RMS misfit")
        ax.set_xscale("log" if problem.log[k] else "linear")
        ax.legend(fontsize=7)
        fig.tight_layout()
        name = f"objective_{k}_{path.replace('.', '_')}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        names.append(name)
    return names


def _report(summary: dict, plots: list[str]) -> str:
    fit = summary["fit"]
    lines = [f"# {summary['title']}", "",
             f"Fitted on {', '.join(summary['fit_runs'])}: RMS misfit {fit['rms']:.4g} over "
             f"{fit['points']} measured points; {100 * fit['confidence']:.0f} % confidence "
             "region of nonlinear least squares over the evaluated parameters.", "",
             "| parameter | best | region | bounds |", "|---|---|---|---|"]
    for path, f in summary["parameters"].items():
        edge = " (reaches a bound)" if f["region_reaches_a_bound"] else ""
        lines.append(f"| {path} | {f['value']:.5g} ± {f['uncertainty']:.2g} | "
                     f"[{f['low']:.5g}, {f['high']:.5g}]{edge} | "
                     f"[{f['bounds'][0]:g}, {f['bounds'][1]:g}] |")
    test = summary["test"]
    lines += [""]
    if test:
        lines.append(f"Held-out runs {', '.join(test['runs'])} (not fitted): RMS misfit "
                     + (f"{test['rms']:.4g} over {test['points']} points"
                        if test["rms"] is not None else "not computable"))
    else:
        lines.append("No held-out runs (test_runs): the fit is not scored on unseen data.")
    defaults = summary.get("defaults")
    if defaults:
        values = ", ".join(f"{p} = {'—' if v is None else format(v, '.5g')}"
                           for p, v in defaults["values"].items())
        rms = lambda d: "—" if not d or d.get("rms") is None else f"{d['rms']:.4g}"
        lines += ["", f"Unfitted defaults (the runs' own scenes: {values}): RMS misfit "
                  f"{rms(defaults['fit'])} on the fit runs"
                  + (f", {rms(defaults.get('test'))} on the held-out runs" if test else "")
                  + "."]
    rows = [("fitted", "fit", r) for r in summary["fit"].get("scores", [])]
    rows += [("fitted", "held out", r) for r in (test or {}).get("scores", [])]
    if defaults:
        rows += [("default", "fit", r) for r in defaults["fit"].get("scores", [])]
        rows += [("default", "held out", r) for r in (defaults.get("test") or {}).get(
            "scores", [])]
    if rows:
        lines += ["", "| values | run | role | score | phase | RMS | points |",
                  "|---|---|---|---|---|---:|---:|"]
        lines += [f"| {v} | {r['run']} | {role} | {r['kind']} | {r.get('phase') or '—'} | "
                  f"{'—' if r['rms'] is None else format(r['rms'], '.4g')} | {r['points']} |"
                  for v, role, r in rows]
    opt = summary["optimizer"]
    lines += ["", f"Optimiser {opt['method']}: {opt['message']} ({opt['evaluations']} "
              f"evaluations); {len(summary['evaluations'])} evaluations in all.", ""]
    lines += [f"![objective along {p}]({p})" for p in plots]
    return "\n".join(lines) + "\n"
