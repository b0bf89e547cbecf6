"""Rest states on any bed: the equilibrium-corrected reconstruction of h, the wet/dry
shoreline cells, and the draining time step (docs/stability.md, "Well-balanced on any bed").

The model's rest state (u = 0, so the curvature term κ u² vanishes too) is
∂x(½ g cosζ h²) = g sinζ h. With m = √(g cosζ) h this is m ∂x m = (g sinζ/√(g cosζ)) m, so

    m − B = E (constant),   B(x) = ∫ g sinζ / √(g cosζ) dx,

and h = (E + B)/√(g cosζ): linear in x only where ζ is constant, which is why reconstructing
h is exactly balanced on a constant slope but not where ζ varies (arcs, table beds).

**Discrete rest state.** With ρ_f = 1/√(g cosζ) at the faces (``grid.gc_e``), the mean
ρ̄_j = ½(ρ_{j−1/2} + ρ_{j+1/2}) and the per-cell increment Δ_j = Δx g sinζ_j ρ̄_j of B (the
point value ``grid.gs_c``, unchanged), a cell at rest holds h_j = ρ̄_j (E + B̄_j), with
B̄_{j+1} − B̄_j = ½(Δ_j + Δ_{j+1}); its edges are h_{j±1/2} = ρ_{j±1/2}(E + B̄_j ± Δ_j/2),
continuous across every face. Then the face pressures ½ g cosζ_f h_f² = ½ (E + B_f)² differ
across cell j by (E + B̄_j) Δ_j = g sinζ_j h_j Δx: exactly the existing source term. The
flux and the source (and so the two-phase gravity lines) are untouched; only the
reconstruction has to deliver those edges at rest.

**Equilibrium-corrected reconstruction.** The local rest profile through cell j is affine
in h_j: at the neighbours h^eq_{j±1} = h_j + c_j ± s_j, at the faces
h^eq_{j±1/2} = h_j ± s_j/2 + N^±_j, with c_j, s_j, N^±_j affine in h_j (coefficients from the
bed only: :func:`bed_coefficients`). The limiter sees the neighbours minus the curvature
part c_j: Δx h_x = minmod(θ(h_j − h_{j−1} + c_j), ½(h_{j+1} − h_{j−1}), θ(h_{j+1} − h_j − c_j))
(Eq. 104 otherwise), and the edges get N^±_j added. At rest the shifted values are linear
with slope s_j, so the edges are the rest edges. Where ζ is constant over the stencil
c_j = N^±_j = 0 exactly and the plain h-reconstruction is kept bit for bit, so the accuracy
of h- rather than surface-reconstruction on steep slopes (docs/numerics.md) is kept; the
corrected edges are computed only over the cells from the first to the last where ζ varies.
The correction is applied where the cell and both neighbours hold a thickness, both
corrected edges are ≥ 0 and their mean (h_j + O(Δx² ζ' tanζ)) is within h_j/8 of h_j (at
Cr ≤ 0.4 the forward-Euler stage stays positive, Kurganov & Petrova 2007); elsewhere the
plain edges stay.

**Shorelines (fluid only: grains at rest are held by the stopping rule).** A cell on a
slope whose uphill neighbour is dry is a shoreline cell. If it holds less than t Δx/2
(t = |g sinζ_j| / g cosζ at its downhill face: the rest slope of h) the shoreline lies
inside it and, as Bollermann, Chen, Kurganov & Noelle (2013) do for partially flooded
cells, it is reconstructed as a lake at rest over its wet part: uphill edge 0, downhill edge
√(2 t Δx h_j) (the mass of a triangle of slope t). Its momentum balance is then exact:
½ g cosζ_f (2 t Δx h_j) / Δx = g sinζ_j h_j. Otherwise, and in the cell downhill of a
shoreline cell, the deviation from the local rest profile is limited instead of h (the
surface-type reconstruction of Kurganov & Petrova 2007, whose minmod sees the rest state of
the wet side as flat), with their positivity fix if an edge goes negative. Downhill fronts
(the dry side lower) keep the h-reconstruction: that is where it matters (a thin front on a
steep slope runs freely).

**Draining time step** (Bollermann, Noelle & Lukáčová 2011; BCKN 2013; Chertock et al.
2015). The shoreline edge √(2 t Δx h_j) exceeds 2 h_j, so the forward-Euler positivity
argument (edges averaging to h_j) no longer holds there. Each cell's outgoing mass flux
may act for at most Δt_drain,j = Δx h_j / (max(H_{j+1/2}, 0) + max(−H_{j−1/2}, 0)) of the
stage: the fluxes (mass and momentum) of a face are scaled by min(Δt, Δt_drain)/Δt of the
cell they leave, so no cell loses more than it holds. A rest state has no mass flux and is
not touched.
"""

