"""The two-phase path: binds a scene with a saturated mixture (or with grains and fluid
together) to the stacked kernels of :mod:`graflow.numerics.mixture_stepper`.

The validated scene is flattened here, once, into the kernels' records
(:mod:`graflow.numerics.records`) and the closure record of
:mod:`graflow.numerics.mixture_params`.
"""

from __future__ import annotations

import numpy as np

from graflow.binding import Gauges, courant, finish_run, integrator, limiter_theta
from graflow.compile_ahead import compile_two_phase_ahead
from graflow.grid import Grid1D
from graflow.numerics import mixture_params as MP
from graflow.numerics import mixture_stepper as ms
from graflow.numerics import stepper
from graflow.numerics.records import (PlainStackBed, StackGauges, StackGeometry, StackScheme,
                                      StackWork)
from graflow.numerics.well_balance import is_plain_bed
from graflow.numerics.rows import (GEO_HOOP, GEO_INV_R, GEO_R_FACE, GEO_U_WALL, HF, HG, HS, HW,
                                   N_GEO, QF, QG, QS, QW)
from graflow.physics.laws import BY_CODE, COULOMB, GRAIN_BED, MIXTURE_BED, bind_friction
from graflow.physics.mixture import KOZENY_CARMAN
from graflow.result import FailureDiagnostic, RunResult

ROW_NAMES = ("grain_layer_thickness", "grain_layer_momentum", "fluid_layer_thickness",
             "fluid_layer_momentum", "mixture_grain_volume", "mixture_grain_momentum",
             "mixture_fluid_volume", "mixture_fluid_momentum")


def parameters(scene) -> MP.MixtureParameters:
    """The closure record of the two-phase kernels (graflow.numerics.mixture_params), built
    in a flat array at the positions of its fields."""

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
    # each law's parameters in the slots of their registry names (the grains' diameter and
    # volume fraction of μ(I) are DIAM and PHI_G)
    law, params = (bind_friction(GRAIN_BED, scene.grains.rheology, scene.grains)
                   if scene.grains else (COULOMB, (0.5,)))
    p[MP.GRAIN_LAW] = law
    for par, value in zip(BY_CODE[law].parameters, params):
        if par.name in MP.GRAIN_SLOTS:
            p[MP.GRAIN_SLOTS[par.name]] = value
    law, params = bind_friction(MIXTURE_BED, mix.rheology)
    p[MP.MIX_LAW] = law
    for par, value in zip(BY_CODE[law].parameters, params):
        p[MP.MIX_SLOTS[par.name]] = value
    p[MP.PHI_C], p[MP.K2], p[MP.K3], p[MP.K4] = (mix.critical_volume_fraction, mix.k2, mix.k3,
                                                 mix.k4)
    p[MP.PHI_MAX], p[MP.DILATANCY] = mix.max_volume_fraction, float(mix.dilatancy)
    p[MP.PHI_SETTLE] = mix.settling_volume_fraction
    p[MP.PHI_LO] = mix.min_equilibrium_volume_fraction
    p[MP.SLIP_LIMIT] = float(mix.slip_limit)
    p[MP.INV_RHO_S] = 1.0 / p[MP.RHO_S]
    p[MP.GAMMA] = p[MP.RHO_F] / p[MP.RHO_S]
    p[MP.DRAG_K] = KOZENY_CARMAN * p[MP.ETA] / (p[MP.DIAM] * p[MP.DIAM])
    return MP.MixtureParameters(*map(float, p))


def initial_state(scene, grid: Grid1D) -> np.ndarray:
    """The 8-row stacked state at t = 0 (ghost cells left at zero)."""
    U = np.zeros((ms.ROWS, grid.n + 2 * grid.ng))
    sl, x, init = grid.interior, grid.x, scene.initial
    for row, layer in ((HG, init.grain_layer), (HF, init.fluid_layer)):
        if layer is not None:
            U[row, sl] = layer.thickness.evaluate(x)
            U[row + 1, sl] = U[row, sl] * layer.velocity.evaluate(x)
    m = init.mixture_layer
    if m is not None:
        h = m.thickness.evaluate(x)
        phi = np.where(h > 0, m.solid_volume_fraction.evaluate(x), 0.0)
        U[HS, sl] = h * phi
        U[QS, sl] = U[HS, sl] * m.grain_velocity.evaluate(x)
        U[HW, sl] = h - U[HS, sl]
        U[QW, sl] = U[HW, sl] * m.fluid_velocity.evaluate(x)
    return U


