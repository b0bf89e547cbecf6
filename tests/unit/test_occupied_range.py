"""graflow.numerics.mixture_stepper._occupied_range: the cells the two-phase update visits.

Cells farther than one cell from every layer of the stage's input U and of the step's start
U0 (ghost cells included) get neither flux nor source; update_stack writes them zero without
visiting them. The range must therefore contain every cell next to a held thickness, count a
NaN as held (a failure must not vanish), and see the ghost cells (periodic or inflow ends)."""

import numpy as np

from graflow.numerics.boundary import NG
from graflow.numerics.mixture_stepper import ROWS, _occupied_range

N = 20
N_TOT = N + 2 * NG


def _states():
    return np.zeros((ROWS, N_TOT)), np.zeros((ROWS, N_TOT))


def test_empty_domain_visits_nothing():
    U, U0 = _states()
    U[1, :] = 3.0  # momentum without thickness holds nothing (the update zeroes it)
    assert _occupied_range(U, U0, NG, N) == (NG, NG)


def test_one_held_cell_and_its_neighbours():
    for k, row in ((NG + 7, 4), (NG, 0), (NG + N - 1, 6)):
        U, U0 = _states()
        U[row, k] = 1e-12
        j0, j1 = _occupied_range(U, U0, NG, N)
        assert (j0, j1) == (max(k - 1, NG), min(k + 2, NG + N))


def test_the_step_start_counts_and_the_union_is_taken():
    U, U0 = _states()
    U[2, NG + 3] = 0.1
    U0[6, NG + 12] = 0.2
    assert _occupied_range(U, U0, NG, N) == (NG + 2, NG + 14)


def test_nan_counts_as_held():
    U, U0 = _states()
    U[4, NG + 9] = np.nan
    assert _occupied_range(U, U0, NG, N) == (NG + 8, NG + 11)


def test_held_ghost_cells_bring_in_the_end_cells():
    # a periodic or inflow end: mass in a ghost cell fluxes into the first interior cell
    U, U0 = _states()
    U[0, NG - 1] = 0.5
    assert _occupied_range(U, U0, NG, N) == (NG, NG + 1)
    U, U0 = _states()
    U[2, NG + N] = 0.5
    assert _occupied_range(U, U0, NG, N) == (NG + N - 1, NG + N)
    # a held ghost two cells out reaches no interior cell: the empty ghost between has zero
    # edges (minmod of an empty cell is 0), so no flux crosses the last face
    U, U0 = _states()
    U[2, NG + N + 1] = 0.5
    j0, j1 = _occupied_range(U, U0, NG, N)
    assert j1 == j0


def test_held_span():
    from graflow.numerics.stepper import held_span

    h = np.zeros(12)
    assert held_span(h) == (12, -1)
    h[3], h[8] = 0.2, np.nan
    assert held_span(h) == (3, 8)
    h[:] = 0.0
    h[0] = 1.0
    assert held_span(h) == (0, 0)


def test_fluxes_over_the_held_faces_equal_the_full_sweep():
    # single-layer and stacked kernels: the faces next to held cells, with zeros elsewhere,
    # give exactly the arrays of the sweep over every face (walls at both ends, a block of
    # fluid in the middle and one at the right wall)
    from graflow.numerics.boundary import WALL
    from graflow.numerics.multilayer import N_FX, fluxes_stack, reconstruct_stack
    from graflow.numerics.single_layer import fluxes, reconstruct
    from graflow.numerics.stepper import held_span

    rng = np.random.default_rng(7)
    h = np.zeros(N_TOT)
    h[8:13] = rng.uniform(0.1, 0.3, 5)
    h[NG + N - 2:] = 0.05
    q = h * rng.uniform(-1, 1, N_TOT)
    gc = np.full(N_TOT + 1, 9.0)
    first, last = held_span(h)
    fa, fb = max(first - 1, NG - 1), min(last + 1, NG + N)
    full, part = [np.full((7, N_TOT), -3.0) for _ in range(2)]
    for out, (a, b) in ((full, (NG - 1, NG + N)), (part, (fa, fb))):
        reconstruct(h, q, 1.3, out[0], out[1], out[2], out[3], out[6])
        fluxes(out[0], out[1], out[2], out[3], gc, 1e-3, False, WALL, WALL, out[4], out[5],
               out[6], a, b)
    faces = slice(NG - 1, NG + N)
    for k in (4, 5, 6):
        assert np.array_equal(full[k, faces], part[k, faces])
    U = np.zeros((ROWS, N_TOT))
    U[4], U[5], U[6], U[7] = 0.6 * h, 0.6 * q, 0.4 * h, 0.4 * q
    results = []
    for a, b in ((NG - 1, NG + N), (fa, fb)):
        UL, UR, H = (np.full((ROWS, N_TOT), -3.0) for _ in range(3))
        R, speed, fx = np.zeros(N_TOT), np.zeros(N_TOT), np.zeros((N_FX, N_TOT))
        present = reconstruct_stack(U, 1.3, UL, UR, np.zeros(N_TOT), 0, 1, N_TOT - 1,
                                    np.zeros((8, N_TOT)), np.zeros(N_TOT, dtype=np.int64), 0,
                                    np.zeros(N_TOT), gc, 1.0 / N, 1e-3,
                                    np.zeros(N_TOT))
        fluxes_stack(UL, UR, gc, 1e-3, WALL, WALL, H, R, speed, present, fx, 0, a, b)
        results.append((H[:, faces].copy(), R[faces].copy(), speed[faces].copy()))
    for x, y in zip(*results):
        assert np.array_equal(x, y)


def test_the_stack_span_joins_the_pairs_spans():
    # one scan of the four thickness rows (mixture_stepper._held_span_stack) gives exactly
    # the join of held_span over each pair, absent pairs, NaN and cells at both ends included
    from graflow.numerics.mixture_stepper import _held_span_stack
    from graflow.numerics.stepper import held_span

    rng = np.random.default_rng(11)
    for trial in range(200):
        U = np.zeros((ROWS, 30))
        for row in rng.choice([0, 2, 4, 6], size=rng.integers(0, 5), replace=True):
            cells = rng.integers(0, 30, size=rng.integers(1, 4))
            U[row, cells] = rng.choice([0.1, np.nan, -1e-12])
        U[1::2] = rng.uniform(-1, 1, (4, 30))  # momenta never count
        spans = [held_span(U[2 * p]) for p in range(4)]
        expected = (min(a for a, _ in spans), max(b for _, b in spans))
        assert _held_span_stack(U) == expected, trial
