"""Front radius against time: measured by up to two cameras, modelled from a run's layers.

A measured front is a :class:`FrontRecord`: the frame times and each camera's radius (NaN
where that camera sees no front). Its value at a frame is the mean of the cameras that see a
front there (one camera where only one does); its spread is half the difference of the two
cameras where both do, the measurement's own uncertainty against which an error is set.

The model's fronts are read off a run's dataset:

* the grain front (:func:`grain_front`): the farthest x where the grain volume per unit bed
  area, φ^g h^g + h^m φ^s, exceeds a threshold;
* the fluid front (:func:`fluid_front`): the free water beyond a body edge (the grain front,
  or for a run without grains the farthest x where the water is deeper than ``film``),
  spread as a film of depth ``film``: r_f = √(r_b² + V/(π film)) in an axisymmetric run,
  r_b + V/film in a plane one, V the fluid volume beyond r_b (free water and the pores of
  any mixture there). r_f moves continuously with V: it does not jump when a thin film
  crosses a thickness threshold; :func:`threshold_front` is the plain thickness criterion.

:func:`score_front` sets a model front against a record over the whole record; a model front
that vanishes (NaN) at a measured frame is counted as vanished, never held at its last value.
Pure functions of arrays and xarray Datasets; no solver code.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from graflow.comparison.metrics import TIME_TOLERANCE, _seconds, missing

#: fluid-front leads smaller than this [m] count as no lead (sign 0): a tenth of a
#: millimetre, a fifth of the 0.5 mm grain-front threshold (d/4) of the finest (2 mm) beads
LEAD_DEADBAND = 1e-4


@dataclass(frozen=True, eq=False)
class FrontRecord:
    """One phase's front: ``time`` [s] of the frames, ``cameras`` the radius [m] each camera
    measured there (NaN where it sees none)."""

    phase: str
    time: np.ndarray
    cameras: tuple[np.ndarray, ...]

    @property
    def seen(self) -> np.ndarray:
        """Number of cameras that see a front at each frame."""
        return np.sum([np.isfinite(c) for c in self.cameras], axis=0)

    @property
    def value(self) -> np.ndarray:
        """Mean of the cameras that see a front (NaN where none does)."""
        stack = np.vstack(self.cameras)
        n = self.seen
        total = np.nansum(stack, axis=0)
        return np.where(n > 0, total / np.maximum(n, 1), np.nan)

    @property
    def spread(self) -> np.ndarray:
        """Half the difference of two cameras where both see a front (NaN elsewhere)."""
        if len(self.cameras) < 2:
            return np.full(self.time.shape, np.nan)
        a, b = self.cameras[0], self.cameras[1]
        return np.where(np.isfinite(a) & np.isfinite(b), 0.5 * np.abs(a - b), np.nan)

    @property
    def empty(self) -> bool:
        return not np.isfinite(self.value).any()


def load_runout(path: str | Path, fps: float = 240.0) -> dict[str, FrontRecord]:
    """A two-camera runout file (Webb 2024 layout: Frame, then r_f, v_f, r_p, v_p of camera 1
    and of camera 2, one header line, ``nan`` where a camera sees no front): ``{"fluid": ...,
    "grain": ...}``, time = frame / ``fps``."""
    table = np.genfromtxt(Path(path), skip_header=1, dtype=float)
    table = np.atleast_2d(table)
    if table.shape[1] < 5:
        raise ValueError(f"{path}: expected at least 5 columns, got {table.shape[1]}")
    table.setflags(write=False)  # the records' arrays are views of it: read-only
    t = table[:, 0] / fps
    t.setflags(write=False)
    cams = [table[:, k:k + 4] for k in range(1, table.shape[1], 4) if k + 4 <= table.shape[1]]
    return {"fluid": FrontRecord("fluid", t, tuple(c[:, 0] for c in cams)),
            "grain": FrontRecord("grain", t, tuple(c[:, 2] for c in cams))}


# --- model fronts --------------------------------------------------------------------------

def _values(ds: xr.Dataset, name: str, like: np.ndarray) -> np.ndarray:
    return np.nan_to_num(np.asarray(ds[name].values, float)) if name in ds \
        else np.zeros_like(like)


def _shape(ds: xr.Dataset) -> np.ndarray:
    for name in ("fluid_layer_thickness", "mixture_layer_thickness", "grain_layer_thickness"):
        if name in ds:
            return np.zeros(ds[name].shape)
    raise ValueError("the dataset has no layer thickness variable")


def grain_volume(ds: xr.Dataset, grain_fraction: float) -> np.ndarray:
    """Grain volume per unit bed area φ^g h^g + h^m φ^s [m], (time, x)."""
    zero = _shape(ds)
    return (grain_fraction * _values(ds, "grain_layer_thickness", zero)
            + _values(ds, "mixture_layer_grain_equivalent_thickness", zero))


def fluid_volume(ds: xr.Dataset) -> np.ndarray:
    """Fluid volume per unit bed area h^pf + h^m φ^f [m], (time, x)."""
    zero = _shape(ds)
    return (_values(ds, "fluid_layer_thickness", zero)
            + _values(ds, "mixture_layer_fluid_equivalent_thickness", zero))


def farthest_above(x: np.ndarray, h: np.ndarray, threshold: float) -> np.ndarray:
    """Farthest x where ``h`` (time, x) exceeds ``threshold``, per row (NaN: none)."""
    wet = np.asarray(h) > threshold
    last = wet.shape[1] - 1 - np.argmax(wet[:, ::-1], axis=1)
    return np.where(wet.any(axis=1), x[last], np.nan)


def body_front(x, h, threshold: float, share: float) -> float:
    """The front of the profile ``h`` on the cell centres ``x`` [m]: the farthest end of the
    connected stretches thicker than ``threshold`` that hold at least ``share`` of the
    profile's Σ h (cells unweighted, also on an axisymmetric grid; the flow's body: a residue film that crosses the threshold in patches
    holds a fraction of a per cent and does not count, a detached surge holding a share of the
    flow does); the stretch with the most volume where none holds ``share``; NaN without a
    stretch."""
    x, h = np.asarray(x, float), np.asarray(h, float)
    wet = np.flatnonzero(h > threshold)
    if wet.size == 0:
        return float("nan")
    gaps = np.flatnonzero(np.diff(wet) > 1)
    starts = np.r_[wet[0], wet[gaps + 1]]
    ends = np.r_[wet[gaps], wet[-1]]
    volumes = np.array([h[a:b + 1].sum() for a, b in zip(starts, ends)])
    body = volumes >= share * h[h > 0].sum()
    return float(x[ends[body].max()]) if body.any() else float(x[ends[np.argmax(volumes)]])


def threshold_front(ds: xr.Dataset, h: np.ndarray, threshold: float) -> np.ndarray:
    """Farthest x where ``h`` (time, x) exceeds ``threshold``, per output time (NaN: none)."""
    return farthest_above(np.asarray(ds["x"].values, float), h, threshold)


def grain_front(ds: xr.Dataset, threshold: float, grain_fraction: float) -> np.ndarray:
    """Farthest x where the grain volume per unit bed area exceeds ``threshold`` [m]."""
    return threshold_front(ds, grain_volume(ds, grain_fraction), threshold)


def fluid_front(ds: xr.Dataset, film: float, edge: np.ndarray | None = None,
                axisymmetric: bool = True) -> np.ndarray:
    """The fluid front of the free water beyond ``edge`` spread as a film ``film`` deep.

    ``edge`` (one radius per output time): the grain front; None: the farthest x where the
    water is deeper than ``film``. NaN where the edge is NaN (no body to measure from)."""
    x = np.asarray(ds["x"].values, float)
    dx = float(x[1] - x[0])
    hw = fluid_volume(ds)
    if edge is None:
        edge = farthest_above(x, hw, film)
    edge = np.asarray(edge, float)
    out = np.full(edge.shape, np.nan)
    for k, rb in enumerate(edge):
        if not np.isfinite(rb):
            continue
        beyond = x > rb + 1e-9 * dx  # the cells past the edge cell (centres; round-off)
        if axisymmetric:
            volume = float(np.sum(hw[k, beyond] * 2.0 * np.pi * x[beyond]) * dx)
            out[k] = np.sqrt(rb ** 2 + volume / (np.pi * film))
        else:
            out[k] = rb + float(np.sum(hw[k, beyond]) * dx) / film
    return out


# --- scores --------------------------------------------------------------------------------

def model_at(t_model: np.ndarray, r_model: np.ndarray, t: np.ndarray,
             delay: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The model front at measured times ``t`` when the model is released ``delay`` s after
    the record's time origin: ``(r, covered)``. Before its release the model stands at its
    first output; between outputs r is interpolated linearly, NaN where either neighbour is
    NaN (the front vanished there); ``covered`` is False past the model's last output."""
    tm = np.asarray(t, float) - delay
    t_model = np.asarray(t_model, float)
    r_model = np.asarray(r_model, float)
    covered = tm <= t_model[-1] + TIME_TOLERANCE
    tm = np.clip(tm, t_model[0], t_model[-1])
    j = np.clip(np.searchsorted(t_model, tm, side="right") - 1, 0, max(len(t_model) - 2, 0))
    if len(t_model) == 1:
        r = np.full(tm.shape, r_model[0])
    else:
        t0, t1 = t_model[j], t_model[j + 1]
        w = np.where(t1 > t0, (tm - t0) / np.where(t1 > t0, t1 - t0, 1.0), 0.0)
        # a measured time within TIME_TOLERANCE of an output is at that output (times read
        # back from a file are rounded to the microsecond)
        w = np.where(np.abs(tm - t0) <= TIME_TOLERANCE, 0.0,
                     np.where(np.abs(t1 - tm) <= TIME_TOLERANCE, 1.0, np.clip(w, 0.0, 1.0)))
        a, b = r_model[j], r_model[j + 1]
        r = np.where(w == 0.0, a, np.where(w == 1.0, b, a + w * (b - a)))
    return np.where(covered, r, np.nan), covered


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a ** 2))) if a.size else float("nan")


