"""The dilatancy fades in with the mixture's thickness (graflow.physics.dilatancy.
dilatancy_weight; docs/two-phase.md, Sections 3.2 and 6): none up to h_on = max(h_min, d), a
weight rising linearly to 1 at 2 h_on on the pore-pressure coefficient E (Eq. 80) and on the
relaxation rate (Eqs. 73–78).

Before, the dilatancy switched on at h_on at once: a tail of the Taylor-Noonan flow thinning
through h^m = d made the answer jump, and a Courant number changed by 1e-12 changed its
grain profile by 7e-4 (relative L1 over the output times); with the weight, by 4.8e-5.
The tests check the weight against its closed form and that the pressure and the relaxation
of a cell go to zero continuously (linearly) as its mixture thins to h_on."""

import numpy as np
import pytest

from graflow.numerics.mixture_sources import bed_pressure, dilatancy_relaxation
from graflow.physics.dilatancy import dilatancy_weight
from graflow.schemas import parse_scene
from graflow.two_phase import parameters

D = 4e-3  # grain diameter [m], above h_min = 1e-4 m: h_on = d
GC = 9.81 * np.cos(np.radians(30.0))


def _params():
    scene = parse_scene({
        "domain": {"length": 1.0, "cells": 4},
        "fluid": {"viscosity": 1e-3},
        "grains": {"diameter": D, "density": 2240.0, "volume_fraction": 0.6,
                   "rheology": {"kind": "coulomb", "friction_angle": 25.0}},
        "mixture": {"dilatancy": True},
        "initial": {"mixture_layer": {"thickness": {"background": 0.01},
                                      "solid_volume_fraction": {"background": 0.6}}},
        "numerics": {"end_time": 0.1}})
    return parameters(scene)


def _cell(hm, phi=0.63, us=2.0):
    # a dense (dilating) sheared mixture without upper layers
    hs, hw = hm * phi, hm * (1.0 - phi)
    return np.array([0.0, 0.0, 0.0, 0.0, hs, hs * us, hw, hw * us])


@pytest.mark.parametrize("h_on", [1e-4, 4e-3])
def test_weight_is_zero_up_to_the_onset_linear_then_one(h_on):
    assert dilatancy_weight(0.0, h_on) == 0.0
    assert dilatancy_weight(h_on, h_on) == 0.0
    for s in (0.1, 0.25, 0.5, 0.9):
        assert dilatancy_weight((1.0 + s) * h_on, h_on) == pytest.approx(s, rel=1e-14)
    assert dilatancy_weight(2.0 * h_on, h_on) == 1.0
    assert dilatancy_weight(10.0 * h_on, h_on) == 1.0


def test_pore_pressure_and_relaxation_vanish_continuously_at_the_onset():
    p = _params()
    # the full dilatancy at 2 d and above: the reference magnitudes
    _, _, pe_full, _ = bed_pressure(_cell(2.0 * D), GC, 0.0, 0.0, p)
    assert pe_full < -1.0  # a sheared dense mixture under suction [Pa]
    pe, dphi = [], []
    for eps in (1e-2, 1e-3, 1e-4, 1e-5):
        e = _cell(D * (1.0 + eps))
        pe.append(bed_pressure(e, GC, 0.0, 0.0, p)[2])
        phi0 = e[4] / (e[4] + e[6])
        dilatancy_relaxation(e, 1e-3, GC, 0.0, 0.0, p)
        dphi.append(phi0 - e[4] / (e[4] + e[6]))
    pe, dphi = np.abs(pe), np.array(dphi)
    assert np.all(dphi > 0.0)  # the dense mixture dilates, ever less
    # linear in ε (the weight), so each tenfold step towards h_on divides both by about 10
    # (within 20 %: p_e and the rate also depend on h^m itself, and p_e is the root of
    # Eqs. 73 and 80 together: at ε = 0.1 the ratio to ε = 0.01 is 7.6, not yet linear)
    for series in (pe, dphi):
        ratios = series[:-1] / series[1:]
        assert np.all((ratios > 8.0) & (ratios < 12.0)), ratios
    # at and below the onset nothing at all
    for hm in (D, 0.5 * D):
        e = _cell(hm)
        before = e.copy()
        assert bed_pressure(e, GC, 0.0, 0.0, p)[2] == 0.0
        dilatancy_relaxation(e, 1e-3, GC, 0.0, 0.0, p)
        assert np.array_equal(e, before)
