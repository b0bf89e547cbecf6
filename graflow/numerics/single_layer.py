"""Central-upwind finite-volume kernels for one layer (h, q = h ū) of the shallow-water /
Savage–Hutter form

    ∂t h + ∂x q = 0,    ∂t q + ∂x(q ū + ½ g cosζ h²) = g sinζ h + friction   (Eqs. 66–71).

Numerics (docs/numerics.md): central-upwind fluxes with one-sided local speeds (Kurganov,
Noelle & Petrova 2001; Kurganov & Petrova 2007), or (``numerics.flux``) their
low-dissipation form with the built-in anti-diffusion of Kurganov & Lin (2007),
piecewise-linear reconstruction of h and q with the generalised minmod limiter of Eq. 104 and
velocity desingularisation below h_min.
Reconstructing h (not the surface h + B) keeps every edge thickness non-negative and bounded
by the neighbours, so thin fronts on steep slopes run freely; it is still exactly balanced for
a fluid at rest on a constant slope (linear h is reconstructed exactly), walls included (see
:func:`graflow.numerics.boundary.fill_ghosts`).

Array conventions: cell arrays have ``n + 2 NG`` entries (``NG`` ghost cells at each end);
edge arrays ``n + 2 ng + 1`` (edge ``k`` is the left edge of cell ``k``); face arrays hold the
flux through edge ``f + 1`` (between cells ``f`` and ``f + 1``) at index ``f``.
Kernel symbols follow the paper: ``h`` thickness [m], ``q`` = h ū [m² s-1].
"""

import math

from numba import njit, types
from numba.extending import overload

from graflow.jit import borrowing_kernel
from graflow.numerics.boundary import NG, WALL
from graflow.numerics.reconstruction import desingularised_velocity, limited_difference
from graflow.numerics.records import CentralUpwindFlux, LowDissipationFlux

# numerics.flux: the face flux of the single-medium kernels (LayerScheme.flux)
CENTRAL_UPWIND, LOW_DISSIPATION_CENTRAL_UPWIND = 0, 1
FLUXES = {"central_upwind": CENTRAL_UPWIND,
          "low_dissipation_central_upwind": LOW_DISSIPATION_CENTRAL_UPWIND}
#: flux code → the record the solver passes (LayerScheme.flux)
FLUX_RECORDS = {CENTRAL_UPWIND: CentralUpwindFlux,
                LOW_DISSIPATION_CENTRAL_UPWIND: LowDissipationFlux}


@borrowing_kernel
def reconstruct(h, q, theta, hl, hr, ql, qr, u):
    """Left/right edge values of h and q in every cell that has two neighbours.

    h and q are limited separately; then each edge's velocity q/h is kept within the range of
    the velocities of the cell and its two neighbours (``u`` is scratch for them) by clipping
    the edge momentum to h·u_min … h·u_max. Without it the two slopes could disagree at a
    thin front cell whose h-slope nearly empties its front edge: with θ = 2 films ran at
    570 m/s ahead of Ritter's 6.3 m/s front, and the run took 80 times too many steps."""
    n_tot = h.shape[0]
    for j in range(n_tot):
        u[j] = q[j] / h[j] if h[j] > 0.0 else 0.0
    _clipped_edges(h, q, theta, hl, hr, ql, qr, u)


@borrowing_kernel
def reconstruct_films(h, q, theta, hl, hr, ql, qr, u, film_w):
    """:func:`reconstruct` with the clipping range taken from the velocities q/h · w_j of the
    cells, ``film_w`` the film weight w_j ∈ [0, 1] of the cell's layer
    (:func:`graflow.numerics.multilayer.film_weights`: 1 unless the layer is thinner than
    its cell's thickest layer and h_min, → 0 with its thickness): the range then depends
    continuously on a vanishing film, whose velocity tends to that of an empty cell (0),
    instead of being the film's q/h however thin it is. Used on the two-phase path where two
    layers or more are present (docs/two-phase.md, Section 6)."""
    n_tot = h.shape[0]
    for j in range(n_tot):
        hj = h[j]
        u[j] = q[j] / hj * film_w[j] if hj > 0.0 else 0.0
    _clipped_edges(h, q, theta, hl, hr, ql, qr, u)


@njit(cache=True, inline="always", error_model="numpy")
def _clipped_edges(h, q, theta, hl, hr, ql, qr, u):
    """The limited edges of :func:`reconstruct` from the clipping velocities ``u``."""
    n_tot = h.shape[0]
    for j in range(1, n_tot - 1):
        dh = 0.5 * limited_difference(h[j - 1], h[j], h[j + 1], theta)
        dq = 0.5 * limited_difference(q[j - 1], q[j], q[j + 1], theta)
        lo = min(min(u[j - 1], u[j]), u[j + 1])
        hi = max(max(u[j - 1], u[j]), u[j + 1])
        h_l = h[j] - dh
        h_r = h[j] + dh
        hl[j] = h_l
        hr[j] = h_r
        ql[j] = min(max(q[j] - dq, h_l * lo), h_l * hi)
        qr[j] = min(max(q[j] + dq, h_r * lo), h_r * hi)