def _velocity(h, q, h_min):
    return 2.0 * h * q / (h * h + np.maximum(h * h, h_min * h_min))  # as in the kernels


def stack_fields(U: np.ndarray, h_min: float, phi_g: float) -> dict[str, np.ndarray]:
    """Output fields from stacked states U of shape (..., 8, n) (interior cells)."""
    hg, hf, hs, hw = U[..., HG, :], U[..., HF, :], U[..., HS, :], U[..., HW, :]
    hm = hs + hw
    with np.errstate(invalid="ignore", divide="ignore"):
        phi_s = np.where(hm > 0, hs / np.where(hm > 0, hm, 1.0), 0.0)
    return {
        "grain_layer_thickness": hg,
        "grain_layer_velocity": _velocity(hg, U[..., QG, :], h_min),
        "grain_layer_solid_volume_fraction": np.where(hg > h_min, phi_g, 0.0),
        "fluid_layer_thickness": hf,
        "fluid_layer_velocity": _velocity(hf, U[..., QF, :], h_min),
        "fluid_layer_fluid_volume_fraction": np.where(hf > h_min, 1.0, 0.0),
        "mixture_layer_thickness": hm,
        "mixture_layer_solid_volume_fraction": phi_s,
        "mixture_layer_grain_velocity": _velocity(hs, U[..., QS, :], h_min),
        "mixture_layer_fluid_velocity": _velocity(hw, U[..., QW, :], h_min),
    }


