"""Solver: binds a validated scene to the numba kernels and runs it.

The scene is flattened here, once, into arrays and floats (the kernels never see pydantic
models); the solver path is chosen from what the scene holds, so a dry collapse never touches
the fluid or mixture machinery.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from graflow.grid import Grid1D
from graflow.numerics import layer_loop, stepper
from graflow.binding import (Gauges, MaxStepsExceeded, UnsupportedSceneError,  # noqa: F401
                             bed_geometry, courant, finish_run, grain_law, integrator,
                             layer_friction, limiter_theta, max_steps_error, needs_two_phase)
from graflow.numerics.records import LayerGauges, LayerScheme, LayerState, LayerWork
from graflow.numerics.single_layer import FLUX_RECORDS, FLUXES
from graflow.physics.laws import FLUID_BED, bind_friction
from graflow.result import FailureDiagnostic, RunResult

ProgressCallback = Callable[[float, float, int], None]


@dataclass(frozen=True)
class LayerPath:
    """One single-medium solver path: which layer, its friction law and flat parameters."""

    name: str  # "pure_fluid" or "pure_grains"
    layer: str  # output-table prefix: "fluid_layer" or "grain_layer"
    law: int
    params: tuple[float, float, float, float, float]
    static_faces: bool
    volume_fraction: float  # φ of the layer's own medium (φ^g, or 1 for the fluid)


def select_path(scene) -> LayerPath:
    """The single-medium path a scene needs (pure fluid: Eqs. 69–71; pure grains: 66–68)."""
    if needs_two_phase(scene):
        raise UnsupportedSceneError("initial: this scene needs the two-phase path")
    init = scene.initial
    if init.fluid_layer is not None:
        law, _ = bind_friction(FLUID_BED, scene.fluid)
        return LayerPath("pure_fluid", "fluid_layer", law,
                         (scene.fluid.manning_n, 0.0, 0.0, 0.0, 0.0), False, 1.0)
    law, params = grain_law(scene)
    return LayerPath("pure_grains", "grain_layer", law, params, True,
                     scene.grains.volume_fraction)


class _LayerStepper:
    """The single-medium path as :func:`graflow.controller.drive` steps it: the state is
    (h, q) with ghost cells, the gauges sample h and u."""

    def __init__(self, scene, path: LayerPath, grid: Grid1D):
        self.scene, self.path, self.grid, self.num = scene, path, grid, scene.numerics
        layer_init = getattr(scene.initial, path.layer)
        n_tot = grid.n + 2 * grid.ng
        self.h = np.zeros(n_tot)
        self.q = np.zeros(n_tot)
        self.h[grid.interior] = layer_init.thickness.evaluate(grid.x)
        self.q[grid.interior] = self.h[grid.interior] * layer_init.velocity.evaluate(grid.x)
        self.work = [np.zeros(n_tot) for _ in range(12)]
        self.bad = np.zeros(2, dtype=np.int64)
        self.gauges = Gauges(scene, grid)
        self.stages = stepper.STAGES[integrator(scene)]
        # the kernel's records (graflow.numerics.records), built once per run: they hold
        # the arrays above, so that the kernel works in place on them
        num, g = self.num, self.gauges
        self.records = (
            LayerState(self.h, self.q), LayerWork(*self.work, self.bad),
            bed_geometry(grid, static_faces=bool(path.static_faces)),
            layer_friction(path.law, path.params),
            LayerScheme(limiter_theta=limiter_theta(scene), courant=courant(scene),
                        h_min=float(num.h_min), gravity=float(num.gravity),
                        static_faces=bool(path.static_faces), stages=int(self.stages),
                        max_step_halvings=int(num.max_step_halvings),
                        flux=FLUX_RECORDS[FLUXES[num.flux]](FLUXES[num.flux])),
            LayerGauges(g.idx, g.wgt, g.times, g.h, g.u, *g.scratch))
        self._time_loop = None  # stepper.advance for these records (layer_loop.time_loop)
        self.compiled_ahead: str | None = None  # compile_ahead.start_ / finish_layer_ahead

    @property
    def gauge_next(self) -> int:
        return self.gauges.next

    def prepare(self) -> None:
        """Before the first output: a first run compiles its kernels on two cores, the
        helper's part while this process writes the first output
        (graflow.compile_ahead.start_layer_ahead)."""
        if self.compiled_ahead is None:
            from graflow.compile_ahead import start_layer_ahead

            self.compiled_ahead = start_layer_ahead(self)

    def advance(self, t: float, t_end: float, max_steps: int) -> tuple[float, int, int]:
        self.prepare()  # done by controller.drive; a path stepped directly does it here
        gauges = self.gauges
        if self._time_loop is None:  # stepper.advance for these records, then its kernels
            if self.compiled_ahead == "started":  # the helper's: loaded from the cache
                from graflow.compile_ahead import finish_layer_ahead

                self.compiled_ahead = finish_layer_ahead(self)
            self._time_loop = layer_loop.time_loop(self.records)
            self._kernels = layer_loop.bind_kernels(self.records)
        t, k, code, gauges.next = self._time_loop(*self.records, t, t_end, max_steps,
                                                  gauges.next, *self._kernels)
        return t, k, code

    def state(self) -> np.ndarray:
        return np.stack((self.h, self.q))

    def load(self, state: np.ndarray) -> None:
        self.h[:] = state[0]
        self.q[:] = state[1]

    def gauge_state(self) -> np.ndarray:
        return np.stack((self.gauges.h, self.gauges.u))

    def load_gauges(self, raw: np.ndarray, count: int) -> None:
        self.gauges.h[:] = raw[0]
        self.gauges.u[:] = raw[1]
        self.gauges.next = int(count)

    def diagnose(self, code: int, t: float) -> FailureDiagnostic:
        return _diagnose(code, self.bad, self.work, self.grid, self.path, t)

    def result(self, times, states, steps: int, wall_time: float,
               failure: FailureDiagnostic | None, gauges: bool = True) -> RunResult:
        """The RunResult of the output times ``times`` (full states ``states``)."""
        grid, path = self.grid, self.path
        snapshots = [(t, s[0], s[1]) for t, s in zip(times, states)]
        fields = _layer_fields(path, grid, self.num.h_min, snapshots)
        g = self.gauges if gauges else _NO_GAUGES
        return RunResult(
            scene=self.scene, x=grid.x.copy(),
            bed_inclination=grid.zeta_c[grid.interior].copy(),
            bed_curvature=grid.kappa_c[grid.interior].copy(),
            bed_horizontal_position=grid.bed_horizontal_position,
            bed_elevation=grid.bed_elevation,
            times=np.array(times, dtype=float), fields=fields,
            gauge_names=g.names, gauge_x=g.x,
            gauge_times=g.times[: g.next] if failure else g.times,
            gauge_fields=_gauge_fields(path, g, failure is not None),
            paths=(path.name,), steps=steps, wall_time=wall_time,
            status="failed" if failure else "completed", failure=failure)


class _NoGauges:
    names: list = []
    x = np.zeros(0)
    times = np.zeros(0)
    next = 0


_NO_GAUGES = _NoGauges()


def run(scene, progress: ProgressCallback | None = None,
        progress_interval: float = 0.25, *, hooks=None) -> RunResult:
    """Run ``scene`` to its end time (or to a blow-up) and return the raw arrays.

    A scene with one medium takes its single-medium path; a mixture, or grains and fluid
    together, take the two-phase path (:mod:`graflow.two_phase`).  Both go through one time
    loop, :func:`graflow.controller.drive`: ``hooks`` (a
    :class:`graflow.controller.RunHooks`; by default those of
    :func:`graflow.controller.hooks_installed`) receives every output time as it is
    reached, resumes from a saved state and stops on request."""
    from graflow.controller import drive

    path, ok = stepper_for(scene)
    end = drive(path, scene.numerics, ok, progress, progress_interval, hooks)
    return finish_run(path, end, scene.numerics, ok)


def stepper_for(scene):
    """The path object :func:`graflow.controller.drive` steps for ``scene`` (its
    ``result`` builds the RunResult of any list of states), and its kernels' success
    code."""
    if needs_two_phase(scene):
        from graflow.two_phase import TwoPhaseStepper

        return TwoPhaseStepper(scene), stepper.OK
    return _LayerStepper(scene, select_path(scene), Grid1D.from_scene(scene)), stepper.OK


def _layer_fields(path: LayerPath, grid: Grid1D, h_min: float, snapshots) -> dict:
    sl = grid.interior
    H = np.array([s[1][sl] for s in snapshots])
    Q = np.array([s[2][sl] for s in snapshots])
    U = 2.0 * H * Q / (H * H + np.maximum(H * H, h_min * h_min))  # as in the kernels
    phi = np.where(H > h_min, path.volume_fraction, 0.0)
    frac = "solid_volume_fraction" if path.layer == "grain_layer" else "fluid_volume_fraction"
    return {f"{path.layer}_thickness": H, f"{path.layer}_velocity": U,
            f"{path.layer}_{frac}": phi}


def _gauge_fields(path: LayerPath, gauges: Gauges, truncated: bool) -> dict:
    if not gauges.names:
        return {}
    k = gauges.next if truncated else gauges.h.shape[1]
    return {f"{path.layer}_thickness": gauges.h[:, :k].copy(),
            f"{path.layer}_velocity": gauges.u[:, :k].copy()}


def _diagnose(code, bad, work, grid, path, t) -> FailureDiagnostic:
    cell, stage = int(bad[0]), int(bad[1])
    hbuf, qbuf = (work[0], work[1]) if stage == 1 else (work[2], work[3])
    j = cell + grid.ng
    if code == stepper.NAN_MOMENTUM:
        h_j = float(hbuf[j])
        variable, value = f"{path.layer}_velocity", float(qbuf[j]) / h_j if h_j else np.nan
    else:
        variable, value = f"{path.layer}_thickness", float(hbuf[j])
    return FailureDiagnostic(time=float(t), cell=cell, x=float(grid.x[cell]),
                             variable=variable, value=value, last_good_time=float(t))
