"""What both solver paths take from a scene alike: which path and integrator it needs, the
pure grains' friction law, the gauge stations, and the end of a run (a result, a blow-up or
max_steps used up). :mod:`graflow.solver` (single medium) and :mod:`graflow.two_phase`
import it; neither imports the other's internals.
"""

from __future__ import annotations

import numpy as np

from graflow.grid import Grid1D
from graflow.numerics.boundary import PERIODIC
from graflow.numerics.records import FRICTION_RECORDS, BedGeometry, LayerFriction, PlainBed
from graflow.numerics.well_balance import is_plain_bed
from graflow.physics.laws import BY_CODE, GRAIN_BED, bind_friction
from graflow.result import RunResult
from graflow.schemas.numerics import AUTO_SCHEME

#: The numerics fields that may be 'auto', resolved by path (:func:`scheme`).
SCHEME_SETTINGS = ("courant", "limiter_theta", "time_integrator")


class MaxStepsExceeded(RuntimeError):
    """A run used up ``numerics.max_steps`` before its end time (``t``: the time reached)."""

    def __init__(self, message: str, t: float, max_steps: int, end_time: float):
        super().__init__(message)
        self.t, self.max_steps, self.end_time = t, max_steps, end_time


def max_steps_error(num, t: float) -> MaxStepsExceeded:
    """The error of a run that used up ``numerics.max_steps`` before its end time."""
    return MaxStepsExceeded(
        f"numerics.max_steps = {num.max_steps} reached at t = {t:.6g} s before "
        f"numerics.end_time = {num.end_time:.6g} s; raise numerics.max_steps",
        float(t), int(num.max_steps), float(num.end_time))


class UnsupportedSceneError(ValueError):
    """The scene is valid but asks for physics this version of graflow does not have."""


def needs_two_phase(scene) -> bool:
    """A scene needs the two-phase path when it holds a mixture or both media."""
    init = scene.initial
    return init.mixture_layer is not None or (
        init.grain_layer is not None and init.fluid_layer is not None)


def scheme(scene) -> dict[str, float | str]:
    """The scheme a scene runs with: ``numerics.courant``, ``limiter_theta`` and
    ``time_integrator``, each 'auto' resolved by path (graflow.schemas.numerics.AUTO_SCHEME:
    Cr 0.5, θ 2, SSP-RK2 on the single-medium paths; Cr 0.4, θ 1.3, SSP-RK3 on the two-phase
    path); a number or an integrator named in the scene is used as it is."""
    num = scene.numerics
    auto = AUTO_SCHEME["two_phase" if needs_two_phase(scene) else "single_medium"]
    out: dict[str, float | str] = {}
    for name in SCHEME_SETTINGS:
        value = getattr(num, name)
        out[name] = auto[name] if value == "auto" else value
    out["courant"], out["limiter_theta"] = float(out["courant"]), float(out["limiter_theta"])
    return out


def auto_settings(scene) -> tuple[str, ...]:
    """The scheme settings that the scene leaves 'auto' (resolved by :func:`scheme`)."""
    return tuple(name for name in SCHEME_SETTINGS if getattr(scene.numerics, name) == "auto")


def courant(scene) -> float:
    """The Courant number a scene runs with ('auto': 0.5 on one medium, 0.4 on two phases)."""
    return float(scheme(scene)["courant"])


def limiter_theta(scene) -> float:
    """The limiter θ a scene runs with ('auto': 2 on one medium, 1.3 on two phases)."""
    return float(scheme(scene)["limiter_theta"])


def integrator(scene) -> str:
    """The time integrator a scene runs with: ``numerics.time_integrator``, where 'auto' is
    'ssp_rk3' on the two-phase path and 'ssp_rk2' on the single-medium paths."""
    return str(scheme(scene)["time_integrator"])


