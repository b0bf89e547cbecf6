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
a± from ū_k ± w_L √(g cosζ H) over the pairs present on either side, with H = h^g + h^pf + h^m
the whole stack: for one medium it is the exact single-layer bound, so the two-phase kernels
reduce to the single-medium ones (tested), and tests/verification checks it against the
spectral radius of the numerically computed flux Jacobian.

w_L, the weight of layer L (grains, fluid, mixture: both mixture pairs share h^m) at a face,
makes the bound continuous in a vanishing layer (docs/numerics.md, "Vanishing layers"):
with H_L the layer's larger edge thickness at the face and T = min(h_min, max_L H_L),
w_L = min(1, H_L / T). A layer thicker than h_min, and the thickest layer at a face whose
layers are all thinner (a thin front), have w = 1: the unweighted bound. A film of thickness ε
next to a layer thicker than h_min has w = ε / h_min, so it adds only its own velocity
ū_k (which bounds its own flux: positivity) and O(ε) of the whole-stack sound speed; a
film at rest in a moving stack no longer widens a± by ū ∓ c.
"""

import math

import numpy as np
from numba import njit

from graflow.jit import borrowing_kernel
from graflow.numerics.boundary import NG, OUTFLOW, WALL
from graflow.numerics.reconstruction import desingularised_velocity
from graflow.numerics.rows import HF, HG, HS, HW
from graflow.numerics.single_layer import reconstruct, reconstruct_films
from graflow.numerics.well_balance import reconstruct_balanced

NPAIR = 4
GRAIN, FLUID, MIX_S, MIX_F = 0, 1, 2, 3


@borrowing_kernel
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


@borrowing_kernel
def reconstruct_stack(U, theta, UL, UR, u, zeroed, c0, c1, wb, var_idx, n_var, gs_c, gc_e, dx,
                      h_min, film_w):
    """Minmod-limited left/right edge values of every row (Eq. 104); each pair's edge
    momentum is then clipped so that its edge velocity lies within the velocities of the
    cell and its neighbours: :func:`graflow.numerics.single_layer.reconstruct` on the pair's
    rows (``u`` is scratch). The rows are passed as 1-D views, so that its loops vectorise as
    they do for one layer (indexing the 2-D arrays in place ran 4.5 times slower per pair).
    Only the cells [c0, c1) are reconstructed (1 ≤ c0, c1 ≤ cells − 1; the caller's range of
    cells next to a held thickness: the others' edges are not read). Returns the pairs
    present anywhere, bit p for pair p. An absent pair's edges are zeroed unless bit p of
    ``zeroed`` says they already are (see :func:`fluxes_stack`). ``wb``, ``var_idx`` and
    ``n_var`` are the bed's rest-profile coefficients
    (:func:`graflow.numerics.well_balance.bed_coefficients`); ``wb`` None on a bed of constant
    inclination, where the balanced branch is then not compiled (numba prunes a test of a
    ``None`` argument before typing). Where two layers or more are present somewhere, the
    clipping of the edge momenta and the curved-bed correction take each cell's film weight
    of the pair's layer (:func:`film_weights`, into the scratch ``film_w``) as
    :func:`graflow.numerics.single_layer.reconstruct_films` does: a vanishing film of one
    layer then changes its neighbours' edges by a vanishing amount, and a layer that is its
    cell's thickest keeps the single-layer edges."""
    n_tot = U.shape[1]
    mask = 0
    for p in range(NPAIR):
        for j in range(n_tot):
            if U[2 * p, j] > 0.0:
                mask |= 1 << p
                break
    layers = (mask & 1) + ((mask >> 1) & 1) + (1 if mask & 12 else 0)
    films = layers > 1
    for p in range(NPAIR):
        rh = 2 * p
        rq = rh + 1
        if not mask & (1 << p):  # a layer absent everywhere: zero edges (what the clipping gives)
            if not zeroed & (1 << p):
                for r in (rh, rq):
                    UL[r, :] = 0.0
                    UR[r, :] = 0.0
            continue
        if c1 > c0:  # views of the cells c0 − 1 … c1: their inner cells are c0 … c1 − 1
            a, b = c0 - 1, c1 + 1
            # the mixture's two pairs share the weight of h^m: the fluid pair reuses the
            # grain pair's (film_w is only read below, over the same cells)
            if films and not (p == MIX_F and mask & (1 << MIX_S)):
                film_weights(U, p, h_min, film_w, a, b)
            balanced = False
            if wb is not None:  # None: a plain bed (pruned at compile time)
                balanced = p == FLUID and n_var > 0
                if balanced:
                    # where ζ varies the fluid layer's edges are those of its rest profile
                    # at rest (graflow.numerics.well_balance; grains at rest are held by
                    # friction)
                    if films:
                        reconstruct_balanced(U[rh, a:b], U[rq, a:b], theta, wb[:, a:b],
                                             var_idx, n_var, a, gs_c[a:b], gc_e[a:], dx,
                                             False, UL[rh, a:b], UR[rh, a:b], UL[rq, a:b],
                                             UR[rq, a:b], u[a:b], film_w[a:b])
                    else:
                        reconstruct_balanced(U[rh, a:b], U[rq, a:b], theta, wb[:, a:b],
                                             var_idx, n_var, a, gs_c[a:b], gc_e[a:], dx,
                                             False, UL[rh, a:b], UR[rh, a:b], UL[rq, a:b],
                                             UR[rq, a:b], u[a:b])
            if not balanced:
                if films:
                    reconstruct_films(U[rh, a:b], U[rq, a:b], theta, UL[rh, a:b],
                                      UR[rh, a:b], UL[rq, a:b], UR[rq, a:b], u[a:b],
                                      film_w[a:b])
                else:
                    reconstruct(U[rh, a:b], U[rq, a:b], theta, UL[rh, a:b], UR[rh, a:b],
                                UL[rq, a:b], UR[rq, a:b], u[a:b])
    return mask


@borrowing_kernel
def film_weights(U, p, h_min, film_w, a, b):
    """The film weight of pair p's layer (grains, fluid, or the mixture's h^m for both its
    pairs) in the cells [a, b): x = ℓ/T, ℓ the layer's thickness and T = min(h_min, the
    cell's thickest layer); w = 2x²/(1 + x²) for x < 1 (as the velocity desingularisation
    2hq/(h² + T²)), else 1. A layer thicker than h_min, or the thickest of its cell, has
    w = 1; a film of thickness ε next to a thicker layer has w = O((ε/T)²) → 0."""
    for j in range(a, b):
        hg, hf = max(U[HG, j], 0.0), max(U[HF, j], 0.0)
        hm = max(U[HS, j], 0.0) + max(U[HW, j], 0.0)
        ell = hg if p == GRAIN else (hf if p == FLUID else hm)
        t = min(h_min, max(hg, max(hf, hm)))
        film_w[j] = 1.0 if ell >= t else 2.0 * ell * ell / (ell * ell + t * t)


# rows of the face scratch ``fx`` of :func:`fluxes_stack` (shape (N_FX, cells)): the one-sided
# speeds a⁺, a⁻, 1/(a⁺ − a⁻) (0 where a⁺ − a⁻ ≤ 1e-300), the sound speed √(g cosζ H) and the
# mixture thickness at the left (−) and right (+) edge of each face, each pair's edge
# velocities on either side, two 4-vectors for the wall faces, and in ZEROED[0] the pairs
# (bit p) whose rows of the edge values, of H and of these velocities are known to be zero
# (written by the caller, graflow.numerics.mixture_stepper._stage, after each evaluation:
# the pairs then absent; a fresh scratch holds 0, "none known")
AP, AM, INV, C_M, C_P, HMIX_M, HMIX_P, U_M, U_P, WALL_H, WALL_U = 0, 1, 2, 3, 4, 5, 6, 7, 11, 15, 16
ZEROED = 17
# and the weights w_L of the grain, fluid and mixture layers at each face (module docstring;
# written only where two layers or more are present somewhere)
W_G, W_F, W_M = 18, 19, 20  # at the − edge
W_G_P, W_F_P, W_M_P = 21, 22, 23  # at the + edge
N_FX = 24
LAYER_OF = (W_G, W_F, W_M, W_M)  # the weight row of each pair at the − edge (+ 3: + edge)


# The passes below run over the faces f = NG − 1 … f1 − 1 from a constant start and index
# their arrays at f only (the right edges come as views shifted by one cell): numba cannot
# prove a runtime start or offset non-negative, and its negative-index wraparound then keeps
# LLVM from vectorising (measured 4× slower).


@borrowing_kernel
def _face_totals(h0, h1, h2, h3, gc_e, f1, c, hmix):
    """√(g cosζ H) (H: the whole stack) and h^m at one edge of every face."""
    for f in range(NG - 1, f1):
        hs = max(h2[f], 0.0)
        total = max(h0[f], 0.0) + max(h1[f], 0.0) + hs + max(h3[f], 0.0)
        c[f] = math.sqrt(gc_e[f + 1] * total)
        hmix[f] = hs + max(h3[f], 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def layer_weight(h_layer, threshold, inv_threshold):
    """w_L = min(1, H_L / T) (module docstring), from 1/T: exactly 1 where H_L ≥ T, so also
    where T = 0 (nothing at the face: the product with 1/T = ∞ is not selected)."""
    return 1.0 if h_layer >= threshold else h_layer * inv_threshold


@njit(cache=True, inline="always", error_model="numpy")
def _edge_weight(h_face, t_face, inv_face, h_edge, t_edge, inv_edge):
    """min(w_face, w_edge) of one layer at one edge (:func:`_layer_weights`)."""
    return min(layer_weight(h_face, t_face, inv_face), layer_weight(h_edge, t_edge, inv_edge))


@borrowing_kernel
def _layer_weights(g_m, f_m, s_m, w_m, g_p, f_p, s_p, w_p, h_min, wg_m, wf_m, wm_m, wg_p,
                   wf_p, wm_p, f1):
    """The weights of the grain, fluid and mixture layers at either edge (− and +) of every
    face: w_L± = min(w_L, min(1, h_L±/T±)), w_L = min(1, H_L/T) the face's weight (H_L the
    layer's larger edge thickness, T = min(h_min, the thickest layer at the face)) and
    T± = min(h_min, the edge's thickest layer): a film on one edge only weighs what it holds
    there, a layer that is its edge's thickest keeps the face's weight."""
    for f in range(NG - 1, f1):
        g0, g1 = max(g_m[f], 0.0), max(g_p[f], 0.0)
        f0, f1_ = max(f_m[f], 0.0), max(f_p[f], 0.0)
        m0 = max(s_m[f], 0.0) + max(w_m[f], 0.0)
        m1 = max(s_p[f], 0.0) + max(w_p[f], 0.0)
        hg, hf, hmix = max(g0, g1), max(f0, f1_), max(m0, m1)
        t = min(h_min, max(hg, max(hf, hmix)))
        t0 = min(h_min, max(g0, max(f0, m0)))
        t1 = min(h_min, max(g1, max(f1_, m1)))
        inv, inv0, inv1 = 1.0 / t, 1.0 / t0, 1.0 / t1
        wg_m[f] = _edge_weight(hg, t, inv, g0, t0, inv0)
        wf_m[f] = _edge_weight(hf, t, inv, f0, t0, inv0)
        wm_m[f] = _edge_weight(hmix, t, inv, m0, t0, inv0)
        wg_p[f] = _edge_weight(hg, t, inv, g1, t1, inv1)
        wf_p[f] = _edge_weight(hf, t, inv, f1_, t1, inv1)
        wm_p[f] = _edge_weight(hmix, t, inv, m1, t1, inv1)


@borrowing_kernel
def _pair_speeds(hr, qr, hl, ql, c_m, c_p, w_m, w_p, weighted, h_min, u_m, u_p, ap, am, f1):
    """Edge velocities of one pair (desingularised; 0 where it is absent) and its share of the
    one-sided speeds: a⁺ = max(0, ū + w c over the pairs present), a⁻ = min(0, ū − w c)
    (w: the pair's layer weight, read only if ``weighted``; else 1, as where one layer is
    present: the products are skipped so that the single-layer bound is kept bit for bit)."""
    for f in range(NG - 1, f1):
        hm = max(hr[f], 0.0)
        hp = max(hl[f], 0.0)
        um = desingularised_velocity(hm, qr[f], h_min) if hm > 0.0 else 0.0
        up = desingularised_velocity(hp, ql[f], h_min) if hp > 0.0 else 0.0
        u_m[f] = um
        u_p[f] = up
        cm = w_m[f] * c_m[f] if weighted else c_m[f]
        cp = w_p[f] * c_p[f] if weighted else c_p[f]
        hi = max(um + cm if hm > 0.0 else 0.0, up + cp if hp > 0.0 else 0.0)
        lo = min(um - cm if hm > 0.0 else 0.0, up - cp if hp > 0.0 else 0.0)
        ap[f] = max(ap[f], hi)
        am[f] = min(am[f], lo)


@borrowing_kernel
def _pair_fluxes(hr, qr, hl, ql, u_m, u_p, hmix_m, hmix_p, mixture, static, joint, w_m, w_p,
                 gc_e, ap, am, inv, Hh, Hq, f1):
    """Central-upwind flux of one pair through every face (Kurganov, Noelle & Petrova 2001);
    pressure ½ g cosζ h² of a pure layer, ½ g cosζ h^m h_k of a mixture phase (Eqs. 46–47);
    ``static``: no numerical diffusion where both edge momenta are exactly zero, and with
    ``joint`` only where the partner phase's edge velocities ``w_m``, ``w_p`` are zero too
    (the mixture fluid: a mixture at rest on both sides of a face does not diffuse)."""
    for f in range(NG - 1, f1):
        hm = max(hr[f], 0.0)
        hp = max(hl[f], 0.0)
        um = u_m[f]
        up = u_p[f]
        qm = hm * um
        qp = hp * up
        half_gc = 0.5 * gc_e[f + 1]
        press_m = hmix_m[f] * hm if mixture else hm * hm
        press_p = hmix_p[f] * hp if mixture else hp * hp
        a_p = ap[f]
        a_m = am[f]
        diff = a_p * a_m
        if (static and qm == 0.0 and qp == 0.0
                and (not joint or (w_m[f] == 0.0 and w_p[f] == 0.0))):
            diff = 0.0
        flux_h = (a_p * qm - a_m * qp + diff * (hp - hm)) * inv[f]
        flux_q = (a_p * (qm * um + half_gc * press_m) - a_m * (qp * up + half_gc * press_p)
                  + diff * (qp - qm)) * inv[f]
        absent = hm == 0.0 and hp == 0.0  # no flux, exactly (also where 1/(a⁺ − a⁻) is 0)
        Hh[f] = 0.0 if absent else flux_h
        Hq[f] = 0.0 if absent else flux_q


@borrowing_kernel
def _face_weights(ap, am, speed, inv, f1):
    """The face speed bound max(a⁺, −a⁻) and 1/(a⁺ − a⁻) (0 where a⁺ − a⁻ ≤ 1e-300)."""
    for f in range(NG - 1, f1):
        denom = ap[f] - am[f]
        speed[f] = max(ap[f], -am[f])
        inv[f] = 1.0 / denom if denom > 1e-300 else 0.0


@borrowing_kernel
def _relative_flux(hw_m, hw_p, us_m, us_p, uw_m, uw_p, ap, am, inv, HR, f1):
    """(a⁺R⁻ − a⁻R⁺)/(a⁺ − a⁻) with R = h^m φ^f (ū^s − ū^f) at either edge."""
    for f in range(NG - 1, f1):
        r_m = max(hw_m[f], 0.0) * (us_m[f] - uw_m[f])
        r_p = max(hw_p[f], 0.0) * (us_p[f] - uw_p[f])
        HR[f] = (ap[f] * r_m - am[f] * r_p) * inv[f]


@borrowing_kernel
def _clear_outside(H, HR, speed, fx, present, zeroed, fa, fb):
    """Zero fluxes and speeds of the faces outside [fa, fb), and every face of a pair absent
    now whose rows are not zero already (bit p of ``zeroed``)."""
    ng = NG
    n = H.shape[1] - 2 * ng
    for r in range(2 * NPAIR):
        H[r, ng - 1:fa] = 0.0
        H[r, fb:ng + n] = 0.0
    HR[ng - 1:fa] = 0.0
    HR[fb:ng + n] = 0.0
    speed[ng - 1:fa] = 0.0
    speed[fb:ng + n] = 0.0
    for p in range(NPAIR):
        if not present & (1 << p) and not zeroed & (1 << p):
            fx[U_M + p, :] = 0.0
            fx[U_P + p, :] = 0.0
            H[2 * p, :] = 0.0
            H[2 * p + 1, :] = 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _inner_faces(UL, UR, gc_e, h_min, H, HR, speed, present, fx, weighted, fa, fb):
    """The central-upwind fluxes of the faces [fa, fb) (Eqs. 72–78): one pair of one-sided
    speeds a± per face from every present pair's velocity and the shared sound speed (with
    the layer weights where ``weighted``), then each pair's flux and the relative flux R of
    the mixture fluid; each quantity in a pass over the faces (vectorised loops)."""
    ng = NG
    # views shifted by s: their index NG − 1 is face fa; the right edge of face f is
    # UL[:, f + 1] and its g cosζ gc_e[f + 1]
    s = fa - (ng - 1)
    f1 = fb - s
    ap, am, inv = fx[AP, s:], fx[AM, s:], fx[INV, s:]
    _face_totals(UR[HG, s:], UR[HF, s:], UR[HS, s:], UR[HW, s:], gc_e[s:], f1, fx[C_M, s:],
                 fx[HMIX_M, s:])
    _face_totals(UL[HG, s + 1:], UL[HF, s + 1:], UL[HS, s + 1:], UL[HW, s + 1:], gc_e[s:], f1,
                 fx[C_P, s:], fx[HMIX_P, s:])
    fx[AP, fa:fb] = 0.0
    fx[AM, fa:fb] = 0.0
    if weighted:
        _layer_weights(UR[HG, s:], UR[HF, s:], UR[HS, s:], UR[HW, s:], UL[HG, s + 1:],
                       UL[HF, s + 1:], UL[HS, s + 1:], UL[HW, s + 1:], h_min, fx[W_G, s:],
                       fx[W_F, s:], fx[W_M, s:], fx[W_G_P, s:], fx[W_F_P, s:], fx[W_M_P, s:],
                       f1)
    for p in range(NPAIR):
        if present & (1 << p):
            _pair_speeds(UR[2 * p, s:], UR[2 * p + 1, s:], UL[2 * p, s + 1:],
                         UL[2 * p + 1, s + 1:], fx[C_M, s:], fx[C_P, s:],
                         fx[LAYER_OF[p], s:], fx[LAYER_OF[p] + 3, s:], weighted, h_min,
                         fx[U_M + p, s:],
                         fx[U_P + p, s:], ap, am, f1)
    _face_weights(ap, am, speed[s:], inv, f1)
    for p in range(NPAIR):
        if present & (1 << p):
            _pair_fluxes(UR[2 * p, s:], UR[2 * p + 1, s:], UL[2 * p, s + 1:],
                         UL[2 * p + 1, s + 1:], fx[U_M + p, s:], fx[U_P + p, s:],
                         fx[HMIX_M, s:], fx[HMIX_P, s:], p >= MIX_S,
                         p == GRAIN or p >= MIX_S, p == MIX_F, fx[U_M + MIX_S, s:],
                         fx[U_P + MIX_S, s:], gc_e[s:], ap, am, inv, H[2 * p, s:],
                         H[2 * p + 1, s:], f1)
    _relative_flux(UR[2 * MIX_F, s:], UL[2 * MIX_F, s + 1:], fx[U_M + MIX_S, s:],
                   fx[U_P + MIX_S, s:], fx[U_M + MIX_F, s:], fx[U_P + MIX_F, s:], ap, am,
                   inv, HR[s:], f1)


@borrowing_kernel
def _wall_face(E, j, f, sign, gc, h_min, weighted, H, HR, speed, hp_, up_):
    """The flux of the wall face f whose inner edge is E[:, j] (its mirror the same
    thicknesses, the normal velocity reversed, ``sign``): no mass, the momentum flux of the
    edge's pressure and a wall speed a = max |ū| + w c over the pairs present."""
    total = 0.0
    for p in range(NPAIR):
        hp = max(E[2 * p, j], 0.0)
        total += hp
        up_[p] = desingularised_velocity(hp, sign * E[2 * p + 1, j], h_min)
        hp_[p] = hp
    c = math.sqrt(gc * total)
    hm = hp_[MIX_S] + hp_[MIX_F]
    # the layer weights of the inner edge (its mirror has the same thicknesses); a is
    # max |ū| + c over the pairs present where one layer is, bit for bit
    threshold = min(h_min, max(hp_[GRAIN], max(hp_[FLUID], hm)))
    inv = 1.0 / threshold if threshold > 0.0 else 0.0
    a = 0.0
    for p in range(NPAIR):
        h_layer = hp_[p] if p < MIX_S else hm
        w = layer_weight(h_layer, threshold, inv) if weighted else 1.0
        if hp_[p] > 0.0:
            a = max(a, abs(up_[p]) + w * c)
    HR[f] = 0.0
    for p in range(NPAIR):
        press = hp_[p] * hp_[p] if p < MIX_S else hm * hp_[p]
        q = hp_[p] * up_[p]
        H[2 * p, f] = 0.0
        H[2 * p + 1, f] = q * up_[p] + 0.5 * gc * press + a * q
    speed[f] = a


@borrowing_kernel
def fluxes_stack(UL, UR, gc_e, h_min, left, right, H, HR, speed, present, fx, zeroed, fa, fb):
    """Central-upwind fluxes of all rows through the faces of the interior cells with one
    pair of one-sided speeds per face (Kurganov, Noelle & Petrova 2001). Grains (pairs 0 and
    2) whose edge momenta are both exactly zero get no numerical diffusion (static faces);
    so does the mixture fluid (pair 3) where its and the mixture grains' edge momenta are all
    zero (a mixture at rest does not leak its pore fluid: docs/two-phase.md, Section 4).
    Wall faces carry no mass. ``HR`` receives the upwind-weighted relative flux
    R = h^m φ^f (ū^s − ū^f) of the mixture fluid (Eqs. 75, 78), (a⁺R⁻ − a⁻R⁺)/(a⁺ − a⁻): the
    mixture-volume flux minus the grain-advected one without their common diffusion, so
    that with the mass transfer the mixture surface moves with its grains
    (Eqs. 72, 76). ``present``: bit p set where pair p is present somewhere (from
    :func:`reconstruct_stack`; an absent pair's rows of H are 0, and are not written again
    where bit p of ``zeroed`` says they already are). ``fx``: scratch (rows above).
    Only the faces [fa, fb) ⊂ [NG − 1, NG + n) are computed, the caller's range of faces
    next to a held thickness; the others get zero fluxes and speeds (what an empty pair of
    edges gives). Each quantity is computed in a pass over the faces on 1-D rows, so that
    the loops vectorise (about twice as fast as the face-by-face loop over the 2-D arrays).
    Where two layers or more are present somewhere, each pair's share of the sound speed in
    a± (and in the wall-face speed) carries its layer weight w_L (module docstring), so that
    a film thinner than h_min next to a thicker layer adds only its own velocity and O(ε)."""
    ng = NG
    n = UL.shape[1] - 2 * ng
    # two layers or more somewhere: the layer weights act (else every weight is 1)
    layers = (present & 1) + ((present >> 1) & 1) + (1 if present & 12 else 0)
    weighted = layers > 1
    _clear_outside(H, HR, speed, fx, present, zeroed, fa, fb)
    if fb > fa:
        _inner_faces(UL, UR, gc_e, h_min, H, HR, speed, present, fx, weighted, fa, fb)
    for end in range(2):
        code = left if end == 0 else right
        if code != WALL:
            continue
        f = ng - 1 if end == 0 else ng + n - 1
        if f < fa or f >= fb:
            continue  # an empty wall cell: no flux (zeroed above)
        if end == 0:  # the cell index as an int64 variable, as at the right wall: a
            # literal would compile _wall_face a second time (docs/contributing.md)
            _wall_face(UL, np.int64(ng), f, -1.0, gc_e[f + 1], h_min, weighted, H, HR, speed,
                       fx[WALL_H], fx[WALL_U])
        else:
            _wall_face(UR, f, f, 1.0, gc_e[f + 1], h_min, weighted, H, HR, speed,
                       fx[WALL_H], fx[WALL_U])