import math

import numpy as np
from numba import njit

from graflow.jit import borrowing_kernel
from graflow.numerics.boundary import NG
from graflow.numerics.reconstruction import limited_difference
from graflow.numerics.single_layer import reconstruct, reconstruct_films

# rows of the bed coefficients (cell arrays, ghosts included): c = A_C h + B_C (curvature part
# of the rest profile at the neighbours), s = A_S h + B_S (its slope per cell), the face
# corrections N⁻ = A_L h + B_L (left edge), N⁺ = A_R h + B_R (right edge)
A_C, B_C, A_S, B_S, A_L, B_L, A_R, B_R = range(8)
N_WB = 8
# a correction whose edges' mean departs from h by more than h/8 is not applied: at Cr ≤ 0.4
# the forward-Euler stage then stays positive (it needs a mean ≤ h/(2 Cr) = 1.25 h)
MEAN_MARGIN = 0.125


def is_plain_bed(gs_c, gc_e, fluid) -> bool:
    """Whether :func:`bed_coefficients` finds no cell where ζ varies and the reconstruction
    balances no shoreline (``n_var == 0`` and not ``sloped and fluid``): ζ constant over
    every cell and face, and horizontal or ``fluid`` false (a medium with static faces, or
    a periodic domain). The same scan in numpy, for the binding
    (:class:`graflow.numerics.records.PlainBed`); tests/unit/test_plain_bed.py checks that
    the two agree."""
    gs_c = np.asarray(gs_c)
    gc_e = np.asarray(gc_e)
    constant_bed = bool(np.all(gs_c == gs_c[0]) and np.all(gc_e == gc_e[0]))
    sloped = bool(np.any(gs_c != 0.0))
    return constant_bed and not (sloped and fluid)