def score_front(t_model, r_model, record: FrontRecord, origin: float,
                delay: float = 0.0) -> dict:
    """Model front against a measured record, over the whole record.

    ``origin``: the front's starting radius [m] (the column's r0); the travel is the measured
    final radius minus ``origin``. Returns ``status`` "ok" with: ``rms``, ``bias``,
    ``max_abs``, ``final_error`` (model − measured at the last measured frame) [m];
    ``rms_rel``, ``final_rel`` (divided by the travel); ``uncertainty_rms`` (RMS of the camera
    spread over the frames both cameras see), ``rms_over_uncertainty``, ``within_spread``
    (share of the two-camera frames with |error| ≤ spread); ``rms_camera`` (per camera);
    frame counts ``n_frames`` (rows), ``n_measured``, ``n_scored``, ``n_two_cameras``,
    ``n_gap`` (no camera sees a front), ``n_vanished`` (measured but the model front is gone),
    ``n_uncovered`` (past the model's end), ``first_vanished`` [s] (or None). "missing" when
    the record or the model has no front to compare."""
    base = {"metric": "front_error", "phase": record.phase, "units": "m", "delay": delay}
    value, spread = record.value, record.spread
    measured = np.isfinite(value)
    if not measured.any():
        return missing(f"no camera sees a {record.phase} front", **base)
    r, covered = model_at(t_model, r_model, record.time, delay)
    vanished = measured & covered & ~np.isfinite(r)
    scored = measured & covered & np.isfinite(r)
    first, last = np.flatnonzero(measured)[[0, -1]]
    gap = ~measured
    gap[:first] = False
    gap[last + 1:] = False
    counts = {"n_frames": int(value.size), "n_measured": int(measured.sum()),
              "n_scored": int(scored.sum()), "n_two_cameras": int((record.seen >= 2).sum()),
              "n_gap": int(gap.sum()), "n_vanished": int(vanished.sum()),
              "n_uncovered": int((measured & ~covered).sum()),
              "first_vanished": float(record.time[vanished][0]) if vanished.any() else None}
    if not scored.any():
        return missing(f"the model's {record.phase} front is absent at every measured frame",
                       **base, **counts)
    diff = r[scored] - value[scored]
    travel = float(value[last] - origin)
    final = float(r[last] - value[last]) if scored[last] else float("nan")
    two = scored & np.isfinite(spread)
    unc = _rms(spread[np.isfinite(spread)]) if np.isfinite(spread).any() else float("nan")
    rms = _rms(diff)
    per_camera = []
    for cam in record.cameras:
        ok = scored & np.isfinite(cam)
        per_camera.append(_rms(r[ok] - cam[ok]) if ok.any() else None)
    return {"status": "ok", **base, **counts, "rms": rms, "bias": float(np.mean(diff)),
            "max_abs": float(np.max(np.abs(diff))), "final_error": final,
            "final_time": float(record.time[last]), "final_measured": float(value[last]),
            "final_model": float(r[last]), "travel": travel,
            "rms_rel": rms / travel if travel > 0 else float("nan"),
            "final_rel": final / travel if travel > 0 else float("nan"),
            "uncertainty_rms": unc,
            "rms_over_uncertainty": rms / unc if unc > 0 else float("nan"),
            "within_spread": float(np.mean(np.abs(r[two] - value[two]) <= spread[two]))
            if two.any() else None,
            "rms_camera": per_camera}