@njit(cache=True, inline="always", error_model="numpy")
def _wall_flux(h, q, gc, h_min):
    """Flux through a wall from the inner edge state (h, q) and its mirror (h, −q): zero
    mass flux, momentum flux h ū² + ½ g cosζ h² + (|ū| + c) h ū."""
    u = desingularised_velocity(h, q, h_min)
    c = math.sqrt(gc * h)
    return h * u * u + 0.5 * gc * h * h + (abs(u) + c) * h * u, abs(u) + c


@borrowing_kernel
def _face_fluxes(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
    """The faces NG − 1 … f1 − 1 of :func:`fluxes` (from a constant start, so that the loop
    vectorises; the caller passes views shifted to its first face)."""
    for f in range(NG - 1, f1):
        gc = gc_e[f + 1]
        hm = max(hr[f], 0.0)
        hp = max(hl[f + 1], 0.0)
        um = desingularised_velocity(hm, qr[f], h_min)
        up = desingularised_velocity(hp, ql[f + 1], h_min)
        qm = hm * um
        qp = hp * up
        cm = math.sqrt(gc * hm)
        cp = math.sqrt(gc * hp)
        ap = max(max(um + cm, up + cp), 0.0)
        am = min(min(um - cm, up - cp), 0.0)
        fm = qm * um + 0.5 * gc * hm * hm
        fp = qp * up + 0.5 * gc * hp * hp
        denom = ap - am
        if denom > 1e-300:
            inv = 1.0 / denom
            diff = ap * am
            if static_faces and qm == 0.0 and qp == 0.0:
                diff = 0.0
            Hh[f] = (ap * qm - am * qp + diff * (hp - hm)) * inv
            Hq[f] = (ap * fm - am * fp + diff * (qp - qm)) * inv
        else:
            Hh[f] = 0.0
            Hq[f] = 0.0
        speed[f] = max(ap, -am)


@borrowing_kernel
def _face_fluxes_ld(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
    """:func:`_face_fluxes` with the built-in anti-diffusion of Kurganov & Lin (2007): the
    diffusion a⁺a⁻(U⁺ − U⁻)/(a⁺ − a⁻) of the central-upwind flux becomes
    a⁺a⁻(U⁺ − U⁻ − δ)/(a⁺ − a⁻), δ = minmod(U⁺ − U*, U* − U⁻) per component, with U* the
    HLL average of the local Riemann fan,
    U* = (a⁺U⁺ − a⁻U⁻ − (F(U⁺) − F(U⁻)))/(a⁺ − a⁻). The fan is then two constant states
    U* − a⁺δ/(a⁺ − a⁻) and U* − a⁻δ/(a⁺ − a⁻) with a jump δ at the face, each between U*
    and its side's edge value: the forward-Euler stage stays positive at Cr ≤ 1/2 as for
    the central-upwind flux (docs/numerics.md, "Low-dissipation central-upwind flux"). At a
    face with an edge thinner than h_min (a front) δ = 0: the central-upwind flux. A
    static face (both edge momenta exactly zero, frictional media) gets no diffusion and
    so no anti-diffusion either; a rest state (U⁺ = U⁻, F⁺ = F⁻) has U* = U⁺ and δ = 0."""
    for f in range(NG - 1, f1):
        gc = gc_e[f + 1]
        hm = max(hr[f], 0.0)
        hp = max(hl[f + 1], 0.0)
        um = desingularised_velocity(hm, qr[f], h_min)
        up = desingularised_velocity(hp, ql[f + 1], h_min)
        qm = hm * um
        qp = hp * up
        cm = math.sqrt(gc * hm)
        cp = math.sqrt(gc * hp)
        ap = max(max(um + cm, up + cp), 0.0)
        am = min(min(um - cm, up - cp), 0.0)
        fm = qm * um + 0.5 * gc * hm * hm
        fp = qp * up + 0.5 * gc * hp * hp
        denom = ap - am
        if denom > 1e-300:
            inv = 1.0 / denom
            diff = ap * am
            if static_faces and qm == 0.0 and qp == 0.0:
                diff = 0.0
            # the intermediate state of the fan and the anti-diffusion minmod(U⁺ − U*, U* − U⁻),
            # off at a face with an edge thinner than h_min (a front: there the momentum
            # anti-diffusion is not tied to the mass and sent films to infinite velocity)
            hs = (ap * hp - am * hm - (qp - qm)) * inv
            qs = (ap * qp - am * qm - (fp - fm)) * inv
            on = 1.0 if min(hm, hp) >= h_min else 0.0
            dh = on * (max(min(hp - hs, hs - hm), 0.0) + min(max(hp - hs, hs - hm), 0.0))
            dq = on * (max(min(qp - qs, qs - qm), 0.0) + min(max(qp - qs, qs - qm), 0.0))
            Hh[f] = (ap * qm - am * qp + diff * (hp - hm - dh)) * inv
            Hq[f] = (ap * fm - am * fp + diff * (qp - qm - dq)) * inv
        else:
            Hh[f] = 0.0
            Hq[f] = 0.0
        speed[f] = max(ap, -am)


def _inner_faces(flux, hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
    """The inner faces of :func:`fluxes` with the flux ``flux``: a
    :class:`graflow.numerics.records.FaceFlux` compiles only its own flux; a bare code
    (an integer) selects at run time. Kernels only (:func:`_select_inner_faces`)."""
    # jitted code never calls this body (the overload below selects at compile time); with
    # NUMBA_DISABLE_JIT=1 it selects by the record's code (or the bare code) at run time
    face = (_face_fluxes_ld if getattr(flux, "code", flux) == LOW_DISSIPATION_CENTRAL_UPWIND
            else _face_fluxes)
    face(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1)


@overload(_inner_faces, inline="always", jit_options={"error_model": "numpy"})
def _select_inner_faces(flux, hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
    """:func:`_inner_faces` for the numba type of ``flux``."""
    cls = getattr(flux, "instance_class", None)
    if cls is CentralUpwindFlux:
        def central(flux, hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
            _face_fluxes(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1)
        return central
    if cls is LowDissipationFlux:
        def low_dissipation(flux, hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed,
                            f1):
            _face_fluxes_ld(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1)
        return low_dissipation
    if isinstance(flux, types.Integer):
        def by_code(flux, hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1):
            if flux == LOW_DISSIPATION_CENTRAL_UPWIND:
                _face_fluxes_ld(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1)
            else:
                _face_fluxes(hl, hr, ql, qr, gc_e, h_min, static_faces, Hh, Hq, speed, f1)
        return by_code
    return None


@borrowing_kernel
def fluxes(hl, hr, ql, qr, gc_e, h_min, static_faces, left, right, Hh, Hq, speed, fa,
           fb, flux=CENTRAL_UPWIND):
    """Central-upwind fluxes through the faces of the interior cells, and the local speed
    bound max(a⁺, −a⁻) at each face.

    a⁺ = max(ū⁻ + c⁻, ū⁺ + c⁺, 0), a⁻ = min(ū⁻ − c⁻, ū⁺ − c⁺, 0), c = √(g cosζ h): the exact
    eigenvalues ū ± c of the flux Jacobian, so the bound is never below the true speed.
    With ``static_faces`` (frictional media) a face whose two edge momenta are both exactly
    zero gets no numerical diffusion: grains held by friction stay exactly at rest.
    A wall face carries no mass whatever the ghost cells hold. Only the faces [fa, fb) are
    computed (the caller's faces next to a held thickness); the others get zero fluxes and
    speeds, what a pair of empty edges gives. ``flux`` (:data:`FLUXES`) picks the
    central-upwind flux or its low-dissipation form (:func:`_face_fluxes_ld`) for the inner
    faces: a :class:`graflow.numerics.records.FaceFlux` (what the solver passes; only that
    flux is compiled) or a bare code (selected at run time). Wall faces keep the
    mirror-state flux of :func:`_wall_flux` with either.
    """
    ng = NG
    n_tot = hl.shape[0]
    n = n_tot - 2 * ng
    Hh[ng - 1:fa] = 0.0
    Hh[fb:ng + n] = 0.0
    Hq[ng - 1:fa] = 0.0
    Hq[fb:ng + n] = 0.0
    speed[ng - 1:fa] = 0.0
    speed[fb:ng + n] = 0.0
    if fb > fa:
        s = fa - (ng - 1)
        _inner_faces(flux, hl[s:], hr[s:], ql[s:], qr[s:], gc_e[s:], h_min, static_faces,
                     Hh[s:], Hq[s:], speed[s:], fb - s)
    if left == WALL and fa <= ng - 1:
        f = ng - 1
        hw = max(hl[ng], 0.0)
        Hh[f] = 0.0
        flux, a = _wall_flux(hw, -ql[ng], gc_e[ng], h_min)
        Hq[f] = flux
        speed[f] = a
    if right == WALL and fb >= ng + n:
        f = ng + n - 1
        hw = max(hr[f], 0.0)
        Hh[f] = 0.0
        flux, a = _wall_flux(hw, qr[f], gc_e[f + 1], h_min)
        Hq[f] = flux
        speed[f] = a


@borrowing_kernel
def max_speed(speed, n):
    """Largest face speed (a separate loop so that the flux loop can vectorise)."""
    ng = NG
    a = 0.0
    for f in range(ng - 1, ng + n):
        a = max(a, speed[f])
    return a