@borrowing_kernel
def bed_coefficients(gs_c, gc_e, dx, shore, wb, var_idx):
    """Fill ``wb`` (N_WB × cells) with the coefficients of the local rest profile of every
    cell that has two neighbours, and ``var_idx`` with the cells (ghosts included) where ζ
    varies over the stencil (the corrections are not exactly zero); returns
    ``(n_var, sloped)``: their number and whether any cell is inclined. A constant bed is
    found by a scan and costs nothing more (``wb`` is then only written when ``shore``
    asks for the rest slopes), so that a run cut into many short ``advance`` calls (frequent
    output) does not pay the square roots each time."""
    n_tot = gs_c.shape[0]
    n_var = 0
    sloped = False
    constant_bed = True
    for j in range(n_tot):
        sloped |= gs_c[j] != 0.0
        constant_bed &= (gs_c[j] == gs_c[0]) & (gc_e[j] == gc_e[0])
    constant_bed &= gc_e[n_tot] == gc_e[0]
    if constant_bed:
        if shore and sloped:
            wb[:, :] = 0.0
            rb = 1.0 / math.sqrt(gc_e[0])
            wb[B_S, :] = dx * gs_c[0] * rb * rb  # the rest slope t Δx of h
        return n_var, sloped
    wb[:, :] = 0.0
    for j in range(1, n_tot - 1):
        rl = 1.0 / math.sqrt(gc_e[j])
        rr = 1.0 / math.sqrt(gc_e[j + 1])
        rb = 0.5 * (rl + rr)
        rbm = 0.5 * (1.0 / math.sqrt(gc_e[j - 1]) + rl)
        rbp = 0.5 * (rr + 1.0 / math.sqrt(gc_e[j + 2]))
        d = dx * gs_c[j] * rb
        dm = dx * gs_c[j - 1] * rbm
        dp = dx * gs_c[j + 1] * rbp
        w = 1.0 / rb
        # h^eq_{j+1} = ap h + cp, h^eq_{j−1} = am h + cm (the rest state through cell j)
        ap, cp = w * rbp, 0.5 * (d + dp) * rbp
        am, cm = w * rbm, -0.5 * (d + dm) * rbm
        a_s, b_s = 0.5 * (ap - am), 0.5 * (cp - cm)
        wb[A_S, j] = a_s
        wb[B_S, j] = b_s
        constant = (gc_e[j - 1] == gc_e[j] and gc_e[j] == gc_e[j + 1]
                    and gc_e[j + 1] == gc_e[j + 2] and gs_c[j - 1] == gs_c[j]
                    and gs_c[j] == gs_c[j + 1])
        if constant:
            continue  # a linear rest profile: the plain reconstruction is exact
        var_idx[n_var] = j
        n_var += 1
        wb[A_C, j] = 0.5 * (ap + am) - 1.0
        wb[B_C, j] = 0.5 * (cp + cm)
        # h^eq_{j+1/2} = (w h + d/2) rr, h^eq_{j−1/2} = (w h − d/2) rl
        wb[A_R, j] = w * rr - 1.0 - 0.5 * a_s
        wb[B_R, j] = 0.5 * d * rr - 0.5 * b_s
        wb[A_L, j] = w * rl - 1.0 + 0.5 * a_s
        wb[B_L, j] = -0.5 * d * rl + 0.5 * b_s
    return n_var, sloped


@njit(cache=True, inline="always", error_model="numpy")
def _clip_momentum(q, dq, he, lo, hi):
    return min(max(q + dq, he * lo), he * hi)


@njit(cache=True, inline="always", error_model="numpy")
def _edge_momenta(q_m, q_j, q_p, u_m, u_j, u_p, theta, h_l, h_r):
    """Edge momenta of a cell with edges h_l, h_r, clipped as in
    :func:`graflow.numerics.single_layer.reconstruct` (scalars only: helpers taking arrays
    cost ~150 ns a call in reference counting, measured)."""
    dq = 0.5 * limited_difference(q_m, q_j, q_p, theta)
    lo = min(min(u_m, u_j), u_p)
    hi = max(max(u_m, u_j), u_p)
    return (_clip_momentum(q_j, -dq, h_l, lo, hi), _clip_momentum(q_j, dq, h_r, lo, hi))


@njit(cache=True, inline="always", error_model="numpy")
def _curved_edges(h_m, h_j, h_p, theta, a_c, b_c, a_l, b_l, a_r, b_r):
    """(apply, h_l, h_r): the equilibrium-corrected edges of a cell (module notes) and
    whether they apply (a wet stencil, edges ≥ 0, their mean within MEAN_MARGIN of h)."""
    c = a_c * h_j + b_c
    dc = 0.5 * limited_difference(h_m - c, h_j, h_p - c, theta)
    h_l = h_j - dc + (a_l * h_j + b_l)
    h_r = h_j + dc + (a_r * h_j + b_r)
    ok = ((h_m > 0.0) & (h_p > 0.0) & (h_j > 0.0) & (h_l >= 0.0) & (h_r >= 0.0)
          & (abs(0.5 * (h_l + h_r) - h_j) <= MEAN_MARGIN * h_j))
    return ok, h_l, h_r


