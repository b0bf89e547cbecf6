"""Resolution check, time-step check and sensitivity reruns of a campaign: how far a run's
results move (final front position, final thickness profile) at twice the case's
resolution, at half its Courant number (same grid), or with another choice of a value the
paper leaves open, each set against a stated tolerance and marked passed (✔) or failed (✘).

The tolerance of a run's front is, in this order:

* the measurement uncertainty of its front, where the case states one
  (``case.measurement_uncertainties(results)``: run → metres);
* else :data:`RUNOUT_FRACTION` of the run's run-out (final front minus initial front), or of
  the domain length where the front does not travel (a bed wet from end to end);

and never less than one cell of the run (a front is located to a cell).

The front of a profile is the downstream end of the flow's body: of the connected stretches
of cells thicker than :data:`THRESHOLD`, those holding at least :data:`BODY_FRACTION` of the
profile's Σ h, the farthest end (:func:`body_front`).  A film left behind on a wall or a
chute, thinner than the threshold in places, holds a fraction of a per cent of the flow and
crosses the threshold every few cells: its farthest crossing moved by up to 18 cells between
N and 2N where the body moved by one or two (docs/cases.md).  A surge that detaches from the
body with a share of the flow still counts.  Front changes are
rounded to what the grids resolve: fronts are cell centres, so between N and 2N cells a
front moves by an odd number of quarter cells (dx/4, dx of the N-cell run) and between two
runs on one grid by whole cells; they are written in metres and in cells.  A run without a
front (no cell thicker than :data:`THRESHOLD`) has a missing change, never a pass.
"""

from __future__ import annotations

import math

import numpy as np

from graflow.campaign.metrics import COLUMNS
from graflow.comparison.fronts import body_front as _body_front
from graflow.comparison.fronts import farthest_above

THRESHOLD = 1e-3  # m: the flow is where it is more than 1 mm thick
#: share of the profile's Σ h a connected stretch of flow must hold to count for the front
BODY_FRACTION = 0.01
#: a front change within this many cells of its tolerance is equal to it (round-off of the
#: positions that both are computed from)
ROUND_OFF_CELLS = 1e-9
#: tolerance of a front change without a measurement uncertainty, as a fraction of the
#: run-out
RUNOUT_FRACTION = 0.05
MISSING = "missing"
#: the row kinds that judge a run's convergence: beyond the tolerance they fail (a
#: sensitivity row beyond it only says the choice matters)
CHECKS = ("resolution", "time_step")


def _total(ds, k: int = -1):
    return sum(ds[v].values[k] for v in ("grain_layer_thickness", "fluid_layer_thickness",
                                         "mixture_layer_thickness") if v in ds)


def body_front(x, h) -> float:
    """The front of the profile ``h`` on the cell centres ``x`` [m] (module docstring):
    :func:`graflow.comparison.fronts.body_front` with THRESHOLD and BODY_FRACTION."""
    return _body_front(x, h, THRESHOLD, BODY_FRACTION)


def farthest_front(x, h) -> float:
    """The farthest x thicker than THRESHOLD [m], body or not (NaN where there is none)."""
    return float(farthest_above(np.asarray(x, float), np.asarray(h, float)[None, :],
                                THRESHOLD)[0])


def cell_size(ds) -> float:
    """The mean cell width of a run (its grids are uniform)."""
    x = np.asarray(ds["x"].values, dtype=float)
    return float(np.mean(np.diff(x))) if x.size > 1 else float("nan")


def runout(ds) -> float:
    """How far the front of a run travels: final minus initial front [m] (NaN without a
    front)."""
    x = np.asarray(ds["x"].values, dtype=float)
    return body_front(x, _total(ds, -1)) - body_front(x, _total(ds, 0))


def compare_resolutions(base, fine) -> dict:
    """Front and L1 profile change between a run (N cells) and another (its rerun at 2N,
    or a variant on the same grid)."""
    xb, xf = base["x"].values, fine["x"].values
    hb, hf = _total(base), _total(fine)
    hf_on_b = (hf.reshape(len(xb), -1).mean(axis=1) if len(xf) == 2 * len(xb)
               else np.interp(xb, xf, hf))
    return {"front_change_m": abs(body_front(xf, hf) - body_front(xb, hb)),
            "farthest_change_m": abs(farthest_front(xf, hf) - farthest_front(xb, hb)),
            "profile_l1_change_m": float(np.mean(np.abs(hf_on_b - hb))),
            "max_thickness_m": float(hb.max())}


