"""The quasi-linear form of the two-phase system (graflow.numerics.quasi_linear), the basis of
workflows/hyperbolicity_map.py: its eigenvalues against closed forms, and the loss of
hyperbolicity of a Taylor-Noonan state that needs both groups of non-conservative products."""

import math

import numpy as np

from graflow.numerics.quasi_linear import (interplay_matrix, quasi_linear_eigenvalues,
                                           state_from_fields)

H_MIN = 1e-4
GAMMA, PHI_G = 1000.0 / 2241.0, 0.63  # the Taylor-Noonan grains


def test_a_pure_fluid_layer_has_the_shallow_water_speeds():
    h, u, gc = 0.05, 1.3, 9.81 * math.cos(math.radians(30.0))
    U = np.array([0.0, 0.0, h, h * u, 0.0, 0.0, 0.0, 0.0])
    ev = quasi_linear_eigenvalues(U, gc, GAMMA, PHI_G, H_MIN)
    assert np.all(ev.imag == 0.0)
    ev = np.sort(ev.real)
    c = math.sqrt(gc * h)
    # the Jacobian by central differences with relative step 1e-6: errors ≈ 1e-6 relative
    assert abs(ev[-2] - (u - c)) < 1e-5 and abs(ev[-1] - (u + c)) < 1e-5
    assert np.all(np.abs(ev[:-2]) < 1e-9)  # the empty pairs' rows are zero


def test_no_interplay_without_a_mixture_thicker_than_h_min():
    U = np.array([0.01, 0.0, 0.0, 0.0, 0.5 * H_MIN, 0.0, 0.4 * H_MIN, 0.0])
    assert not interplay_matrix(U, 9.81, GAMMA, PHI_G, H_MIN).any()


def test_the_taylor_noonan_run_out_state_needs_both_interplays_to_lose_hyperbolicity():
    # cell 440 (x = 11.01 m) at t = 2.5 s of graflow's Taylor-Noonan run at Courant 0.0125
    # (1650 cells, the eighth session's main; rounded to 1e-6 m and m² s-1): 7.6 mm of pure
    # grains over 35.2 mm of mixture at φ^s = 0.565, all at about 4 m/s, on the flat run-out
    U = np.array([0.007621, 0.030655, 0.0, 0.0, 0.019873, 0.079936, 0.015325, 0.062415])
    imag = [float(np.abs(quasi_linear_eigenvalues(U, 9.81, GAMMA, PHI_G, H_MIN, **kw)
                         .imag).max())
            for kw in ({}, {"phased": False}, {"layered": False})]
    # measured 0.114 m/s (a complex pair; workflows/hyperbolicity_map.py reports 0.11–0.13
    # m/s over the run); either group off leaves real eigenvalues (0 to round-off)
    assert 0.05 < imag[0] < 0.2, imag
    assert imag[1] < 1e-6 and imag[2] < 1e-6, imag


def test_state_from_fields_inverts_the_written_variables():
    U = np.array([0.002, 0.003, 0.001, -0.0005, 0.012, 0.024, 0.008, 0.02])
    hm = U[4] + U[6]
    fields = {
        "grain_layer_thickness": [[U[0]]], "grain_layer_velocity": [[U[1] / U[0]]],
        "fluid_layer_thickness": [[U[2]]], "fluid_layer_velocity": [[U[3] / U[2]]],
        "mixture_layer_thickness": [[hm]],
        "mixture_layer_solid_volume_fraction": [[U[4] / hm]],
        "mixture_layer_grain_velocity": [[U[5] / U[4]]],
        "mixture_layer_fluid_velocity": [[U[7] / U[6]]],
    }
    assert np.allclose(state_from_fields(fields, 0, 0), U, rtol=1e-14, atol=0.0)
