"""Elementary functions for the closures, written so that numba inlines them.

:func:`inverse_cube_root` replaces ``1/np.cbrt(h)`` in Manning's coefficient
(:func:`graflow.physics.friction.manning_coefficient`): numba calls libm's ``cbrt``, and that
call, in the middle of an update loop that keeps many values live, cost 9 ns per cell-update
of the pure-fluid path (27.7 → 18.6 ns with the coefficient's cube root removed; 2-core
development machine, workflows/benchmark_paths.py scene). The inlined form has no call and
no division, not even the integer one of its initial guess (:func:`floor_third`), so that the
Manning update loop vectorises.
"""

import numpy as np
from llvmlite import ir
from numba import config, njit, types
from numba.extending import intrinsic


@intrinsic
def _bits(typingctx, x):
    """The IEEE-754 bits of a float64 as an int64 (a bit cast, no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose IEEE-754 bits are the int64 ``i``."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


if config.DISABLE_JIT:  # NUMBA_DISABLE_JIT=1 (pure-Python diagnostics): the same bit casts
    def _bits(x):  # noqa: F811
        return np.array(x, np.float64).view(np.int64)[()]

    def _from_bits(i):  # noqa: F811
        return np.array(i, np.int64).view(np.float64)[()]


#: bits of the initial guess of h^(-1/3): C − bits(h)/3 is the exponent-and-mantissa linear
#: approximation of −(1/3) log2 h, biased (max relative error 3.4 % over [1e-12, 1e8])
_INVERSE_CUBE_ROOT_MAGIC = 0x553EF0FF289DD796


@njit(cache=True, inline="always", error_model="numpy")
def floor_third(x):
    """x // 3 for an int64 0 ≤ x < 2⁶³, exactly, without an integer division: LLVM has no
    vector form of a 64-bit division by a constant on this hardware, so ``x // 3`` kept the
    Manning update loop scalar. With x = a·2³² + b (a < 2³¹, b < 2³²), x // 3 = (a // 3)·2³²
    + (r·2³² + b) // 3 with r = a − 3(a // 3); each quotient is the floor of (y + ½)/3 in
    double precision: y + ½ is exact (y < 2³⁴), the fraction of (y + ½)/3 is 1/6, 1/2 or
    5/6, and the rounding error of the product is below 2⁻¹⁸, so truncation gives the floor."""
    a = x >> 32
    b = x & 0xFFFFFFFF
    qa = np.int64((a + 0.5) * (1.0 / 3.0))
    y = ((a - 3 * qa) << 32) + b
    return (qa << 32) + np.int64((y + 0.5) * (1.0 / 3.0))


@njit(cache=True, inline="always", error_model="numpy")
def inverse_cube_root(h):
    """h^(-1/3) for a positive normal float64 h, to about 2 ulp (relative error ≤ 4.2e-16
    measured against 1/np.cbrt over 2·10⁶ values in [1e-12, 1e8], tests/unit/physics/
    test_elementary.py): a bit-level initial guess (3.4 %), three Newton steps
    r ← r (4 − h r³)/3 (quadratic: 3.4e-2 → 2e-3 → 8e-6 → 1e-10) and one third-order
    correction r (1 + ε/3 + 2ε²/9), ε = 1 − h r³ — multiplications only, and the bits
    divided by 3 with :func:`floor_third`, so that a loop calling it vectorises."""
    r = _from_bits(np.int64(_INVERSE_CUBE_ROOT_MAGIC) - floor_third(_bits(h)))
    for _ in range(3):
        r = r * (4.0 - h * r * r * r) * (1.0 / 3.0)
    eps = 1.0 - h * r * r * r
    return r * (1.0 + eps * (1.0 / 3.0 + eps * (2.0 / 9.0)))
