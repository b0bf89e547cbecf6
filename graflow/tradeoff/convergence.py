"""What a user reads off a two-phase run, and the distance between two runs in those terms:
the Δt and grid convergence studies (workflows/dt_convergence.py,
tests/verification/test_dt_convergence.py).

From the raw fields of :func:`graflow.solver.run` (a :class:`graflow.result.RunResult`):

* the **equivalent thickness of each phase** [m]: grains φ^g h^g + φ^s h^m, fluid
  h^pf + (1 − φ^s) h^m (what a deposit profile or a flow-depth gauge of that phase shows);
* the **grain front** and the **fluid front** [m]: the farthest cell centre where that phase's
  equivalent thickness exceeds ``threshold`` (1 mm by default, as the comparison module),
  and the front of that phase's **body**: the farthest end of its connected stretches above
  ``threshold`` that hold at least 1 % of its Σ h (a residue film a wall drags up, which
  crosses 1 mm every few cells, does not count; the campaign's resolution check reads it);
* the **regime fractions** [-]: the share of the wet cells (any layer thicker than h_min)
  in each of the five flow regimes; and the same over the **cells of the flow** only, those
  where one phase's equivalent thickness exceeds the front ``threshold`` (the cells the
  fronts count): a residue film of a few h_min left behind on a chute or a drum wall is
  wet, and whether its layers are just above or just below h_min decides its regime, so
  the first fraction weighs that residue as much as the flow, the second leaves it out.

:func:`distance` compares a run with a reference of the same scene (its profiles
interpolated onto the reference's cells) over every output time after 0.
"""

from __future__ import annotations

import numpy as np

from graflow.comparison.fronts import body_front, farthest_above

PHASES = ("grains", "fluid")
N_REGIMES = 6  # graflow.variables.FLOW_REGIMES: 0 empty, 1–5 the regimes


def _field(result, name: str) -> np.ndarray:
    fields = result.fields
    if name in fields:
        return np.nan_to_num(np.asarray(fields[name], float))
    return np.zeros((len(result.times), len(result.x)))


def phase_profiles(result) -> dict[str, np.ndarray]:
    """Equivalent thickness of each phase [m], shape (time, cell)."""
    hg, hf = _field(result, "grain_layer_thickness"), _field(result, "fluid_layer_thickness")
    hm = _field(result, "mixture_layer_thickness")
    phi = _field(result, "mixture_layer_solid_volume_fraction")
    phi_g = float(result.scene.grains.volume_fraction) if result.scene.grains else 0.0
    return {"grains": phi_g * hg + phi * hm, "fluid": hf + (1.0 - phi) * hm}


#: share of a profile's Σ h a connected stretch must hold to count for the body front
BODY_SHARE = 0.01


def fronts(result, threshold: float = 1e-3, body: bool = False) -> dict[str, np.ndarray]:
    """Front of each phase [m] per output time (NaN where no cell exceeds ``threshold``):
    the farthest cell thicker than ``threshold``; with ``body``, the front of the phase's
    body (:func:`graflow.comparison.fronts.body_front`, stretches holding BODY_SHARE)."""
    out = {}
    for phase, h in phase_profiles(result).items():
        out[phase] = (np.array([body_front(result.x, row, threshold, BODY_SHARE) for row in h])
                      if body else farthest_above(np.asarray(result.x, float), h, threshold))
    return out


def regime_fractions(result, threshold: float | None = None) -> np.ndarray:
    """Share of the wet cells in each regime code, shape (time, 6) (column 0 is 0); with
    ``threshold`` [m], of the cells where one phase's equivalent thickness exceeds it."""
    regime = np.asarray(result.fields.get("flow_regime", np.zeros((len(result.times), 1))),
                        int)
    if threshold is not None:
        p = phase_profiles(result)
        flow = np.maximum(p["grains"], p["fluid"]) > threshold
        regime = np.where(flow, regime, 0)
    out = np.zeros((regime.shape[0], N_REGIMES))
    for k in range(regime.shape[0]):
        counts = np.bincount(regime[k], minlength=N_REGIMES)[:N_REGIMES].astype(float)
        wet = counts[1:].sum()
        if wet > 0:
            out[k, 1:] = counts[1:] / wet
    return out


def _on_reference_cells(run, profile: np.ndarray, reference) -> np.ndarray:
    """``profile`` (time, cell) of ``run`` at every output time after 0, interpolated onto
    the cell centres of ``reference``."""
    return np.array([np.interp(reference.x, run.x, profile[k])
                     for k in range(1, len(run.times))])


