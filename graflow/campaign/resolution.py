"""Resolution check of a campaign: every run again at twice the case's resolution, and how
much its results move (final front position, final thickness profile), set against the
error of the run against the measurements where the case has one."""

from __future__ import annotations

import numpy as np

from graflow.campaign.metrics import COLUMNS

THRESHOLD = 1e-3  # m: a front is the farthest x with more than 1 mm of flow


def _total(ds):
    return sum(ds[v].values[-1] for v in ("grain_layer_thickness", "fluid_layer_thickness",
                                          "mixture_layer_thickness") if v in ds)


def _front(x, h):
    wet = h > THRESHOLD
    return float(x[wet].max()) if wet.any() else float("nan")


def compare_resolutions(base, fine) -> dict:
    """Front and L1 profile change between a run (N cells) and its rerun at 2N."""
    xb, xf = base["x"].values, fine["x"].values
    hb, hf = _total(base), _total(fine)
    hf_on_b = hf.reshape(len(xb), -1).mean(axis=1) if len(xf) == 2 * len(xb) else np.interp(xb, xf, hf)
    return {"front_change_m": abs(_front(xf, hf) - _front(xb, hb)),
            "profile_l1_change_m": float(np.mean(np.abs(hf_on_b - hb))),
            "max_thickness_m": float(hb.max())}


def resolution_rows(case_name: str, case, results: dict, fine_results: dict) -> list[dict]:
    errors = {}
    measure = getattr(case, "measurement_errors", None)
    if measure is not None:
        try:
            errors = measure(results) or {}
        except (KeyError, ValueError, FileNotFoundError):
            errors = {}
    rows = []
    for run, ds in results.items():
        if run not in fine_results:
            continue
        c = compare_resolutions(ds, fine_results[run])
        err = errors.get(run)
        below = None if err is None else bool(c["front_change_m"] < err)
        detail = (f"front moves {c['front_change_m']:.4g} m, mean |Δh| "
                  f"{c['profile_l1_change_m']:.3g} m (max h {c['max_thickness_m']:.3g} m) "
                  f"from {len(ds['x'])} to {len(fine_results[run]['x'])} cells; ")
        detail += ("no measurement error to compare with" if err is None else
                   f"error against the measurements {err:.4g} m: "
                   + ("below it" if below else "NOT below it"))
        rows.append({col: "" for col in COLUMNS} | {
            "case": case_name, "run": run, "kind": "resolution", "metric": "front_change",
            "status": "ok" if below is not False else "failed", "passed": below,
            "value": c["front_change_m"], "units": "m", "detail": detail,
            "description": "change of the final front at twice the resolution"})
    return rows


def sensitivity_rows(case_name: str, results: dict, variants: dict[str, dict],
                     unchanged: dict[str, list[str]] | None = None) -> list[dict]:
    """One row per (chosen value, run): how far the final front and profile move; a run
    whose scene the choice leaves unchanged (``unchanged[label]``, not run) gets a row
    "not applicable" without a value."""
    rows = []
    for label, variant in variants.items():
        for run in (unchanged or {}).get(label, []):
            rows.append({col: "" for col in COLUMNS} | {
                "case": case_name, "run": run, "kind": "sensitivity", "metric": label,
                "status": "not applicable", "passed": None, "value": None, "units": "m",
                "detail": f"{label}: leaves this run's scene unchanged (not run)",
                "description": "change of the final front with another choice of a value the "
                               "paper leaves open"})
        for run, ds in results.items():
            if run not in variant:
                continue
            c = compare_resolutions(ds, variant[run])
            rows.append({col: "" for col in COLUMNS} | {
                "case": case_name, "run": run, "kind": "sensitivity", "metric": label,
                "status": "ok", "passed": None, "value": c["front_change_m"], "units": "m",
                "detail": f"{label}: front moves {c['front_change_m']:.4g} m, mean |Δh| "
                          f"{c['profile_l1_change_m']:.3g} m",
                "description": "change of the final front with another choice of a value the "
                               "paper leaves open"})
    return rows
