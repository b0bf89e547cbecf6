"""Typed records the kernels take: the state, the work arrays, the bed geometry, the closure
parameters, the scheme's controls and the gauge buffers, each one named tuple.

The solver builds them once per run (:mod:`graflow.solver`, :mod:`graflow.two_phase`); numba
passes a named tuple of arrays and floats to a jitted function as one typed argument and
reads its fields as it reads local variables, so a record costs nothing in the per-cell loops
(measured: docs/numerics.md, "Records at the kernel boundary"). Field names are those of
the model documentation: long names for what the scene declares, the paper's symbols for the
kernel arrays (``h``, ``q``, ``gc_c`` = g cosζ at cells).

Single medium (:mod:`graflow.numerics.stepper`):

- :class:`LayerState` ``(h, q)``: thickness and momentum with ghost cells.
- :class:`LayerWork`: the stage buffers, edge values, fluxes, face speeds, Manning's k
  and the failure record ``bad`` (:mod:`graflow.numerics.rows` ``BAD_*``).
- :class:`BedGeometry`: the bed and the domain (graflow.grid.Grid1D), shared by both paths;
  :class:`PlainBed` where no rest state needs the balanced reconstruction.
- :class:`LayerFriction`: the basal friction law's code and each law's parameters in their
  own field (:data:`graflow.physics.laws.FRICTION_LAWS`; a law reads only its own fields);
  one subclass per law (:data:`FRICTION_RECORDS`).
- :class:`LayerScheme`: what the numerics section sets (limiter, Courant number, h_min, g,
  stages, halvings, face flux) and whether the faces are static (grains) or hydrodynamic (fluid).
- :class:`LayerGauges`: the stations' cells and weights, sampling times, records and the
  two sample buffers around a sampling instant.

Two phases (:mod:`graflow.numerics.mixture_stepper`): :class:`StackWork`,
:class:`StackGeometry`, :class:`StackScheme` and :class:`StackGauges`; the state is the
8-row array ``U`` itself (:mod:`graflow.numerics.rows`), the closures the record
:class:`graflow.numerics.mixture_params.MixtureParameters` ``p``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from graflow.physics.laws import COULOMB, MANNING, MU_I, NO_FRICTION


class LayerState(NamedTuple):
    """The single-medium state: ``h`` thickness [m], ``q`` = h ū momentum [m² s⁻¹], both
    with ghost cells."""

    h: np.ndarray
    q: np.ndarray


class LayerWork(NamedTuple):
    """Scratch of the single-medium stepper (each of n + 2 ng cells but the faces' n + 1 …):
    stage results (h1, q1), (h2, q2); edge values hl, hr, ql, qr; fluxes Hh, Hq; face speeds;
    Manning's k per cell ``kf``; the failure record ``bad`` (BAD_CELL, BAD_BUFFER)."""

    h1: np.ndarray
    q1: np.ndarray
    h2: np.ndarray
    q2: np.ndarray
    hl: np.ndarray
    hr: np.ndarray
    ql: np.ndarray
    qr: np.ndarray
    Hh: np.ndarray
    Hq: np.ndarray
    speed: np.ndarray
    kf: np.ndarray
    bad: np.ndarray


class BedGeometry(NamedTuple):
    """The bed and domain of :class:`graflow.grid.Grid1D`: g sinζ and g cosζ at cells
    (gs_c, gc_c) and edges (gc_e), the curvature κ at cells, the axisymmetric face weights
    r_e, 1/r at cells and the hoop coefficient (all three None on a plane), the bed's
    tangential velocity u_wall (None on a still bed; both are compile-time choices, as the
    record classes are), the wall offsets and boundary codes of both ends, and the cell size
    dx."""

    gs_c: np.ndarray
    gc_c: np.ndarray
    gc_e: np.ndarray
    kappa_c: np.ndarray
    r_e: np.ndarray | None
    inv_r_c: np.ndarray | None
    hoop: np.ndarray | None
    u_wall: np.ndarray | None
    wall_offset_left: np.ndarray
    wall_offset_right: np.ndarray
    left: int
    right: int
    dx: float


class PlainBed(BedGeometry):
    """:class:`BedGeometry` of a bed on which the plain reconstruction is exact at rest: ζ
    constant along the whole domain, and either horizontal or under a medium with static
    faces (no shoreline to balance). The binding decides it
    (:func:`graflow.numerics.well_balance.is_plain_bed`, the scan of
    :func:`graflow.numerics.well_balance.bed_coefficients`); as for the friction records the
    class is a compile-time choice: such a run compiles no balanced reconstruction, bed
    coefficients or draining step."""

    __slots__ = ()


class LayerFriction(NamedTuple):
    """The basal friction of one layer: the registry code ``law`` and each law's kernel
    parameters (graflow.physics.laws): manning_n (Manning), tan_delta (Coulomb), mu1, mu2,
    i0, diameter, volume_fraction (μ(I)); fields a law does not use are 0."""

    law: int
    manning_n: float
    tan_delta: float
    mu1: float
    mu2: float
    i0: float
    diameter: float
    volume_fraction: float


class NoFriction(LayerFriction):
    """:class:`LayerFriction` of a frictionless layer (law ``none``)."""

    __slots__ = ()


class ManningFriction(LayerFriction):
    """:class:`LayerFriction` of Manning's law (field ``manning_n``)."""

    __slots__ = ()


class CoulombFriction(LayerFriction):
    """:class:`LayerFriction` of Coulomb's law (field ``tan_delta``)."""

    __slots__ = ()


class MuIFriction(LayerFriction):
    """:class:`LayerFriction` of μ(I) (fields ``mu1``, ``mu2``, ``i0``, ``diameter``,
    ``volume_fraction``)."""

    __slots__ = ()


#: law code → the record class the binding builds (graflow.binding.layer_friction). The
#: class is a compile-time choice: the kernels select the law's code by the record's numba
#: type, so a run compiles only its own law (docs/contributing.md, "Compile time"); a plain
#: LayerFriction selects at run time among every law (what tests that build records by hand
#: pass, and how an unknown code is shown to give NaN).
FRICTION_RECORDS = {NO_FRICTION: NoFriction, MANNING: ManningFriction,
                    COULOMB: CoulombFriction, MU_I: MuIFriction}


class FaceFlux(NamedTuple):
    """The face flux of the single-medium kernels, ``code`` of
    :data:`graflow.numerics.single_layer.FLUXES`; its class, as for the friction records, is
    the compile-time choice (:func:`graflow.numerics.single_layer.fluxes`)."""

    code: int


class CentralUpwindFlux(FaceFlux):
    """:class:`FaceFlux` of the central-upwind flux (Kurganov, Noelle & Petrova 2001)."""

    __slots__ = ()


class LowDissipationFlux(FaceFlux):
    """:class:`FaceFlux` of the low-dissipation central-upwind flux (Kurganov & Lin 2007)."""

    __slots__ = ()


class LayerScheme(NamedTuple):
    """The numerics of a single-medium run: limiter θ, Courant number, h_min, gravity g,
    static faces (grains: no hydrostatic speed at rest), Runge–Kutta stages (1, 2, 3), the
    most halvings of a step and the face flux ``flux`` (numerics.flux: a :class:`FaceFlux`,
    or a bare code of :data:`graflow.numerics.single_layer.FLUXES`, selected at run time)."""

    limiter_theta: float
    courant: float
    h_min: float
    gravity: float
    static_faces: bool
    stages: int
    max_step_halvings: int
    flux: FaceFlux | int


class LayerGauges(NamedTuple):
    """Gauge stations of a single-medium run: left cell index ``idx`` and weight ``wgt`` of
    each station, the sampling ``times``, the records ``h`` and ``u`` (station × time) and the
    samples (h0, u0) before and (h1, u1) after a step."""

    idx: np.ndarray
    wgt: np.ndarray
    times: np.ndarray
    h: np.ndarray
    u: np.ndarray
    h0: np.ndarray
    u0: np.ndarray
    h1: np.ndarray
    u1: np.ndarray


class StackGeometry(NamedTuple):
    """The bed and domain as the two-phase kernels take them: the fields of
    :class:`BedGeometry` with the per-cell weights packed in one array ``geo`` (rows
    :mod:`graflow.numerics.rows` ``GEO_*``: face weight r_e, 1/r, hoop coefficient, u_wall;
    one column more than cells)."""

    gs_c: np.ndarray
    gc_c: np.ndarray
    gc_e: np.ndarray
    kappa_c: np.ndarray
    geo: np.ndarray
    wall_offset_left: np.ndarray
    wall_offset_right: np.ndarray
    left: int
    right: int
    dx: float


class PlainStackBed(StackGeometry):
    """:class:`StackGeometry` of a bed whose inclination is constant (the fluid layer's
    reconstruction then needs no rest-profile correction,
    :func:`graflow.numerics.well_balance.is_plain_bed` with ``fluid`` false); as
    :class:`PlainBed`, a compile-time choice: such a run compiles no balanced
    reconstruction and no bed coefficients."""

    __slots__ = ()


class StackScheme(NamedTuple):
    """The numerics of a two-phase run the closure record does not hold: limiter θ,
    Courant number, Runge–Kutta stages and the most halvings of a step."""

    limiter_theta: float
    courant: float
    stages: int
    max_step_halvings: int


class StackWork(NamedTuple):
    """Scratch of the two-phase stepper: stage results U1, U2; edge values UL, UR; fluxes H;
    face values R of h^m φ^f (ū^s − ū^f); face speeds; the flux scratch ``sc``
    (multilayer.N_FX rows); the per-cell scratch ``kf`` (mixture_stepper.N_KF rows); one
    cell's 8 values ``e``; the failure record ``bad`` (BAD_CELL, BAD_BUFFER, BAD_ROW)."""

    U1: np.ndarray
    U2: np.ndarray
    UL: np.ndarray
    UR: np.ndarray
    H: np.ndarray
    R: np.ndarray
    speed: np.ndarray
    sc: np.ndarray
    kf: np.ndarray
    e: np.ndarray
    bad: np.ndarray


class StackGauges(NamedTuple):
    """Gauge stations of a two-phase run: ``idx``, ``wgt``, ``times`` as
    :class:`LayerGauges`, the records ``out`` (8 rows × station × time) and the samples
    before (s0) and after (s1) a step."""

    idx: np.ndarray
    wgt: np.ndarray
    times: np.ndarray
    out: np.ndarray
    s0: np.ndarray
    s1: np.ndarray
