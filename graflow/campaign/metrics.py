"""The campaign's metrics: signatures, comparison scores, missing data, phase conservation.

Every metric is one row (a dict with :data:`COLUMNS`): ``kind`` is ``signature``,
``comparison``, ``conservation`` or ``data``; ``status`` is ``passed``, ``failed``,
``undecided`` (a signature that cannot be decided), ``missing`` (measured data absent or
unusable, or a score that cannot be computed: never a pass), ``unavailable`` (no comparison
module), ``error`` (the metric raised), ``ok`` (a comparison score or a conservation figure
computed) or ``n/a`` (conservation of a phase the run does not hold).
"""

from __future__ import annotations

import csv
import importlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

COLUMNS = ("case", "run", "kind", "metric", "status", "passed", "value", "units", "detail",
           "description")
UNAVAILABLE = "comparison module unavailable"


def row(case: str, run: str | None, kind: str, metric: str, status: str, *,
        passed: bool | None = None, value: float | None = None, units: str = "",
        detail: str = "", description: str = "") -> dict:
    return {"case": case, "run": run, "kind": kind, "metric": metric, "status": status,
            "passed": passed, "value": value, "units": units, "detail": detail,
            "description": description}


# --- signatures ----------------------------------------------------------------------------

def signature_status(passed: bool | None) -> str:
    return {True: "passed", False: "failed"}.get(passed, "undecided")


def signature_rows(case_name: str, case, results: dict[str, xr.Dataset]) -> list[dict]:
    try:
        signatures = list(case.signatures(results))
    except Exception as exc:  # noqa: BLE001 - a broken signature is reported, not fatal
        return [row(case_name, None, "signature", "signatures", "error",
                    detail=f"signatures() raised {type(exc).__name__}: {exc}")]
    rows = []
    for sig in signatures:
        passed = None if sig.passed is None else bool(sig.passed)
        rows.append(row(case_name, None, "signature", sig.name, signature_status(passed),
                        passed=passed, detail=str(sig.detail),
                        description=str(getattr(sig, "description", ""))))
    return rows


# --- measured data and comparison ----------------------------------------------------------

def comparison_module():
    """``graflow.comparison`` or None when it is not there."""
    try:
        return importlib.import_module("graflow.comparison")
    except ModuleNotFoundError as exc:
        if exc.name in ("graflow.comparison",):
            return None
        raise


def measured_files(case, data_dir: Path, case_name: str) -> dict[str, Path | None]:
    """Each measurement's file → its path in ``data_dir/<case>/`` (None when absent)."""
    folder = Path(data_dir) / (getattr(case, "data_folder", None) or case_name)
    out: dict[str, Path | None] = {}
    for m in getattr(case, "measurements", ()):
        path = folder / m.file
        out[m.file] = path if path.is_file() else None
    return out


def run_of(curve, runs_of: dict[str, str]) -> str | None:
    """The run a curve belongs to: the case's measurement naming its file (or stem), else
    the curve sidecar's ``run``."""
    path = Path(getattr(curve, "path", ""))
    for key in (path.name, path.stem):
        if key in runs_of:
            return runs_of[key]
    return getattr(curve, "run", None)


_SUMMARY = ("rms", "max_abs", "bias", "error", "model", "measured", "n_points",
            "overlap_fraction", "uncertainty")


def score_row(case_name: str, score: dict) -> dict:
    """A metrics row from one :func:`graflow.comparison.score_case` row (kept whole under
    ``score``): value = its RMS (else its error), detail = its numbers or its reason."""
    curve = score.get("curve") or Path(str(score.get("file", ""))).stem
    status = str(score.get("status", "ok"))
    value = score.get("rms", score.get("error"))
    if status == "ok":
        parts = [f"{k} = {score[k]:.4g}" for k in _SUMMARY
                 if isinstance(score.get(k), (int, float)) and score.get(k) is not None]
        arrival = score.get("arrival")
        if isinstance(arrival, dict):
            parts.append("arrival " + (f"error = {arrival['error']:.4g} s"
                                       if arrival.get("status") == "ok"
                                       else str(arrival.get("reason", "missing"))))
        detail = ", ".join(parts)
    else:
        detail = str(score.get("reason", status))
    source = ", ".join(str(score[k]) for k in ("source", "figure") if score.get(k))
    r = row(case_name, score.get("run"), "comparison",
            f"{score.get('metric', 'score')}:{curve}", status,
            value=value if isinstance(value, (int, float)) and status == "ok" else None,
            units=str(score.get("units") or ""), detail=detail,
            description=f"{score.get('quantity', '')} curve {curve}"
                        + (f" ({source})" if source else ""))
    r["score"] = score
    return r


