"""Central-upwind kernels for the stacked state of the two-phase model: four (h, q) pairs per
cell sharing one set of local speeds.

Pairs (row ``2p`` holds the thickness-like variable, ``2p + 1`` its momentum; all per unit
intrinsic density and, for the grain layer, per unit φ^g):

=====  ==================  =========================  ===============  =========
pair   layer               h-like                     momentum         equations
=====  ==================  =========================  ===============  =========
0      pure-grain layer    h^g                        h^g ū^g          42, 45
1      pure-fluid layer    h^pf                       h^pf ū^pf        51, 54
2      mixture grains      h^m φ^s                    h^m φ^s ū^s      43/53, 46/56
3      mixture fluid       h^m φ^f                    h^m φ^f ū^f      44/52, 47/55
=====  ==================  =========================  ===============  =========

Fluxes: ``(q, q ū + ½ g cosζ h^g²)`` for the pure layers and ``(q, q ū + ½ g cosζ h^m h_k)``
for the mixture phases (½ g cosζ (h^m)² φ^k, Eqs. 46–47). The speed bound at a face is
a± from ū_k ± √(g cosζ H) over the pairs present on either side, with H = h^g + h^pf + h^m
the whole stack: for one medium it is the exact single-layer bound, so the two-phase kernels
reduce to the single-medium ones (tested), and tests/verification checks it against the
spectral radius of the numerically computed flux Jacobian.
"""

import math

from numba import njit

from graflow.numerics.boundary import NG, OUTFLOW, WALL
from graflow.numerics.reconstruction import desingularised_velocity, limited_difference

NPAIR = 4
GRAIN, FLUID, MIX_S, MIX_F = 0, 1, 2, 3


@njit(cache=True, error_model="numpy")
def fill_ghosts_stack(U, left, right, off_left, off_right):
    """Ghost cells of every pair (see :func:`graflow.numerics.boundary.fill_ghosts`); at a wall
    each thickness is continued by its share h_k/H of the at-rest offset of the whole stack."""
    ng = NG
    n_tot = U.shape[1]
    n = n_tot - 2 * ng
    for k in range(ng):
        for end in range(2):
            code = left if end == 0 else right
            g = ng - 1 - k if end == 0 else ng + n + k
            if code == WALL:
                m = ng + k if end == 0 else ng + n - 1 - k
                off = off_left[k] if end == 0 else off_right[k]
                total = 0.0
                for p in range(NPAIR):
                    total += U[2 * p, m]
                for p in range(NPAIR):
                    hk = U[2 * p, m]
                    U[2 * p, g] = max(hk + off * (hk / total), 0.0) if total > 0.0 else 0.0
                    U[2 * p + 1, g] = -U[2 * p + 1, m]
            elif code == OUTFLOW:
                m = ng if end == 0 else ng + n - 1
                for r in range(2 * NPAIR):
                    U[r, g] = U[r, m]
            else:
                m = ng + n - 1 - k if end == 0 else ng + k
                for r in range(2 * NPAIR):
                    U[r, g] = U[r, m]


@njit(cache=True, error_model="numpy")
def reconstruct_stack(U, theta, UL, UR, u):
    """Minmod-limited left/right edge values of every row (Eq. 104); each pair's edge
    momentum is then clipped so that its edge velocity lies within the velocities of the
    cell and its neighbours, as :func:`graflow.numerics.single_layer.reconstruct` does
    (``u`` is scratch)."""
    n_tot = U.shape[1]
    for p in range(NPAIR):
        rh = 2 * p
        rq = rh + 1
        present = False
        for j in range(n_tot):
            if U[rh, j] > 0.0:
                present = True
                break
        if not present:  # a layer absent everywhere: zero edges (what the clipping gives)
            for j in range(n_tot):
                UL[rh, j] = 0.0
                UR[rh, j] = 0.0
                UL[rq, j] = 0.0
                UR[rq, j] = 0.0
            continue
        for j in range(n_tot):
            hj = U[rh, j]
            u[j] = U[rq, j] / hj if hj > 0.0 else 0.0
        for j in range(1, n_tot - 1):
            dh = 0.5 * limited_difference(U[rh, j - 1], U[rh, j], U[rh, j + 1], theta)
            dq = 0.5 * limited_difference(U[rq, j - 1], U[rq, j], U[rq, j + 1], theta)
            lo = min(min(u[j - 1], u[j]), u[j + 1])
            hi = max(max(u[j - 1], u[j]), u[j + 1])
            h_l = U[rh, j] - dh
            h_r = U[rh, j] + dh
            UL[rh, j] = h_l
            UR[rh, j] = h_r
            UL[rq, j] = min(max(U[rq, j] - dq, h_l * lo), h_l * hi)
            UR[rq, j] = min(max(U[rq, j] + dq, h_r * lo), h_r * hi)