def _sign(a: np.ndarray, deadband: float) -> np.ndarray:
    return np.where(a > deadband, 1, np.where(a < -deadband, -1, 0))


def lead_agreement(t_model, fluid_model, grain_model, fluid: FrontRecord,
                   grain: FrontRecord, delay: float = 0.0,
                   deadband: float = LEAD_DEADBAND) -> dict:
    """Share of the frames at which the model's fluid-front lead r_f − r_p has the sign of
    the measured one (leads within ``deadband`` [m] have sign 0). Frames count where both
    measured fronts and both model fronts exist."""
    base = {"metric": "fluid_lead_sign", "units": "1", "deadband": deadband, "delay": delay}
    lead_m = fluid.value - grain.value
    rf, _ = model_at(t_model, fluid_model, fluid.time, delay)
    rp, _ = model_at(t_model, grain_model, grain.time, delay)
    lead = rf - rp
    ok = np.isfinite(lead_m) & np.isfinite(lead)
    if not ok.any():
        return missing("no frame with both fronts measured and modelled", **base)
    same = _sign(lead[ok], deadband) == _sign(lead_m[ok], deadband)
    return {"status": "ok", **base, "fraction": float(np.mean(same)), "n_frames": int(ok.sum()),
            "measured_positive": float(np.mean(lead_m[ok] > deadband)),
            "model_positive": float(np.mean(lead[ok] > deadband)),
            "mean_lead_measured": float(np.mean(lead_m[ok])),
            "mean_lead_model": float(np.mean(lead[ok]))}


def times(ds: xr.Dataset) -> np.ndarray:
    """The output times of ``ds`` as float seconds (decoded CF times included)."""
    return _seconds(ds["time"].values)
