"""Ghost-cell boundary conditions for one (h, q) layer.

Codes (shared with :mod:`graflow.grid`): 0 = wall, 1 = outflow (zero gradient), 2 = periodic.
``NG`` (2) ghost cells sit at each end of every state array.

At a wall q is mirrored with its sign flipped, and h is continued as a surface at rest would
be, h_ghost = max(h_mirror + offset, 0) with offset = ∓(2k + 1) Δx tanζ_end (zero on a level
bed): the limiter in the last cell then sees a fluid at rest on a slope as linear, so it stays
at rest. The wall face itself carries no mass whatever the ghosts hold
(:func:`graflow.numerics.single_layer.fluxes`).
"""

from graflow.jit import borrowing_kernel

WALL, OUTFLOW, PERIODIC = 0, 1, 2
# ghost cells at each end: a compile-time constant of the single-layer kernels, so that LLVM
# knows every loop index is in bounds and vectorises the flux and update loops (as a runtime
# argument it kept them scalar: 41 → 24 ns per cell-step measured on the Stoker dam break)
NG = 2
BOUNDARY_CODES = {"wall": WALL, "outflow": OUTFLOW, "periodic": PERIODIC}


@borrowing_kernel
def fill_ghosts(h, q, left, right, off_left, off_right):
    """Fill the ``NG`` ghost cells at both ends of ``h`` and ``q`` in place.

    ``off_left[k]`` / ``off_right[k]`` are the wall offsets of the k-th ghost from the wall.
    """
    ng = NG
    n_tot = h.shape[0]
    n = n_tot - 2 * ng
    for k in range(ng):
        g = ng - 1 - k
        if left == WALL:
            m = ng + k
            h[g] = max(h[m] + off_left[k], 0.0)
            q[g] = -q[m]
        elif left == OUTFLOW:
            h[g] = h[ng]
            q[g] = q[ng]
        else:
            m = ng + n - 1 - k
            h[g] = h[m]
            q[g] = q[m]
        g = ng + n + k
        if right == WALL:
            m = ng + n - 1 - k
            h[g] = max(h[m] + off_right[k], 0.0)
            q[g] = -q[m]
        elif right == OUTFLOW:
            h[g] = h[ng + n - 1]
            q[g] = q[ng + n - 1]
        else:
            m = ng + k
            h[g] = h[m]
            q[g] = q[m]