def comparison_rows(case_name: str, case, results: dict, gauges: dict, data_dir: Path
                    ) -> tuple[list[dict], dict]:
    """Rows for the measured data of a case, and what the report and the plots need:
    ``{"present": [...], "missing": [...], "unused": [...], "note": str,
    "curves": [(run, curve), ...]}``."""
    folder = Path(data_dir) / (getattr(case, "data_folder", None) or case_name)
    files = measured_files(case, data_dir, case_name)
    measurements = {m.file: m for m in getattr(case, "measurements", ())}
    runs_of = {f: m.run for f, m in measurements.items()}
    info = {"present": [], "missing": sorted(f for f, p in files.items() if p is None),
            "unused": [], "note": "", "curves": []}
    rows = [row(case_name, runs_of[f], "comparison", f"{measurements[f].kind}:{f}",
                "missing", detail=f"measured data {f} not found in {folder}/",
                description=measurements[f].description)
            for f in info["missing"]]
    module = comparison_module()
    if module is None:
        present = sorted({f for f, p in files.items() if p is not None}
                         | ({p.name for p in folder.glob("*.csv")} if folder.is_dir()
                            else set()))
        info["present"] = present
        for f in present:
            rows.append(row(case_name, runs_of.get(f), "comparison",
                            f"{measurements[f].kind if f in measurements else 'curve'}:{f}",
                            "unavailable", detail=UNAVAILABLE))
        info["note"] = UNAVAILABLE if present else "no measured data"
    else:
        try:
            curves, unused = module.find_curves(Path(data_dir), case_name)
            info["present"] = sorted({Path(c.path).name for c in curves}
                                     | {Path(u).name for u in unused})
            info["unused"] = sorted(Path(u).name for u in unused)
            info["curves"] = [(run_of(c, runs_of), c) for c in curves]
            if curves:
                rows += [score_row(case_name, dict(r))
                         for r in module.score_case(results, gauges, curves, runs_of)]
        except Exception as exc:  # noqa: BLE001 - reported in the metrics, not fatal
            rows.append(row(case_name, None, "comparison", "comparison", "error",
                            detail=f"comparison raised {type(exc).__name__}: {exc}"))
            info["note"] = f"comparison error: {exc}"
            info["present"] = info["present"] or sorted(
                f for f, p in files.items() if p is not None)
        for u in info["unused"]:
            rows.append(row(case_name, runs_of.get(u), "comparison", f"curve:{u}", "missing",
                            detail=f"{folder / u} has no provenance sidecar "
                                   f"({Path(u).stem}.meta.json): not used"))
    if not info["present"]:
        rows.append(row(case_name, None, "data", "measured_data", "missing",
                        detail=f"no measured data in {folder}/: see {folder / 'README.md'}"))
        info["note"] = "no measured data"
    return rows, info


# --- conservation --------------------------------------------------------------------------

def _field(ds: xr.Dataset, name: str) -> np.ndarray | None:
    return np.asarray(ds[name].values, dtype=float) if name in ds else None


def grain_volume_fraction(ds: xr.Dataset) -> float | None:
    """φ^g of the pure-grain layer: the dataset's maximum, else the scene's grains."""
    phi = _field(ds, "grain_layer_solid_volume_fraction")
    if phi is not None:  # missing (NaN) where the layer is thinner than h_min
        phi = phi[np.isfinite(phi)]
    if phi is not None and phi.size and phi.max() > 0.0:
        return float(phi.max())
    try:
        scene = json.loads(ds.attrs["graflow_scene"])
        return float(scene["grains"]["volume_fraction"])
    except (KeyError, TypeError, ValueError):
        return None


