"""Helpers shared by the case modules: fronts, regimes and volumes read off run datasets."""

from __future__ import annotations

import numpy as np

THICKNESS = ("grain_layer_thickness", "fluid_layer_thickness", "mixture_layer_thickness")
REGIMES = {"empty": 0, "pure_grains": 1, "pure_fluid": 2, "saturated_mixture": 3,
           "under_saturated": 4, "over_saturated": 5}


def total_thickness(ds):
    return sum(ds[name] for name in THICKNESS if name in ds)


def front(ds, threshold=1e-3, variable=None):
    """Farthest x where the thickness (total, or one variable) exceeds ``threshold``, per
    output time (NaN where nothing does)."""
    h = total_thickness(ds) if variable is None else ds[variable]
    x = ds["x"].values
    wet = h.values > threshold
    return np.array([x[w].max() if w.any() else np.nan for w in wet])


def front_regimes(ds, cells=1, threshold=1e-3):
    """Regime codes of the ``cells`` frontmost cells holding grains (grain layer + mixture
    thicker than ``threshold``) at each output time: a list of arrays (empty: no grains)."""
    regime = ds["flow_regime"].values
    h = ds["grain_layer_thickness"].values + ds["mixture_layer_thickness"].values
    out = []
    for k in range(regime.shape[0]):
        wet = np.where(h[k] > threshold)[0]
        out.append(regime[k, wet[-cells:]] if wet.size else regime[k, :0])
    return out


GRAINY = (REGIMES["pure_grains"], REGIMES["under_saturated"])

#: share of the output times a signature that the paper states "during the flow" must hold at
#: ("most": more than half), rather than at any single one
MOST = 0.5


def share(flags) -> float:
    """Fraction of True among ``flags`` (0 for none)."""
    flags = np.asarray(list(flags), dtype=bool)
    return float(flags.mean()) if flags.size else 0.0


def nearest_time(ds, t):
    """Index of the output time nearest ``t`` [s]."""
    return int(np.argmin(np.abs(np.asarray(ds["time"].values, dtype=float) - t)))


def water_ahead(ds, k, threshold=1e-5):
    """Whether free water (> ``threshold``) lies beyond the grain front at output time k."""
    hg, hm = ds["grain_layer_thickness"].values[k], ds["mixture_layer_thickness"].values[k]
    hf = ds["fluid_layer_thickness"].values[k]
    solid = np.where(hg + hm > 1e-3)[0]
    return bool(solid.size and (hf[solid[-1] + 1:] > threshold).any())


def volumes(ds, phi_g, axisymmetric=False):
    """Grain and fluid volume at every output time: per unit width [m²] in a plane flow,
    ∫ · 2πr dr [m³] in an axisymmetric one."""
    dx = float(ds["x"][1] - ds["x"][0])
    if axisymmetric:
        dx = dx * 2.0 * np.pi * ds["x"]
    zero = 0.0 * next(ds[n] for n in THICKNESS if n in ds)  # (time, x) zeros
    hg = ds.get("grain_layer_thickness", zero)
    hf = ds.get("fluid_layer_thickness", zero)
    # the mixture's phase volumes h^m φ^s, h^m φ^f: its solid fraction is missing (NaN) in
    # films thinner than h_min, which still hold grains and fluid
    hs = ds.get("mixture_layer_grain_equivalent_thickness", zero)
    hw = ds.get("mixture_layer_fluid_equivalent_thickness", zero)
    grains = ((phi_g * hg + hs) * dx).sum("x").values
    fluid = ((hf + hw) * dx).sum("x").values
    return grains, fluid


def fmt(x, digits=4):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"
