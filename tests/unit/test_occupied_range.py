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