@njit(cache=True, inline="always", error_model="numpy")
def _edge(E, j, h_min, gc, h, u, F):
    """Edge thicknesses, desingularised velocities and physical fluxes of the four pairs at
    one edge state ``E[:, j]``; returns (max ū + c, min ū − c, present?)."""
    total = 0.0
    for p in range(NPAIR):
        hp = max(E[2 * p, j], 0.0)
        h[p] = hp
        total += hp
        # an absent pair has u = 0 (what the desingularisation gives at h = 0), no division
        u[p] = desingularised_velocity(hp, E[2 * p + 1, j], h_min) if hp > 0.0 else 0.0
    hm = h[MIX_S] + h[MIX_F]
    c = math.sqrt(gc * total)
    hi = -1e300
    lo = 1e300
    for p in range(NPAIR):
        q = h[p] * u[p]
        press = h[p] * h[p] if p < MIX_S else hm * h[p]
        F[2 * p] = q
        F[2 * p + 1] = q * u[p] + 0.5 * gc * press
        if h[p] > 0.0:
            hi = max(hi, u[p] + c)
            lo = min(lo, u[p] - c)
    return hi, lo, total > 0.0


@njit(cache=True, error_model="numpy")
def fluxes_stack(UL, UR, gc_e, h_min, left, right, H, HR, speed, hm_, um_, Fm, hp_, up_,
                 Fp):
    """Central-upwind fluxes of all rows through the faces of the interior cells with one
    pair of one-sided speeds per face (Kurganov, Noelle & Petrova 2001). Grains (pairs 0 and
    2) whose edge momenta are both exactly zero get no numerical diffusion (static faces).
    Wall faces carry no mass. ``HR`` receives the upwind-weighted relative flux
    R = h^m φ^f (ū^s − ū^f) of the mixture fluid (Eqs. 75, 78), (a⁺R⁻ − a⁻R⁺)/(a⁺ − a⁻): the
    mixture-volume flux minus the grain-advected one without their common diffusion, so
    that with the mass transfer the mixture surface moves with its grains
    (Eqs. 72, 76). ``hm_ … Fp`` are scratch vectors (4, 4, 8, 4, 4, 8)."""
    ng = NG
    n = UL.shape[1] - 2 * ng
    for f in range(ng - 1, ng + n):
        gc = gc_e[f + 1]
        hi_m, lo_m, wet_m = _edge(UR, f, h_min, gc, hm_, um_, Fm)
        hi_p, lo_p, wet_p = _edge(UL, f + 1, h_min, gc, hp_, up_, Fp)
        ap = 0.0
        am = 0.0
        if wet_m:
            ap = max(ap, hi_m)
            am = min(am, lo_m)
        if wet_p:
            ap = max(ap, hi_p)
            am = min(am, lo_p)
        denom = ap - am
        speed[f] = max(ap, -am)
        if denom <= 1e-300:
            for r in range(2 * NPAIR):
                H[r, f] = 0.0
            HR[f] = 0.0
            continue
        inv = 1.0 / denom
        r_m = hm_[MIX_F] * (um_[MIX_S] - um_[MIX_F])
        r_p = hp_[MIX_F] * (up_[MIX_S] - up_[MIX_F])
        HR[f] = (ap * r_m - am * r_p) * inv
        for p in range(NPAIR):
            if hm_[p] == 0.0 and hp_[p] == 0.0:  # absent on both sides: no flux (exactly)
                H[2 * p, f] = 0.0
                H[2 * p + 1, f] = 0.0
                continue
            qm = hm_[p] * um_[p]
            qp = hp_[p] * up_[p]
            diff = ap * am
            if (p == GRAIN or p == MIX_S) and qm == 0.0 and qp == 0.0:
                diff = 0.0
            H[2 * p, f] = (ap * Fm[2 * p] - am * Fp[2 * p] + diff * (hp_[p] - hm_[p])) * inv
            H[2 * p + 1, f] = (ap * Fm[2 * p + 1] - am * Fp[2 * p + 1]
                               + diff * (qp - qm)) * inv
    for end in range(2):
        code = left if end == 0 else right
        if code != WALL:
            continue
        f = ng - 1 if end == 0 else ng + n - 1
        j = ng if end == 0 else f
        E = UL if end == 0 else UR
        sign = -1.0 if end == 0 else 1.0
        gc = gc_e[f + 1]
        total = 0.0
        umax = 0.0
        for p in range(NPAIR):
            total += max(E[2 * p, j], 0.0)
        for p in range(NPAIR):
            hp = max(E[2 * p, j], 0.0)
            up_[p] = desingularised_velocity(hp, sign * E[2 * p + 1, j], h_min)
            hp_[p] = hp
            if hp > 0.0:
                umax = max(umax, abs(up_[p]))
        a = umax + math.sqrt(gc * total)
        hm = hp_[MIX_S] + hp_[MIX_F]
        HR[f] = 0.0
        for p in range(NPAIR):
            press = hp_[p] * hp_[p] if p < MIX_S else hm * hp_[p]
            q = hp_[p] * up_[p]
            H[2 * p, f] = 0.0
            H[2 * p + 1, f] = q * up_[p] + 0.5 * gc * press + a * q
        speed[f] = a