def distance(run, reference, threshold: float = 1e-3) -> dict[str, float]:
    """Distance of ``run`` from ``reference`` (same scene, same output times):

    * ``grains_l1``, ``fluid_l1``: relative L1 of the phase's equivalent-thickness profile,
      Σ|h − h_ref| / Σ|h_ref| over every output time after 0 and every reference cell [-];
    * ``grains_front``, ``fluid_front``: largest front difference over the output times [m]
      (times where only one of the two has a front count as the whole domain length);
    * ``grains_front_body``, ``fluid_front_body``: the same for the fronts of the bodies
      (:func:`fronts` with ``body``: a residue film does not count);
    * ``regimes``: largest difference of a regime fraction over the output times [-];
    * ``regimes_flow``: the same over the cells of the flow (:func:`regime_fractions` with
      ``threshold``) [-].
    """
    if len(run.times) != len(reference.times):
        raise ValueError("the runs have different output times")
    out = {}
    p, p_ref = phase_profiles(run), phase_profiles(reference)
    for phase in PHASES:
        a = _on_reference_cells(run, p[phase], reference)
        b = p_ref[phase][1:]
        norm = np.abs(b).sum()
        out[f"{phase}_l1"] = float(np.abs(a - b).sum() / norm) if norm > 0 else 0.0
    length = float(reference.x[-1] - reference.x[0])
    for suffix, body in (("", False), ("_body", True)):
        f, f_ref = fronts(run, threshold, body), fronts(reference, threshold, body)
        for phase in PHASES:
            a, b = f[phase][1:], f_ref[phase][1:]
            diff = np.where(np.isnan(a) & np.isnan(b), 0.0,
                            np.where(np.isnan(a) | np.isnan(b), length, np.abs(a - b)))
            out[f"{phase}_front{suffix}"] = float(diff.max()) if diff.size else 0.0
    out["regimes"] = float(np.abs(regime_fractions(run)[1:]
                                  - regime_fractions(reference)[1:]).max())
    out["regimes_flow"] = float(np.abs(regime_fractions(run, threshold)[1:]
                                       - regime_fractions(reference, threshold)[1:]).max())
    return out


def observed_orders(errors: list[float], ratio: float = 2.0) -> list[float]:
    """log(e_k/e_{k+1})/log(ratio) of successive errors (NaN where one is 0)."""
    e = np.asarray(errors, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return [float(v) for v in np.log(e[:-1] / e[1:]) / np.log(ratio)]


def richardson_errors(runs: list, reference, ratio: float = 2.0) -> dict[str, dict]:
    """Is a run's Δt error a smooth function of Δt? ``runs`` at time steps falling by
    ``ratio`` from one to the next (same scene, same output times as ``reference``).

    For each phase and each successive pair (coarse c, fine c/ratio), the first-order
    Richardson extrapolation E = (ratio·P_fine − P_coarse)/(ratio − 1) of the
    equivalent-thickness profiles P (every output time after 0, on the reference's cells).
    Where the error is A·Δt + B·Δt² + … this removes the A term. Returned per phase, relative
    to Σ|P_ref| as in :func:`distance`:

    * ``against_reference``: L1 of E − P_ref for each pair; it cannot fall below the
      reference's own error;
    * ``changes``: L1 of E_k − E_{k+1} between successive pairs. These need no reference:
      where the answer depends smoothly on Δt they fall at order 2 (by ratio² per level); where
      it does not (a discrete switch that some Δt take and others do not) they fall no faster
      than the errors themselves;
    * ``run_changes``: L1 of P_k − P_{k+1}, the runs' own successive changes (order 1 where
      the error is first order), to set beside ``changes``.

    So an observed order below 1 at the coarse end, with changes well below the errors and
    falling at about order 2, is a second-order term still large there, not a failure to
    converge. (On graflow's runs, single-medium ones included, they fall at about order 1:
    the limiter, wet/dry cells and stopping friction make the error Lipschitz in Δt but not
    smooth; docs/two-phase.md Section 6.)"""
    p_ref = phase_profiles(reference)
    profiles = [phase_profiles(r) for r in runs]
    out = {}
    for phase in PHASES:
        b = p_ref[phase][1:]
        norm = np.abs(b).sum()
        if norm == 0:
            out[phase] = {"against_reference": [0.0] * (len(runs) - 1),
                          "changes": [0.0] * (len(runs) - 2),
                          "run_changes": [0.0] * (len(runs) - 1)}
            continue
        on_ref = [_on_reference_cells(r, p[phase], reference) for r, p in zip(runs, profiles)]
        ext = [(ratio * fine - coarse) / (ratio - 1.0)
               for coarse, fine in zip(on_ref[:-1], on_ref[1:])]
        out[phase] = {"against_reference": [float(np.abs(e - b).sum() / norm) for e in ext],
                      "changes": [float(np.abs(e0 - e1).sum() / norm)
                                  for e0, e1 in zip(ext[:-1], ext[1:])],
                      "run_changes": [float(np.abs(p0 - p1).sum() / norm)
                                      for p0, p1 in zip(on_ref[:-1], on_ref[1:])]}
    return out
