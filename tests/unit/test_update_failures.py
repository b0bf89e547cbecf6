"""The single-medium stage updates report the first failing cell, whatever the law.

The update loops count failing cells and a second pass finds the first one
(``stepper._first_failure``), so that the loops vectorise. These tests hold them to the rule
the diagnostics rely on: the code and ``bad[BAD_CELL]`` are those of the first interior cell
(in order) whose stage thickness is below round-off (NEGATIVE_THICKNESS, that stage value
kept in ``h_out``), whose combined thickness is negative or NaN, or whose momentum is NaN
or infinite; a run without such a cell returns OK and leaves ``bad`` alone.
"""

import math

import numpy as np
import pytest

from graflow.numerics import stepper as ST
from graflow.numerics.boundary import NG
from graflow.numerics.records import LayerFriction
from graflow.numerics.rows import BAD_CELL
from graflow.physics.laws import COULOMB, MANNING, MU_I, NO_FRICTION

N = 120
H_MIN = 1e-4
DT, DX = 1e-3, 0.01
LAWS = {
    "none": LayerFriction(np.int64(NO_FRICTION), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "manning": LayerFriction(np.int64(MANNING), 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "coulomb": LayerFriction(np.int64(COULOMB), 0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    "mu_i": LayerFriction(np.int64(MU_I), 0.0, 0.0, 0.38, 0.64, 0.279, 1e-3, 0.6),
}


def _arrays(seed):
    rng = np.random.default_rng(seed)
    n_tot = N + 2 * NG
    h = rng.uniform(0.05, 0.2, n_tot)
    q = rng.uniform(-0.1, 0.1, n_tot)
    Hh = rng.uniform(-1e-3, 1e-3, n_tot)
    Hq = rng.uniform(-1e-3, 1e-3, n_tot)
    geo = dict(gs_c=np.full(n_tot, 1.0), gc_c=np.full(n_tot, 9.7), kappa_c=np.zeros(n_tot),
               r_e=np.ones(n_tot + 1), inv_r_c=np.ones(n_tot), hoop=np.zeros(n_tot),
               u_wall=np.zeros(n_tot))
    return h, q, Hh, Hq, geo


def _call(law, h, q, Hh, Hq, geo, a0, a1):
    n_tot = h.shape[0]
    h_out, q_out = np.full(n_tot, -7.0), np.full(n_tot, -7.0)
    kf = np.zeros(n_tot)
    bad = np.full(4, -1, dtype=np.int64)
    fr = LAWS[law]
    g = geo
    if fr.law == NO_FRICTION:
        code = ST._update_frictionless(h, q, h, q, a0, a1, DT, DX, Hh, Hq, g["gs_c"], g["gc_c"],
                                       g["r_e"], g["inv_r_c"], g["hoop"], H_MIN, h_out, q_out,
                                       bad)
    elif fr.law == MANNING:
        code = ST._update_manning(h, q, h, q, a0, a1, DT, DX, Hh, Hq, g["gs_c"], g["gc_c"],
                                  g["r_e"], g["inv_r_c"], g["hoop"], g["u_wall"], H_MIN, 9.81,
                                  fr.manning_n, h_out, q_out, kf, bad)
    else:
        code = ST._update_friction(h, q, h, q, a0, a1, DT, DX, Hh, Hq, g["gs_c"], g["gc_c"],
                                   g["kappa_c"], g["r_e"], g["inv_r_c"], g["hoop"],
                                   g["u_wall"], H_MIN, fr, h_out, q_out, bad)
    return code, bad[BAD_CELL], h_out, q_out


def _expected(h, q, Hh, a0, a1, h_out, q_out):
    """The rule, cell by cell in order (the loops before they counted failures)."""
    lam, neg_tol = DT / DX, -1e-9 * H_MIN
    for i in range(N):
        j = NG + i
        he = h[j] - lam * (Hh[j] - Hh[j - 1])
        if he < neg_tol:
            return ST.NEGATIVE_THICKNESS, i, he
        if not h_out[j] >= 0.0:
            return (ST.NEGATIVE_THICKNESS if h_out[j] < 0.0 else ST.NAN_THICKNESS), i, None
        if math.isnan(q_out[j]) or math.isinf(q_out[j]):
            return ST.NAN_MOMENTUM, i, None
    return ST.OK, -1, None


# where the failures are put: (kind, interior cell) pairs, the first failing one decides
CASES = {
    "clean": [],
    "negative stage first": [("drain", 30), ("nan_q", 70)],
    "nan momentum first": [("nan_q", 11), ("drain", 50)],
    "nan thickness first": [("nan_h", 20), ("drain", 90)],
    "infinite momentum": [("inf_q", 99)],
    "last cell": [("drain", N - 1)],
}


@pytest.mark.parametrize("law", sorted(LAWS))
@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("stage", [(0.0, 1.0), (0.5, 0.5)])
def test_first_failing_cell_is_reported(law, case, stage):
    a0, a1 = stage
    h, q, Hh, Hq, geo = _arrays(3)
    for kind, i in CASES[case]:
        j = NG + i
        if kind == "drain":  # the cell's outflow takes twice what it holds
            Hh[j] = 2.0 * h[j] * DX / DT
            Hh[j - 1] = 0.0
        elif kind == "nan_q":
            q[j] = math.nan
        elif kind == "inf_q":
            q[j] = math.inf
        else:
            h[j] = math.nan
    code, cell, h_out, q_out = _call(law, h, q, Hh, Hq, geo, a0, a1)
    want_code, want_cell, he = _expected(h, q, Hh, a0, a1, h_out, q_out)
    assert (code, cell) == (want_code, want_cell)
    if CASES[case]:
        assert code != ST.OK  # each case holds a failure the loops must see
    if he is not None:
        assert h_out[NG + cell] == he  # the negative stage value is what is kept
    assert np.all(h_out[NG:NG + N] != -7.0)  # every interior cell written