@borrowing_kernel
def _curved_span(h, q, u, a_c, b_c, a_l, b_l, a_r, b_r, theta, hl, hr, ql, qr, m, film_w):
    """Equilibrium-corrected edges of m consecutive cells (views: cell k of the edge and
    coefficient rows is entry k + 1 of h, q, u), where they apply; the plain edges
    elsewhere stay. With ``film_w`` (the two-phase path, two layers or more present: the
    cells' film weights of single_layer.reconstruct_films, views as h) the correction is
    weighed by the smaller weight of the two neighbours instead of being switched on by any
    thickness there: a vanishing film next to the cell then changes its edges by a
    vanishing amount."""
    for k in range(m):
        ok, h_l, h_r = _curved_edges(h[k], h[k + 1], h[k + 2], theta, a_c[k], b_c[k],
                                     a_l[k], b_l[k], a_r[k], b_r[k])
        q_l, q_r = _edge_momenta(q[k], q[k + 1], q[k + 2], u[k], u[k + 1], u[k + 2], theta,
                                 h_l, h_r)
        if film_w is not None:
            f = min(film_w[k], film_w[k + 2])
            if f < 1.0 and ok:
                h_l = hl[k] + f * (h_l - hl[k])
                h_r = hr[k] + f * (h_r - hr[k])
                q_l = ql[k] + f * (q_l - ql[k])
                q_r = qr[k] + f * (q_r - qr[k])
        hl[k] = h_l if ok else hl[k]
        hr[k] = h_r if ok else hr[k]
        ql[k] = q_l if ok else ql[k]
        qr[k] = q_r if ok else qr[k]


@borrowing_kernel
def reconstruct_balanced(h, q, theta, wb, var_idx, n_var, offset, gs_c, gc_e, dx, shore,
                         hl, hr, ql, qr, u, film_w=None):
    """:func:`graflow.numerics.single_layer.reconstruct`, then the equilibrium-corrected
    edges of the cells where ζ varies (``var_idx[:n_var]``, indices of the full arrays; the
    arrays passed here are views starting at ``offset``) and, with ``shore`` (a fluid on a
    slope), the shoreline cells; see the module notes. Only cells near a varying bed or a
    wet/dry transition cost more than the plain reconstruction."""
    # also fills u with the cells' clipping velocities (weighed by film_w where given:
    # single_layer.reconstruct_films)
    if film_w is not None:
        reconstruct_films(h, q, theta, hl, hr, ql, qr, u, film_w)
    else:
        reconstruct(h, q, theta, hl, hr, ql, qr, u)
    n_tot = h.shape[0]
    if n_var > 0:
        # the cells from the first to the last where ζ varies (between them the
        # corrections are exactly zero and change nothing): a pass over views, so that it
        # vectorises (a runtime loop start would not)
        s0 = max(var_idx[0] - offset, 1)
        s1 = min(var_idx[n_var - 1] - offset + 1, n_tot - 1)
        if s1 > s0:
            a = s0 - 1
            if film_w is not None:
                _curved_span(h[a:], q[a:], u[a:], wb[A_C, s0:], wb[B_C, s0:],
                             wb[A_L, s0:], wb[B_L, s0:], wb[A_R, s0:], wb[B_R, s0:], theta,
                             hl[s0:], hr[s0:], ql[s0:], qr[s0:], s1 - s0, film_w[a:])
            else:
                _curved_span(h[a:], q[a:], u[a:], wb[A_C, s0:], wb[B_C, s0:],
                             wb[A_L, s0:], wb[B_L, s0:], wb[A_R, s0:], wb[B_R, s0:], theta,
                             hl[s0:], hr[s0:], ql[s0:], qr[s0:], s1 - s0, None)
    if not shore:
        return
    for i in range(n_tot - 1):
        if (h[i] > 0.0) == (h[i + 1] > 0.0):
            continue
        # a wet/dry transition between i and i + 1: the shoreline cell (its uphill
        # neighbour dry) and the cell downhill of it (the cell two uphill dry)
        for j in range(max(i - 1, 1), min(i + 3, n_tot - 1)):
            hj = h[j]
            if not hj > 0.0 or gs_c[j] == 0.0:
                continue
            up = -1 if gs_c[j] > 0.0 else 1
            shoreline = h[j + up] == 0.0
            if not shoreline:
                k2 = j + 2 * up
                if k2 < 0 or k2 >= n_tot or h[k2] != 0.0:
                    continue
            done = False
            if shoreline:
                f_down = j + 1 if up < 0 else j  # edge index of the downhill face
                t = abs(gs_c[j]) / gc_e[f_down]
                if hj <= 0.5 * t * dx:
                    # the shoreline is inside the cell: a lake at rest over its wet part
                    h_down = math.sqrt(2.0 * t * dx * hj)
                    h_l, h_r = (0.0, h_down) if up < 0 else (h_down, 0.0)
                    done = True
            if not done:
                # limit the deviation from the rest profile through cell j
                c = wb[A_C, j] * hj + wb[B_C, j]
                s = wb[A_S, j] * hj + wb[B_S, j]
                dev = 0.5 * limited_difference(h[j - 1] - (hj + c - s), 0.0,
                                               h[j + 1] - (hj + c + s), theta)
                h_l = hj - 0.5 * s + (wb[A_L, j] * hj + wb[B_L, j]) - dev
                h_r = hj + 0.5 * s + (wb[A_R, j] * hj + wb[B_R, j]) + dev
                if h_l < 0.0:  # Kurganov & Petrova's positivity fix
                    h_l, h_r = 0.0, 2.0 * hj
                elif h_r < 0.0:
                    h_l, h_r = 2.0 * hj, 0.0
            hl[j] = h_l
            hr[j] = h_r
            ql[j], qr[j] = _edge_momenta(q[j - 1], q[j], q[j + 1], u[j - 1], u[j], u[j + 1],
                                         theta, h_l, h_r)


