"""The two-phase path: binds a scene with a saturated mixture (or with grains and fluid
together) to the stacked kernels of :mod:`graflow.numerics.mixture_stepper`.

The validated scene is flattened here, once, into the parameter vector laid out by
:mod:`graflow.numerics.mixture_params`.
"""

from __future__ import annotations

import time as _time

import numpy as np

from graflow.grid import Grid1D
from graflow.numerics import mixture_params as MP
from graflow.numerics import mixture_stepper as ms
from graflow.numerics import stepper
from graflow.physics.laws import MIXTURE_BED, bind_friction
from graflow.physics.mixture import KOZENY_CARMAN
from graflow.result import FailureDiagnostic, RunResult

ROW_NAMES = ("grain_layer_thickness", "grain_layer_momentum", "fluid_layer_thickness",
             "fluid_layer_momentum", "mixture_grain_volume", "mixture_grain_momentum",
             "mixture_fluid_volume", "mixture_fluid_momentum")


def parameters(scene) -> np.ndarray:
    """The flat parameter vector of the two-phase kernels."""
    from graflow.solver import grain_law

    from graflow.schemas import Fluid, Grains

    mix, num = scene.mixture, scene.numerics
    # a single-medium scene run through this path (degeneracy tests) lacks one section; the
    # stand-in's values never act, since that medium is absent everywhere
    grains = scene.grains or Grains(diameter=1e-3, rheology={"kind": "coulomb",
                                                              "friction_angle": 30.0})
    fluid = scene.fluid or Fluid()
    p = np.zeros(MP.N_PARAMS)
    p[MP.G], p[MP.H_MIN] = num.gravity, num.h_min
    p[MP.PHI_G], p[MP.RHO_S], p[MP.DIAM] = grains.volume_fraction, grains.density, grains.diameter
    p[MP.RHO_F], p[MP.ETA], p[MP.MANNING] = fluid.density, fluid.viscosity, fluid.manning_n
    law, params = grain_law(scene) if scene.grains else (stepper.COULOMB, (0.5, 0, 0, 0, 0))
    p[MP.GRAIN_LAW] = law
    p[MP.GRAIN_P0], p[MP.GRAIN_P1], p[MP.GRAIN_P2] = params[:3]
    law, params = bind_friction(MIXTURE_BED, mix.rheology)
    p[MP.MIX_LAW] = law
    p[[MP.MIX_P0, MP.MIX_P1, MP.MIX_P2][:len(params)]] = params
    p[MP.PHI_C], p[MP.K2], p[MP.K3], p[MP.K4] = (mix.critical_volume_fraction, mix.k2, mix.k3,
                                                 mix.k4)
    p[MP.PHI_MAX], p[MP.DILATANCY] = mix.max_volume_fraction, float(mix.dilatancy)
    p[MP.PHI_SETTLE] = mix.settling_volume_fraction
    p[MP.PHI_LO] = mix.min_equilibrium_volume_fraction
    p[MP.SLIP_LIMIT] = float(mix.slip_limit)
    p[MP.INV_RHO_S] = 1.0 / p[MP.RHO_S]
    p[MP.GAMMA] = p[MP.RHO_F] / p[MP.RHO_S]
    p[MP.DRAG_K] = KOZENY_CARMAN * p[MP.ETA] / (p[MP.DIAM] * p[MP.DIAM])
    return p


def initial_state(scene, grid: Grid1D) -> np.ndarray:
    """The 8-row stacked state at t = 0 (ghost cells left at zero)."""
    U = np.zeros((ms.ROWS, grid.n + 2 * grid.ng))
    sl, x, init = grid.interior, grid.x, scene.initial
    for row, layer in ((0, init.grain_layer), (2, init.fluid_layer)):
        if layer is not None:
            U[row, sl] = layer.thickness.evaluate(x)
            U[row + 1, sl] = U[row, sl] * layer.velocity.evaluate(x)
    m = init.mixture_layer
    if m is not None:
        h = m.thickness.evaluate(x)
        phi = np.where(h > 0, m.solid_volume_fraction.evaluate(x), 0.0)
        U[4, sl] = h * phi
        U[5, sl] = U[4, sl] * m.grain_velocity.evaluate(x)
        U[6, sl] = h - U[4, sl]
        U[7, sl] = U[6, sl] * m.fluid_velocity.evaluate(x)
    return U


def _velocity(h, q, h_min):
    return 2.0 * h * q / (h * h + np.maximum(h * h, h_min * h_min))  # as in the kernels


def stack_fields(U: np.ndarray, h_min: float, phi_g: float) -> dict[str, np.ndarray]:
    """Output fields from stacked states U of shape (..., 8, n) (interior cells)."""
    hg, hf, hs, hw = U[..., 0, :], U[..., 2, :], U[..., 4, :], U[..., 6, :]
    hm = hs + hw
    with np.errstate(invalid="ignore", divide="ignore"):
        phi_s = np.where(hm > 0, hs / np.where(hm > 0, hm, 1.0), 0.0)
    return {
        "grain_layer_thickness": hg,
        "grain_layer_velocity": _velocity(hg, U[..., 1, :], h_min),
        "grain_layer_solid_volume_fraction": np.where(hg > h_min, phi_g, 0.0),
        "fluid_layer_thickness": hf,
        "fluid_layer_velocity": _velocity(hf, U[..., 3, :], h_min),
        "fluid_layer_fluid_volume_fraction": np.where(hf > h_min, 1.0, 0.0),
        "mixture_layer_thickness": hm,
        "mixture_layer_solid_volume_fraction": phi_s,
        "mixture_layer_grain_velocity": _velocity(hs, U[..., 5, :], h_min),
        "mixture_layer_fluid_velocity": _velocity(hw, U[..., 7, :], h_min),
    }