class TwoPhaseStepper:
    """The two-phase path as :func:`graflow.controller.drive` steps it: the state is the
    8-row stack with ghost cells, the gauges sample all 8 rows."""

    def __init__(self, scene):

        self.scene, self.num = scene, scene.numerics
        self.compiled_ahead = None  # what compile_two_phase_ahead did (prepare)
        self._time_loop = None  # advance_stack for these records (mixture_stepper.time_loop)
        self.grid = grid = Grid1D.from_scene(scene)
        self.p = parameters(scene)
        self.U = initial_state(scene, grid)
        self.w = ms.work_arrays(self.U.shape[1])
        # edge weights, 1/r at cells, hoop weight, bed velocity (graflow.grid)
        geo = np.zeros((N_GEO, self.U.shape[1] + 1))
        geo[GEO_R_FACE], geo[GEO_INV_R, :-1], geo[GEO_HOOP, :-1], geo[GEO_U_WALL, :-1] = (
            grid.r_e, grid.inv_r_c, grid.hoop, grid.u_wall)
        self.geo = geo
        self.bad = np.zeros(3, dtype=np.int64)  # BAD_CELL, BAD_BUFFER, BAD_ROW
        self.gauges = Gauges(scene, grid)
        self.g_out = np.zeros((ms.ROWS, len(self.gauges.names), len(self.gauges.times)))
        self.gs0, self.gs1 = (np.zeros((ms.ROWS, len(self.gauges.names))) for _ in range(2))
        self.stages = stepper.STAGES[integrator(scene)]
        # the kernel's records (graflow.numerics.records), built once per run on the arrays
        # above (the kernel works in place on them)
        w, num, g = self.w, self.num, self.gauges
        self.records = (
            StackWork(w["U1"], w["U2"], w["UL"], w["UR"], w["H"], w["R"], w["speed"], w["sc"],
                      w["kf"], w["e"], self.bad),
            (PlainStackBed if is_plain_bed(grid.gs_c, grid.gc_e, False) else StackGeometry)(
                grid.gs_c, grid.gc_c, grid.gc_e, grid.kappa_c, geo, grid.wall_offset_left,
                grid.wall_offset_right, int(grid.left), int(grid.right), float(grid.dx)),
            StackScheme(limiter_theta(scene), courant(scene), int(self.stages),
                        int(num.max_step_halvings)),
            self.p,
            StackGauges(g.idx, g.wgt, g.times, self.g_out, self.gs0, self.gs1))

    @property
    def gauge_next(self) -> int:
        return self.gauges.next

    def prepare(self) -> None:
        """Before the first output (whose diagnostics a first run would compile on one
        core): a first run compiles its kernels on two (graflow.compile_ahead)."""
        if self.compiled_ahead is None:
            self.compiled_ahead = compile_two_phase_ahead(self)

    def advance(self, t: float, t_end: float, max_steps: int) -> tuple[float, int, int]:
        self.prepare()  # done by controller.drive; a path stepped directly does it here
        if self._time_loop is None:
            self._time_loop = ms.time_loop(self.U, self.records)
            ms.bind_kernels(self.U, self.records)  # after the helper: loads its entry
        gauges = self.gauges
        t, k, code, gauges.next = self._time_loop(self.U, *self.records, t, t_end, max_steps,
                                                  gauges.next, ms.update_stack, ms._stage)
        return t, k, code

    def state(self) -> np.ndarray:
        return self.U.copy()

    def load(self, state: np.ndarray) -> None:
        self.U[:] = state

    def gauge_state(self) -> np.ndarray:
        return self.g_out

    def load_gauges(self, raw: np.ndarray, count: int) -> None:
        self.g_out[:] = raw
        self.gauges.next = int(count)

    def diagnose(self, code: int, t: float) -> FailureDiagnostic:
        cell, stage, row = (int(v) for v in self.bad)
        buf = self.w["U1"] if stage == 1 else self.w["U2"]
        return FailureDiagnostic(time=float(t), cell=cell, x=float(self.grid.x[cell]),
                                 variable=ROW_NAMES[row],
                                 value=float(buf[row, cell + self.grid.ng]),
                                 last_good_time=float(t))

    def result(self, times, states, steps: int, wall_time: float,
               failure: FailureDiagnostic | None, gauges: bool = True) -> RunResult:
        """The RunResult of the output times ``times`` (full states ``states``)."""
        grid, num, p = self.grid, self.num, self.p
        interior = np.array([s[:, grid.interior] for s in states])
        phi_g = p[MP.PHI_G]
        fields = stack_fields(interior, num.h_min, phi_g)
        fields.update(_diagnostic_fields(interior, grid, p))
        g = self.gauges
        g_fields = {}
        if gauges and g.names:
            k = g.next if failure else len(g.times)
            series = np.moveaxis(self.g_out[:, :, :k], 2, 0)  # (time, 8, station): stations as cells
            g_fields = {name: np.ascontiguousarray(v.T)  # (station, time)
                        for name, v in stack_fields(series, num.h_min, phi_g).items()}
        names = g.names if gauges else []
        return RunResult(
            scene=self.scene, x=grid.x.copy(),
            bed_inclination=grid.zeta_c[grid.interior].copy(),
            bed_curvature=grid.kappa_c[grid.interior].copy(),
            bed_horizontal_position=grid.bed_horizontal_position,
            bed_elevation=grid.bed_elevation, times=np.array(times, dtype=float),
            fields=fields, gauge_names=names, gauge_x=g.x if gauges else np.zeros(0),
            gauge_times=(g.times[: g.next] if failure else g.times) if gauges else np.zeros(0),
            gauge_fields=g_fields, paths=("two_phase",), steps=steps, wall_time=wall_time,
            status="failed" if failure else "completed", failure=failure)


def run_two_phase(scene, progress=None, progress_interval: float = 0.25, *,
                  hooks=None) -> RunResult:
    """Run a scene through the two-phase path (see :func:`graflow.solver.run`); a
    single-medium scene too (the degeneracy tests compare the two paths)."""
    from graflow.controller import drive

    path = TwoPhaseStepper(scene)
    end = drive(path, scene.numerics, ms.OK, progress, progress_interval, hooks)
    return finish_run(path, end, scene.numerics, ms.OK)


def diagnostics_types(grid: Grid1D, p) -> tuple:
    """The numba argument types :func:`_diagnostic_fields` calls
    ``mixture_stepper.diagnostics`` with (graflow.compile_ahead compiles it for them)."""
    from numba import typeof

    n = grid.n
    row, codes = np.zeros((1, n)), np.zeros((1, n), dtype=np.int8)
    return tuple(typeof(v) for v in (np.zeros((ms.ROWS, n + 2 * grid.ng)), grid.gc_c,
                                     grid.kappa_c, grid.u_wall, p, grid.ng, row[0], row[0],
                                     codes[0]))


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