def phase_volumes(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """Grain and fluid volume per unit width [m2] at every output time."""
    x = np.asarray(ds["x"].values, dtype=float)
    dx = float(np.mean(np.diff(x))) if x.size > 1 else 1.0
    nt = ds.sizes["time"]
    zero = np.zeros((nt, x.size))
    hm = _field(ds, "mixture_layer_thickness")
    phis = _field(ds, "mixture_layer_solid_volume_fraction")
    hg = _field(ds, "grain_layer_thickness")
    hf = _field(ds, "fluid_layer_thickness")
    hm = zero if hm is None else hm
    phis = zero if phis is None else np.nan_to_num(phis, nan=0.0)
    # the mixture's phase volumes, films thinner than h_min included (there its solid
    # fraction is missing); files without them: h^m φ^s
    hs = _field(ds, "mixture_layer_grain_equivalent_thickness")
    hw = _field(ds, "mixture_layer_fluid_equivalent_thickness")
    grain = hm * phis if hs is None else hs
    if hg is not None:
        phig = grain_volume_fraction(ds)
        grain = grain + (0.0 if phig is None else phig) * hg
    fluid = (hm * (1.0 - phis) if hw is None else hw) + (zero if hf is None else hf)
    return grain.sum(axis=1) * dx, fluid.sum(axis=1) * dx


def conservation_rows(case_name: str, run: str, ds: xr.Dataset) -> list[dict]:
    """Relative change of total grain and fluid volume between first and last output."""
    rows = []
    if ds.sizes.get("time", 0) == 0:
        return [row(case_name, run, "conservation", f"{p}_volume_change", "n/a",
                    detail="no output times") for p in ("grain", "fluid")]
    grain, fluid = phase_volumes(ds)
    for phase, v in (("grain", grain), ("fluid", fluid)):
        v0, v1 = float(v[0]), float(v[-1])
        metric = f"{phase}_volume_change"
        if not np.isfinite(v0) or not np.isfinite(v1):
            rows.append(row(case_name, run, "conservation", metric, "error",
                            detail=f"non-finite volume (first {v0!r}, last {v1!r})"))
        elif v0 <= 0.0:
            rows.append(row(case_name, run, "conservation", metric, "n/a",
                            value=None, detail=f"no {phase} phase (volume {v0:.6g} m2)"))
        else:
            rel = (v1 - v0) / v0
            rows.append(row(case_name, run, "conservation", metric, "ok", value=rel,
                            units="1", detail=f"{v0:.9g} → {v1:.9g} m2 (per unit width)"))
    return rows


def _pore_pressure_note(name: str, value: float) -> str:
    """What a ratio of :func:`pore_pressure_rows` means, for its value."""
    if name == "excess_pore_pressure_ratio":
        return "≤ 1: at most liquefied" + (" (liquefied)" if value >= 1.0 else "")
    if value > 1.0:
        return "above 1: the suction of dilation more than doubles the bed load"
    return "below 1: the suction adds less than the buoyant weight to the bed load"


def pore_pressure_rows(case_name: str, run: str, ds: xr.Dataset) -> list[dict]:
    """The largest excess pore pressure relative to the buoyant overburden at the bed, over
    every output time and every cell with a mixture: the overburden is
    p_c + p_e = P0 + p_extra (the mixture's buoyant weight, an upper grain layer's weight and
    the curvature load; docs/two-phase.md, Section 3.3). ``excess``: p_e/overburden ≤ 1 by
    construction (at most liquefied); ``suction``: −p_e/overburden, unbounded (the Darcy
    suction of a dilating skeleton); above 1 the suction more than doubles the contacts' load."""
    pc = _field(ds, "basal_particle_pressure")
    pe = _field(ds, "basal_excess_pore_pressure")
    if pc is None or pe is None:
        return []
    load = pc + pe
    present = load > 0.0
    rows = []
    for name, sign in (("excess_pore_pressure_ratio", 1.0), ("suction_ratio", -1.0)):
        ratio = np.where(present, sign * pe / np.where(present, load, 1.0), 0.0)
        if not present.any():
            rows.append(row(case_name, run, "pore_pressure", name, "n/a", detail="no mixture"))
            continue
        k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        value = float(max(ratio[k, j], 0.0))
        where = (f"t = {float(ds['time'].values[k]) if 'time' in ds else k:.4g}, "
                 f"x = {float(ds['x'].values[j]):.4g} m")
        rows.append(row(case_name, run, "pore_pressure", name, "ok", value=value, units="1",
                        detail=f"largest at {where}; {_pore_pressure_note(name, value)}"))
    return rows


# --- CSV ------------------------------------------------------------------------------------

def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def to_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for r in rows:
        writer.writerow([_cell(r.get(c)) for c in COLUMNS])
    return buf.getvalue()
