"""graflow.physics.elementary: the inlined inverse cube root against numpy's cube root."""

import numpy as np
from numba import njit

from graflow.physics.elementary import floor_third, inverse_cube_root
from graflow.physics.friction import manning_coefficient


@njit(cache=True)
def _inverse_cube_roots(h, out):
    for j in range(h.shape[0]):
        out[j] = inverse_cube_root(h[j])


@njit(cache=True)
def _floor_thirds(x, out):
    for j in range(x.shape[0]):
        out[j] = floor_third(x[j])


def test_floor_third_is_integer_division_by_three():
    # exact over the whole domain 0 ≤ x < 2⁶³: random values of every magnitude, the ends of
    # the 32-bit halves and the multiples of 3 (and their neighbours) next to them, and the
    # bits of every float64 thickness of the cube-root test (what the kernels pass)
    rng = np.random.default_rng(11)
    mags = rng.integers(0, 63, 200_000)
    x = [rng.integers(0, 2**62, 200_000) >> (62 - mags)]
    for edge in (0, 2**31, 2**32, 2**33, 2**62, 2**63 - 3):
        base = edge - edge % 3
        x.append(np.arange(max(base - 6, 0), min(base + 6, 2**63 - 1), dtype=np.int64))
    x.append(np.array([2**63 - 1, 2**32 - 1, 3 * (2**32 - 1)], dtype=np.int64))
    x.append(np.logspace(-12, 8, 200_001).view(np.int64))
    x = np.concatenate(x).astype(np.int64)
    out = np.empty_like(x)
    _floor_thirds(x, out)
    mismatch = np.flatnonzero(out != x // 3)
    assert mismatch.size == 0, x[mismatch[:5]]


def test_inverse_cube_root_to_a_few_ulp():
    # 2·10⁶ log-spaced thicknesses over 20 decades (any h_min and flow depth a scene can
    # hold), and the exact powers of 8, where the cube root is exact
    h = np.concatenate([np.logspace(-12, 8, 2_000_001), 8.0 ** np.arange(-12, 9)])
    r = np.empty_like(h)
    _inverse_cube_roots(h, r)
    reference = 1.0 / np.cbrt(h)  # itself correctly rounded to ~1 ulp, then divided
    # 2 ulp of the result, plus the reference's own two roundings: 4 · 2.2e-16
    assert np.max(np.abs(r - reference) / reference) <= 8.9e-16
    # r³ h = 1 to the same accuracy
    assert np.max(np.abs(r**3 * h - 1.0)) <= 3e-15


def test_manning_coefficient_is_eq71():
    # k = g n²/h^{4/3}, floored at h_min: against the closed form in numpy
    g, n, h_min = 9.81, 0.03, 1e-3
    for h in (1e-6, 1e-3, 0.05, 1.0, 7.3, 400.0):
        hh = max(h, h_min)
        exact = g * n * n / (hh * np.cbrt(hh))
        assert abs(manning_coefficient(h, g, n, h_min) - exact) <= 2e-15 * exact
