"""Errors of a run against the reference run, in the metrics of the experiments issue.

Both runs are graflow datasets (:func:`graflow.io.to_datasets`) of the same scene at
different settings: same domain, output times and gauge times. The run's profiles are
interpolated linearly onto the reference's cell centres.

* ``profile_rms``, ``profile_max``: RMS and maximum of the total thickness difference [m]
  over every output time after 0 and every reference cell;
* ``front_rms``: RMS over the output times of the front-position difference [m] (front: the
  farthest x thicker than 1 mm, :func:`graflow.comparison.metrics.front_position`);
* ``runout``: the front difference at the last output time [m];
* ``gauge_rms``: RMS of the total flow-height difference over every station and gauge time
  [m] (NaN without gauges).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from graflow.comparison.metrics import front_position

METRICS = {
    "profile_rms": "RMS difference of the total thickness from the reference",
    "profile_max": "largest difference of the total thickness from the reference",
    "front_rms": "RMS difference of the front position from the reference",
    "runout": "difference of the final front position from the reference",
    "gauge_rms": "RMS difference of the gauge flow height from the reference",
}
THICKNESS = ("grain_layer_thickness", "fluid_layer_thickness", "mixture_layer_thickness")
FRONT_THRESHOLD = 1e-3  # m, as the comparison module's front and run-out


def _total(ds: xr.Dataset | None) -> np.ndarray | None:
    if ds is None:
        return None
    names = [n for n in THICKNESS if n in ds]
    return sum(np.asarray(ds[n].values, float) for n in names) if names else None


def errors(run: tuple[xr.Dataset, xr.Dataset | None],
           reference: tuple[xr.Dataset, xr.Dataset | None]) -> dict[str, float]:
    """Every metric of :data:`METRICS` of ``run`` against ``reference`` (NaN if undefined)."""
    (ds, gauges), (ref, ref_gauges) = run, reference
    out = dict.fromkeys(METRICS, float("nan"))
    if ds.sizes["time"] != ref.sizes["time"]:
        return out  # a failed run stops early: no error is defined
    x, xr_ = ds["x"].values, ref["x"].values
    h, h_ref = _total(ds), _total(ref)
    diff = np.array([np.interp(xr_, x, h[k]) - h_ref[k] for k in range(1, h.shape[0])])
    if diff.size:
        out["profile_rms"] = float(np.sqrt(np.mean(diff ** 2)))
        out["profile_max"] = float(np.abs(diff).max())
    _, front = front_position(ds, FRONT_THRESHOLD)
    _, front_ref = front_position(ref, FRONT_THRESHOLD)
    both = np.isfinite(front) & np.isfinite(front_ref)
    if both.any():
        out["front_rms"] = float(np.sqrt(np.mean((front[both] - front_ref[both]) ** 2)))
    if both[-1]:
        out["runout"] = float(abs(front[-1] - front_ref[-1]))
    g, g_ref = _total(gauges), _total(ref_gauges)
    if g is not None and g_ref is not None and g.shape == g_ref.shape:
        out["gauge_rms"] = float(np.sqrt(np.mean((g - g_ref) ** 2)))
    return out