def run_two_phase(scene, progress=None, progress_interval: float = 0.25) -> RunResult:
    """Run a two-phase scene (see :func:`graflow.solver.run`)."""
    from graflow.solver import _Gauges, integrator

    wall0 = _time.perf_counter()
    grid = Grid1D.from_scene(scene)
    num = scene.numerics
    p = parameters(scene)
    U = initial_state(scene, grid)
    w = ms.work_arrays(U.shape[1])
    # edge weights, 1/r at cells, hoop weight, bed velocity (graflow.grid)
    geo = np.zeros((4, U.shape[1] + 1))
    geo[0], geo[1, :-1], geo[2, :-1], geo[3, :-1] = (grid.r_e, grid.inv_r_c, grid.hoop,
                                                     grid.u_wall)
    bad = np.zeros(3, dtype=np.int64)
    gauges = _Gauges(scene, grid)
    g_out = np.zeros((ms.ROWS, len(gauges.names), len(gauges.times)))
    gs0, gs1 = (np.zeros((ms.ROWS, len(gauges.names))) for _ in range(2))
    snapshots = [(0.0, U[:, grid.interior].copy())]
    t, steps, code = 0.0, 0, ms.OK
    chunk, last = 64, wall0
    for t_out in num.output_time_array()[1:]:
        while t < t_out and code == ms.OK and steps < num.max_steps:
            c0 = _time.perf_counter()
            t, k, code, gauges.next = ms.advance_stack(
                U, w["U1"], w["U2"], w["UL"], w["UR"], w["H"], w["R"], w["speed"], w["sc"],
                w["kf"], w["e"], grid.gs_c, grid.gc_c, grid.gc_e, grid.kappa_c, geo,
                grid.wall_offset_left, grid.wall_offset_right, grid.left, grid.right,
                grid.dx, num.limiter_theta, num.courant, p, stepper.STAGES[integrator(scene)],
                num.max_step_halvings, t, float(t_out),
                min(chunk, num.max_steps - steps), gauges.idx, gauges.wgt, gauges.times,
                gauges.next, g_out, gs0, gs1, bad)
            steps += k
            if k > 0 and _time.perf_counter() - c0 < 0.5 * progress_interval:
                chunk = min(chunk * 2, 1 << 22)
            if progress is not None and _time.perf_counter() - last >= progress_interval:
                progress(t, num.end_time, steps)
                last = _time.perf_counter()
        if code != ms.OK or t < t_out:
            break
        snapshots.append((float(t_out), U[:, grid.interior].copy()))
    failure = None
    if code != ms.OK:
        cell, stage, row = (int(v) for v in bad)
        buf = w["U1"] if stage == 1 else w["U2"]
        failure = FailureDiagnostic(time=float(t), cell=cell, x=float(grid.x[cell]),
                                    variable=ROW_NAMES[row],
                                    value=float(buf[row, cell + grid.ng]),
                                    last_good_time=float(t))
        if t > snapshots[-1][0]:
            snapshots.append((float(t), U[:, grid.interior].copy()))
    elif t < num.end_time:
        from graflow.solver import max_steps_error

        raise max_steps_error(num, t)
    if progress is not None:
        progress(t, num.end_time, steps)
    states = np.array([s[1] for s in snapshots])
    phi_g = p[MP.PHI_G]
    fields = stack_fields(states, num.h_min, phi_g)
    fields.update(_diagnostic_fields(states, grid, p))
    g_fields = {}
    if gauges.names:
        k = gauges.next if failure else len(gauges.times)
        series = np.moveaxis(g_out[:, :, :k], 2, 0)  # (time, 8, station): stations as cells
        g_fields = {name: np.ascontiguousarray(v.T)  # (station, time)
                    for name, v in stack_fields(series, num.h_min, phi_g).items()}
    return RunResult(
        scene=scene, x=grid.x.copy(), bed_inclination=grid.zeta_c[grid.interior].copy(),
        bed_curvature=grid.kappa_c[grid.interior].copy(),
        bed_horizontal_position=grid.bed_horizontal_position, bed_elevation=grid.bed_elevation,
        times=np.array([s[0] for s in snapshots]), fields=fields, gauge_names=gauges.names,
        gauge_x=gauges.x, gauge_times=gauges.times[: gauges.next] if failure else gauges.times,
        gauge_fields=g_fields, paths=("two_phase",), steps=steps,
        wall_time=_time.perf_counter() - wall0,
        status="failed" if failure else "completed", failure=failure)


def _diagnostic_fields(states: np.ndarray, grid: Grid1D, p: np.ndarray) -> dict:
    nt, n = states.shape[0], grid.n
    p_b, p_e = np.zeros((nt, n)), np.zeros((nt, n))
    regime = np.zeros((nt, n), dtype=np.int8)
    full = np.zeros((ms.ROWS, n + 2 * grid.ng))
    for k in range(nt):
        full[:, grid.interior] = states[k]
        ms.diagnostics(full, grid.gc_c, grid.kappa_c, grid.u_wall, p, grid.ng, p_b[k], p_e[k], regime[k])
    return {"basal_particle_pressure": p_b, "basal_excess_pore_pressure": p_e,
            "flow_regime": regime}