@borrowing_kernel
def drained_fluxes(h, Hh, Hq, dt, dx, periodic, Hh_out, Hq_out):
    """The fluxes of the faces NG − 1 … NG + n − 1 scaled by the draining time step of the
    cell their mass leaves (module notes): a cell loses at most what it holds in one
    forward-Euler stage. ``h`` is the stage's input; ghost cells are not updated and not
    drained; a face without mass flux keeps its momentum flux. (One pass whose rare
    branch is the draining cell: 4 ns per face, against 16 for a branch-free form whose
    division did not vectorise.)"""
    ng = NG
    n = h.shape[0] - 2 * ng
    for f in range(ng - 1, ng + n):
        flux = Hh[f]
        j = f if flux > 0.0 else f + 1  # the cell the mass leaves
        if periodic:
            j = j + n if j < ng else (j - n if j >= ng + n else j)
        out = (max(Hh[j], 0.0) + max(-Hh[j - 1], 0.0)) * dt
        held = dx * h[j]
        r = 1.0
        if out > held and flux != 0.0 and ng <= j < ng + n:
            r = held / out
        Hh_out[f] = flux * r
        Hq_out[f] = Hq[f] * r


def lake_at_rest(grid, h_ref: float, j_ref: int, rest_tol: float = 0.0) -> np.ndarray:
    """Interior thickness of the scheme's discrete lake at rest on ``grid`` (a
    :class:`graflow.grid.Grid1D`) holding ``h_ref`` in interior cell ``j_ref``: fully wet
    cells ρ̄_j (E + B̄_j), a shoreline cell with its wet part (module notes), dry cells 0."""
    ng, n, dx = grid.ng, grid.n, grid.dx
    gs, ge = grid.gs_c, grid.gc_e
    rho_f = 1.0 / np.sqrt(ge)
    rho_b = 0.5 * (rho_f[:-1] + rho_f[1:])
    delta = dx * gs * rho_b
    bbar = np.concatenate([[0.0], np.cumsum(0.5 * (delta[:-1] + delta[1:]))])
    jr = j_ref + ng
    e_level = h_ref / rho_b[jr] - bbar[jr]
    h = np.zeros(n + 2 * ng)
    for j in range(ng, ng + n):
        m_left = e_level + bbar[j] - 0.5 * delta[j]
        m_right = e_level + bbar[j] + 0.5 * delta[j]
        if m_left >= 0.0 and m_right >= 0.0:
            h[j] = rho_b[j] * (e_level + bbar[j])
        elif gs[j] != 0.0 and max(m_left, m_right) > 0.0:
            down = j + 1 if gs[j] > 0.0 else j
            t = abs(gs[j]) / ge[down]
            h_down = max(m_left, m_right) * rho_f[down]
            h[j] = h_down * h_down / (2.0 * t * dx)
    return h[ng:ng + n]