def tolerance(ds, uncertainty: float | None = None) -> tuple[float, str]:
    """``(tolerance [m], where it comes from)`` of a front change of run ``ds``."""
    dx = cell_size(ds)
    if uncertainty is not None and math.isfinite(uncertainty) and uncertainty > 0:
        tol, source = float(uncertainty), "measurement uncertainty of the front"
    else:
        travel = abs(runout(ds))
        if math.isfinite(travel) and travel > 0:
            tol, source = RUNOUT_FRACTION * travel, (
                f"{RUNOUT_FRACTION:.0%} of the run-out {rounded(travel, dx)} m")
        else:
            length = float(ds["x"].values[-1] - ds["x"].values[0]) + dx
            tol, source = RUNOUT_FRACTION * length, (
                f"{RUNOUT_FRACTION:.0%} of the domain length {rounded(length, dx)} m (the "
                "front does not travel)")
    if math.isfinite(dx) and tol < dx:
        tol, source = dx, source + f", raised to one cell (dx = {dx:.3g} m)"
    return tol, source


def _decimals(quantum: float) -> int:
    """Decimals that show multiples of ``quantum`` (m): those of ``quantum`` itself (0.025:
    3), or one past its first significant digit where it has no short decimal form."""
    if not (math.isfinite(quantum) and quantum > 0):
        return 3
    for d in range(10):
        if abs(round(quantum, d) - quantum) <= 1e-6 * quantum:
            return d
    return max(0, 1 - math.floor(math.log10(quantum)))


def rounded(value: float, quantum: float) -> str:
    """``value`` in metres to the decimals of ``quantum``."""
    return f"{value:.{_decimals(quantum)}f}"


def front_quantum(base, other) -> float:
    """What a front change between two runs resolves, in cells of ``base``: 1 on one grid,
    1/4 between N and 2N cells, 0 (nothing known) otherwise."""
    n, m = len(base["x"]), len(other["x"])
    return 1.0 if n == m else 0.25 if m == 2 * n else 0.0


def front_text(change: float | None, dx: float, quantum_cells: float) -> str:
    """A front change in metres and in cells of width ``dx``, rounded to
    ``quantum_cells`` cells (1/4 between N and 2N cells, 1 on one grid; 0: three
    significant digits); "missing" for a missing change."""
    if change is None or not math.isfinite(change):
        return MISSING
    if not (math.isfinite(dx) and dx > 0 and quantum_cells > 0):
        return f"{change:.3g} m"
    cells = round(change / dx / quantum_cells) * quantum_cells
    unit = "cell" if cells == 1 else "cells"
    return f"{rounded(cells * dx, quantum_cells * dx)} m ({cells:g} {unit})"


def _quantised(change: float, dx: float, quantum_cells: float) -> float | None:
    if not math.isfinite(change):
        return None
    if not (math.isfinite(dx) and dx > 0 and quantum_cells > 0):
        return float(change)
    return float(round(change / dx / quantum_cells) * quantum_cells * dx)


def _uncertainties(case, results: dict) -> dict:
    hook = getattr(case, "measurement_uncertainties", None)
    if hook is None:
        return {}
    try:
        return dict(hook(results) or {})
    except (KeyError, ValueError, FileNotFoundError):
        return {}


def _judged_row(case_name: str, run: str, kind: str, metric: str, change: dict, ds,
                quantum_cells: float, uncertainty: float | None, detail: str,
                description: str) -> dict:
    """A resolution or sensitivity row: the front change against its tolerance.  Status:
    ``missing`` without a front; a resolution row ``ok`` or ``failed`` (the run is not
    resolved to its tolerance), a sensitivity row ``ok`` (``passed`` tells whether the
    choice moves the front beyond the tolerance)."""
    dx = cell_size(ds)
    tol, source = tolerance(ds, uncertainty)
    value = _quantised(change["front_change_m"], dx, quantum_cells)
    # the change is quantised to quarter cells and the run-out is a difference of cell
    # centres: a change equal to the tolerance in exact arithmetic may exceed it by an ulp
    # (the slow drum: 2.75 cells against 5 % of a 55-cell run-out), and passes
    passed = None if value is None else bool(value <= tol + ROUND_OFF_CELLS * dx)
    text = front_text(value, dx, quantum_cells)
    verdict = {True: "✔ within", False: "✘ beyond", None: "? no front:"}[passed]
    far = change.get("farthest_change_m")
    far_value = None if far is None else _quantised(far, dx, quantum_cells)
    farthest = ("" if far_value is None or far_value == value else
                f" (the farthest cell above {THRESHOLD * 1e3:g} mm, body or not, moves "
                f"{front_text(far_value, dx, quantum_cells)})")
    detail = (f"{detail}front moves {text}{farthest}, mean |Δh| "
              f"{change['profile_l1_change_m']:.3g} m; "
              f"{verdict} the tolerance {rounded(tol, dx / 4)} m ({source})")
    return {col: "" for col in COLUMNS} | {
        "case": case_name, "run": run, "kind": kind, "metric": metric,
        "status": MISSING if passed is None else (
            "failed" if kind in CHECKS and not passed else "ok"),
        "passed": passed, "value": value, "units": "m", "detail": detail,
        "description": description, "front_change": text, "tolerance_m": tol,
        "tolerance_source": source, "dx_m": dx}


