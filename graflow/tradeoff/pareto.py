"""The Pareto front of (wall time, error) and the cheapest setting that meets a target."""

from __future__ import annotations

import numpy as np


def pareto_mask(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """True where no other point is at least as cheap and at least as accurate and better
    in one of the two (NaN points are never on the front)."""
    cost, error = np.ravel(cost).astype(float), np.ravel(error).astype(float)
    ok = np.isfinite(cost) & np.isfinite(error)
    mask = np.zeros(cost.shape, bool)
    for i in np.flatnonzero(ok):
        dominated = ok & (cost <= cost[i]) & (error <= error[i]) & (
            (cost < cost[i]) | (error < error[i]))
        mask[i] = not dominated.any()
    return mask


def cheapest_meeting(cost: np.ndarray, error: np.ndarray, target: float) -> int | None:
    """Flat index of the cheapest point with error <= target (ties: the more accurate), or
    None when no point meets it."""
    cost, error = np.ravel(cost).astype(float), np.ravel(error).astype(float)
    ok = np.flatnonzero(np.isfinite(cost) & np.isfinite(error) & (error <= target))
    if not ok.size:
        return None
    return int(ok[np.lexsort((error[ok], cost[ok]))[0]])
