"""Elementary functions for the closures, written so that numba inlines them.

:func:`inverse_cube_root` replaces ``1/np.cbrt(h)`` in Manning's coefficient
(:func:`graflow.physics.friction.manning_coefficient`): numba calls libm's ``cbrt``, and that
call, in the middle of an update loop that keeps many values live, cost 9 ns per cell-update
of the pure-fluid path (27.7 → 18.6 ns with the coefficient's cube root removed; 2-core
development machine, workflows/benchmark_paths.py scene). The inlined form has no call and
no division, not even an integer one in its initial guess, so that the Manning update loop
vectorises.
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
def inverse_cube_root(h):
    """h^(-1/3) for a positive normal float64 h, to about 2 ulp (relative error ≤ 4.5e-16
    against 1/np.cbrt, ≤ 2.7e-16 against the cube root in extended precision, over 2·10⁶
    values in [1e-12, 1e8]: tests/unit/physics/test_elementary.py).

    A bit-level initial guess r (3.4 %), then two steps of the series
    r ← r (1 − ε)^(-1/3) = r (1 + ε/3 + 2ε²/9 + 14ε³/81 + 35ε⁴/243 + …), ε = 1 − h r³, cut
    after ε⁴ (|ε| ≤ 0.107 → 4.8e-6) and after ε² (→ 2e-17, below the rounding of the last
    step). Multiplications and additions only: 26 operations, bit conversions included,
    against 39 for the bit-exact division by 3, three Newton steps and third-order correction
    it replaced (2026-12-24: 0.46 against 0.92 ns per value in a loop; the Manning update
    0.88–0.90 of its time, docs/numerics.md). The guess divides the bits by 3 in double
    precision: the 64-bit integer is rounded to 53 bits first, which moves the guess by
    about 1e-13 of itself, nothing against its 3.4 %."""
    r = _from_bits(np.int64(_INVERSE_CUBE_ROOT_MAGIC)
                   - np.int64(np.float64(_bits(h)) * (1.0 / 3.0)))
    eps = 1.0 - h * r * r * r
    r = r * (1.0 + eps * (1.0 / 3.0 + eps * (2.0 / 9.0 + eps * (14.0 / 81.0
                                                                + eps * (35.0 / 243.0)))))
    eps = 1.0 - h * r * r * r
    return r * (1.0 + eps * (1.0 / 3.0 + eps * (2.0 / 9.0)))