def grain_law(scene) -> tuple[int, tuple[float, ...]]:
    """Friction law code and its five kernel parameters (zero-padded) of the pure grains
    (graflow.physics.laws.bind_friction in the grain-bed role)."""
    code, params = bind_friction(GRAIN_BED, scene.grains.rheology, scene.grains)
    return code, tuple(params) + (0.0,) * (5 - len(params))


def layer_friction(code: int, params) -> LayerFriction:
    """The kernels' friction record of law ``code`` with its bound ``params`` (in the
    registry's order, FRICTION_LAWS[kind].parameters): each parameter in the field of its
    name, every other field 0; of the law's own record class
    (graflow.numerics.records.FRICTION_RECORDS), so that the kernels compile that law only."""
    names = [par.name for par in BY_CODE[code].parameters]
    values = dict.fromkeys(LayerFriction._fields[1:], 0.0)
    for name, value in zip(names, params):
        values[name] = float(value)
    return FRICTION_RECORDS[code](int(code), **values)


def bed_geometry(grid: Grid1D, static_faces: bool | None = None) -> BedGeometry:
    """The kernels' geometry record of ``grid``: a :class:`PlainBed` where the
    single-medium kernels need no balanced reconstruction (``static_faces`` given: a
    frictional medium, True, or a fluid, False; :func:`is_plain_bed`), else a
    :class:`BedGeometry`, whose kernels decide at run time. A still bed (``bed.velocity``
    0) gets ``u_wall`` None, a plane (weights 1, no hoop term) ``r_e``, ``inv_r_c`` and
    ``hoop`` None: the update loops then compile without them."""
    fluid = static_faces is not None and not static_faces and int(grid.left) != PERIODIC
    plain = static_faces is not None and is_plain_bed(grid.gs_c, grid.gc_e, fluid)
    axisymmetric = bool(np.any(grid.r_e != 1.0) or np.any(grid.inv_r_c != 1.0)
                        or np.any(grid.hoop != 0.0))
    return (PlainBed if plain else BedGeometry)(
        grid.gs_c, grid.gc_c, grid.gc_e, grid.kappa_c,
        grid.r_e if axisymmetric else None, grid.inv_r_c if axisymmetric else None,
        grid.hoop if axisymmetric else None,
        grid.u_wall if np.any(grid.u_wall != 0.0) else None, grid.wall_offset_left,
        grid.wall_offset_right, int(grid.left), int(grid.right), float(grid.dx))


class Gauges:
    """Station sampling buffers (flat arrays handed to the kernel)."""

    def __init__(self, scene, grid: Grid1D):
        g = scene.gauges
        self.names = [s.name for s in g.stations] if g else []
        self.x = np.array([s.x for s in g.stations]) if g else np.zeros(0)
        if g:
            end = scene.numerics.end_time
            k = int(np.floor(end / g.interval * (1 + 1e-12)))
            self.times = np.arange(k + 1) * g.interval
        else:
            self.times = np.zeros(0)
        pos = (self.x - grid.x[0]) / grid.dx  # fractional interior index
        left = np.clip(np.floor(pos), -1, grid.n - 1).astype(np.int64)
        self.idx = left + grid.ng
        self.wgt = pos - left
        ns, nt = len(self.names), len(self.times)
        self.h = np.zeros((ns, nt))
        self.u = np.zeros((ns, nt))
        self.scratch = [np.zeros(ns) for _ in range(4)]
        self.next = 0


def finish_run(path, end, num, ok: int) -> RunResult:
    """The RunResult of a finished loop (:class:`graflow.controller.LoopEnd`): a blown-up
    run keeps its last good state; a run short of its end time used up max_steps."""
    failure = None
    times, states = end.times, end.states
    if end.code != ok:
        failure = path.diagnose(end.code, end.t)
        if end.t > times[-1]:  # the state holds the last good state, at time t
            times, states = [*times, float(end.t)], [*states, path.state()]
    elif end.t < num.end_time:
        raise max_steps_error(num, end.t)
    return path.result(times, states, end.steps, end.wall_time, failure)