def resolution_rows(case_name: str, case, results: dict, fine_results: dict) -> list[dict]:
    """One row per run that has its rerun at twice the resolution: the change of its final
    front against the tolerance (:func:`tolerance`), and the run's error against the
    measurements where the case has one (``case.measurement_errors``)."""
    errors = {}
    measure = getattr(case, "measurement_errors", None)
    if measure is not None:
        try:
            errors = measure(results) or {}
        except (KeyError, ValueError, FileNotFoundError):
            errors = {}
    uncertainties = _uncertainties(case, results)
    rows = []
    for run, ds in results.items():
        if run not in fine_results:
            continue
        c = compare_resolutions(ds, fine_results[run])
        err = errors.get(run)
        detail = (f"from {len(ds['x'])} to {len(fine_results[run]['x'])} cells "
                  f"(max h {c['max_thickness_m']:.3g} m): ")
        row = _judged_row(case_name, run, "resolution", "front_change", c, ds,
                          front_quantum(ds, fine_results[run]),
                          uncertainties.get(run), detail,
                          "change of the final front at twice the resolution")
        row["detail"] += ("; no measurement error to compare with" if err is None else
                          f"; error against the measurements {err:.3g} m")
        rows.append(row)
    return rows


def time_step_rows(case_name: str, case, results: dict, halved: dict,
                   fine: dict | None = None) -> list[dict]:
    """One row per run that has its rerun at half its Courant number (same grid): the change
    of its final front against the tolerance (:func:`tolerance`; fronts on one grid move by
    whole cells) and of its profile, set beside the profile change between N and 2N cells
    where ``fine`` holds that rerun: a Δt change far below the grid change says the run's
    time step is not what limits its accuracy."""
    uncertainties = _uncertainties(case, results)
    rows = []
    for run, ds in results.items():
        if run not in halved:
            continue
        c = compare_resolutions(ds, halved[run])
        courant = float(ds.attrs.get("graflow_courant", math.nan))
        steps = (ds.attrs.get("graflow_steps"), halved[run].attrs.get("graflow_steps"))
        detail = (f"from Courant {courant:g} to {0.5 * courant:g}"
                  + (f" ({steps[0]} to {steps[1]} steps)" if None not in steps else "")
                  + f" on {len(ds['x'])} cells (max h {c['max_thickness_m']:.3g} m): ")
        row = _judged_row(case_name, run, "time_step", "front_change", c, ds, 1.0,
                          uncertainties.get(run), detail,
                          "change of the final front at half the Courant number")
        if fine is not None and run in fine:
            grid = compare_resolutions(ds, fine[run])["profile_l1_change_m"]
            ratio = (f"{c['profile_l1_change_m'] / grid:.2g} times it" if grid > 0
                     else "that change is 0")
            row["detail"] += (f"; the mean |Δh| between N and 2N cells is {grid:.3g} m "
                              f"(the time-step change is {ratio})")
            row["grid_profile_change_m"] = grid
        rows.append(row)
    return rows


def sensitivity_rows(case_name: str, results: dict, variants: dict[str, dict],
                     unchanged: dict[str, list[str]] | None = None, case=None) -> list[dict]:
    """One row per (chosen value, run): how far the final front and profile move, against
    the tolerance (:func:`tolerance`); a run whose scene the choice leaves unchanged
    (``unchanged[label]``, not run) gets a row "not applicable" without a value."""
    description = ("change of the final front with another choice of a value the paper "
                   "leaves open")
    uncertainties = _uncertainties(case, results) if case is not None else {}
    rows = []
    for label, variant in variants.items():
        for run in (unchanged or {}).get(label, []):
            rows.append({col: "" for col in COLUMNS} | {
                "case": case_name, "run": run, "kind": "sensitivity", "metric": label,
                "status": "not applicable", "passed": None, "value": None, "units": "m",
                "detail": f"{label}: leaves this run's scene unchanged (not run)",
                "description": description})
        for run, ds in results.items():
            if run not in variant:
                continue
            c = compare_resolutions(ds, variant[run])
            rows.append(_judged_row(case_name, run, "sensitivity", label, c, ds,
                                    front_quantum(ds, variant[run]),
                                    uncertainties.get(run), f"{label}: ", description))
    return rows
