"""graflow.physics.elementary: the inlined inverse cube root against numpy's cube root."""

import numpy as np
from numba import njit

from graflow.physics.elementary import inverse_cube_root
from graflow.physics.friction import manning_coefficient


# not cached: a test file is outside graflow.jit's stamp of the kernel sources, and a cached
# copy would keep inlining the inverse_cube_root it was compiled with
@njit
def _inverse_cube_roots(h, out):
    for j in range(h.shape[0]):
        out[j] = inverse_cube_root(h[j])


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
    # against the cube root in extended precision (x87 80-bit, 64-bit significand): 2 ulp
    # of the result, 2 · 2.2e-16, and the extended reference's own 1e-19
    exact = 1.0 / np.cbrt(h.astype(np.longdouble))
    assert float(np.max(np.abs(r - exact) / exact)) <= 4.5e-16


def test_manning_coefficient_is_eq71():
    # k = g n²/h^{4/3}, floored at h_min: against the closed form in numpy
    g, n, h_min = 9.81, 0.03, 1e-3
    for h in (1e-6, 1e-3, 0.05, 1.0, 7.3, 400.0):
        hh = max(h, h_min)
        exact = g * n * n / (hh * np.cbrt(hh))
        assert abs(manning_coefficient(h, g, n, h_min) - exact) <= 2e-15 * exact
