"""The Pareto front of (wall time, error), the cheapest setting that meets a target, and
which timings can be told apart (the spread of repeated timings, a noise floor)."""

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


#: two wall times closer than this fraction of the faster are never told apart (timer and
#: scheduling jitter of a shared machine, below what k repeats can resolve)
NOISE_FLOOR = 0.05


def timing_noise(cost_a: float, noise_a: float, cost_b: float, noise_b: float,
                 floor: float = NOISE_FLOOR) -> float:
    """The difference two timings must exceed to rank them: the larger noise of the two
    (how well each fastest-of-k is known: second fastest minus fastest), and at least
    ``floor`` × the faster time."""
    return max(float(noise_a), float(noise_b), floor * min(float(cost_a), float(cost_b)))


def timing_ties(cost: np.ndarray, noise: np.ndarray, best: int, candidates,
                floor: float = NOISE_FLOOR) -> list[int]:
    """The flat indices among ``candidates`` (``best`` included) whose wall time cannot be
    told from ``best``'s: the difference is within :func:`timing_noise`."""
    cost, noise = np.ravel(cost).astype(float), np.ravel(noise).astype(float)
    return [int(i) for i in candidates
            if np.isfinite(cost[i]) and abs(cost[i] - cost[best])
            <= timing_noise(cost[best], noise[best], cost[i], noise[i], floor)]


def recommend(cost: np.ndarray, noise: np.ndarray, error: np.ndarray, target: float,
              floor: float = NOISE_FLOOR) -> tuple[int | None, list[int]]:
    """``(choice, ties)`` for a target error: among the settings that meet it, the cheapest
    and those whose wall time is within the timing noise of it (``ties``, in order of
    error); these are not ranked by speed, and the choice is the most accurate of them.
    ``(None, [])`` when no setting meets the target."""
    cheapest = cheapest_meeting(cost, error, target)
    if cheapest is None:
        return None, []
    cost_f, error_f = np.ravel(cost).astype(float), np.ravel(error).astype(float)
    meeting = np.flatnonzero(np.isfinite(cost_f) & np.isfinite(error_f) & (error_f <= target))
    ties = timing_ties(cost, noise, cheapest, meeting, floor)
    ties.sort(key=lambda i: (error_f[i], cost_f[i]))
    return ties[0], ties
