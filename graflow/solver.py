"""Solver: binds a validated scene to the numba kernels and runs it.

The scene is flattened here, once, into arrays and floats (the kernels never see pydantic
models); the solver path is chosen from what the scene holds, so a dry collapse never touches
the fluid or mixture machinery.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from graflow.grid import Grid1D
from graflow.numerics import stepper
from graflow.physics.laws import FLUID_BED, GRAIN_BED, bind_friction
from graflow.result import FailureDiagnostic, RunResult

ProgressCallback = Callable[[float, float, int], None]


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


@dataclass(frozen=True)
class LayerPath:
    """One single-medium solver path: which layer, its friction law and flat parameters."""

    name: str  # "pure_fluid" or "pure_grains"
    layer: str  # output-table prefix: "fluid_layer" or "grain_layer"
    law: int
    params: tuple[float, float, float, float, float]
    static_faces: bool
    volume_fraction: float  # φ of the layer's own medium (φ^g, or 1 for the fluid)


def needs_two_phase(scene) -> bool:
    """A scene needs the two-phase path when it holds a mixture or both media."""
    init = scene.initial
    return init.mixture_layer is not None or (
        init.grain_layer is not None and init.fluid_layer is not None)


def integrator(scene) -> str:
    """The time integrator a scene runs with: ``numerics.time_integrator``, where 'auto' is
    'ssp_rk3' on the two-phase path and 'ssp_rk2' on the single-medium paths."""
    name = scene.numerics.time_integrator
    if name == "auto":
        return "ssp_rk3" if needs_two_phase(scene) else "ssp_rk2"
    return name


def grain_law(scene) -> tuple[int, tuple[float, ...]]:
    """Friction law code and its five kernel parameters (zero-padded) of the pure grains
    (graflow.physics.laws.bind_friction in the grain-bed role)."""
    code, params = bind_friction(GRAIN_BED, scene.grains.rheology, scene.grains)
    return code, tuple(params) + (0.0,) * (5 - len(params))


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


class _Gauges:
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


def run(scene, progress: ProgressCallback | None = None,
        progress_interval: float = 0.25) -> RunResult:
    """Run ``scene`` to its end time (or to a blow-up) and return the raw arrays.

    A scene with one medium takes its single-medium path; a mixture, or grains and fluid
    together, take the two-phase path (:mod:`graflow.two_phase`)."""
    if needs_two_phase(scene):
        from graflow.two_phase import run_two_phase

        return run_two_phase(scene, progress, progress_interval)
    wall0 = _time.perf_counter()
    path = select_path(scene)
    grid = Grid1D.from_scene(scene)
    num = scene.numerics
    layer_init = getattr(scene.initial, path.layer)
    n_tot = grid.n + 2 * grid.ng
    h = np.zeros(n_tot)
    q = np.zeros(n_tot)
    h[grid.interior] = layer_init.thickness.evaluate(grid.x)
    q[grid.interior] = h[grid.interior] * layer_init.velocity.evaluate(grid.x)
    work = [np.zeros(n_tot) for _ in range(12)]
    bad = np.zeros(2, dtype=np.int64)
    gauges = _Gauges(scene, grid)

    out_times = num.output_time_array()
    snapshots = [(0.0, h.copy(), q.copy())]
    t, steps, code = 0.0, 0, stepper.OK
    chunk, last_report = 64, wall0
    for t_out in out_times[1:]:
        while t < t_out and code == stepper.OK and steps < num.max_steps:
            c0 = _time.perf_counter()
            t, k, code, gauges.next = stepper.advance(
                h, q, *work, grid.gs_c, grid.gc_c, grid.gc_e, grid.kappa_c,
                grid.wall_offset_left, grid.wall_offset_right, grid.r_e, grid.inv_r_c,
                grid.hoop, grid.u_wall, grid.left, grid.right, grid.dx, num.limiter_theta,
                num.courant, num.h_min, num.gravity, path.law, *path.params,
                path.static_faces, stepper.STAGES[integrator(scene)],
                num.max_step_halvings, t, float(t_out), min(chunk, num.max_steps - steps),
                gauges.idx, gauges.wgt, gauges.times, gauges.next, gauges.h, gauges.u,
                *gauges.scratch, bad)
            steps += k
            elapsed = _time.perf_counter() - c0
            if k > 0 and elapsed < 0.5 * progress_interval:
                chunk = min(chunk * 2, 1 << 22)
            if progress is not None and _time.perf_counter() - last_report >= progress_interval:
                progress(t, num.end_time, steps)
                last_report = _time.perf_counter()
        if code != stepper.OK or t < t_out:
            break
        snapshots.append((float(t_out), h.copy(), q.copy()))
    failure = None
    if code != stepper.OK:
        failure = _diagnose(code, bad, work, grid, path, t)
        if t > snapshots[-1][0]:  # h, q hold the last good state, at time t
            snapshots.append((float(t), h.copy(), q.copy()))
    elif t < num.end_time:
        raise max_steps_error(num, t)
    if progress is not None:
        progress(t, num.end_time, steps)
    fields = _layer_fields(path, grid, num.h_min, snapshots)
    return RunResult(
        scene=scene, x=grid.x.copy(), bed_inclination=grid.zeta_c[grid.interior].copy(),
        bed_curvature=grid.kappa_c[grid.interior].copy(),
        bed_horizontal_position=grid.bed_horizontal_position,
        bed_elevation=grid.bed_elevation,
        times=np.array([s[0] for s in snapshots]), fields=fields,
        gauge_names=gauges.names, gauge_x=gauges.x,
        gauge_times=gauges.times[: gauges.next] if failure else gauges.times,
        gauge_fields=_gauge_fields(path, gauges, failure is not None),
        paths=(path.name,), steps=steps, wall_time=_time.perf_counter() - wall0,
        status="failed" if failure else "completed", failure=failure)


def _layer_fields(path: LayerPath, grid: Grid1D, h_min: float, snapshots) -> dict:
    sl = grid.interior
    H = np.array([s[1][sl] for s in snapshots])
    Q = np.array([s[2][sl] for s in snapshots])
    U = 2.0 * H * Q / (H * H + np.maximum(H * H, h_min * h_min))  # as in the kernels
    phi = np.where(H > h_min, path.volume_fraction, 0.0)
    frac = "solid_volume_fraction" if path.layer == "grain_layer" else "fluid_volume_fraction"
    return {f"{path.layer}_thickness": H, f"{path.layer}_velocity": U,
            f"{path.layer}_{frac}": phi}


def _gauge_fields(path: LayerPath, gauges: _Gauges, truncated: bool) -> dict:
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
