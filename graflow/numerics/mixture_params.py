"""The closure parameters ``p`` of the two-phase kernels: the record
:class:`MixtureParameters` (built once by :func:`graflow.two_phase.parameters` from the
validated scene), whose fields the kernels read by name (``p.phi_c``); the constants below
are the position of each field (``p[PHI_C]`` is ``p.phi_c``).

Each friction law's parameters have slots of their own, named as in the registry
(graflow.physics.laws.FRICTION_LAWS[kind].parameters): a slot never changes meaning with the
law, and the slots of a law not in use are 0. ``GRAIN_*``: the pure grains' basal friction
and the friction between the grain layer and the mixture; ``MIX_*``: the mixture grains'
basal friction. The law codes are stored as floats.
"""

from typing import NamedTuple

G, H_MIN, PHI_G, RHO_S, RHO_F, ETA, DIAM, MANNING = 0, 1, 2, 3, 4, 5, 6, 7
GRAIN_LAW, GRAIN_TAN_DELTA, GRAIN_MU1, GRAIN_MU2, GRAIN_I0 = 8, 9, 10, 11, 12
MIX_LAW, MIX_TAN_DELTA, MIX_MU1, MIX_MU2, MIX_I0 = 13, 14, 15, 16, 17
PHI_C, K2, K3, K4, PHI_MAX, DILATANCY, PHI_SETTLE, SLIP_LIMIT = 18, 19, 20, 21, 22, 23, 24, 25
# derived once from the above (so that kernels multiply instead of divide): 1/ρ^s*, γ = ρ^f*/ρ^s*,
# and the drag prefactor 150 η/d² of C^d = 150 η (φ^s)²/(φ^f d²) (Eq. 7; the 150 is
# physics.mixture.KOZENY_CARMAN)
INV_RHO_S, GAMMA, DRAG_K = 26, 27, 28
# floor φ_lo of the equilibrium packing φ^eq (graflow.physics.dilatancy)
PHI_LO = 29
N_PARAMS = 30

#: the slot of each registry parameter of the grain-bed/interface and mixture-bed laws
#: (the grains' diameter and volume fraction of μ(I) are DIAM and PHI_G)
GRAIN_SLOTS = {"tan_delta": GRAIN_TAN_DELTA, "mu1": GRAIN_MU1, "mu2": GRAIN_MU2,
               "i0": GRAIN_I0}
MIX_SLOTS = {"tan_delta": MIX_TAN_DELTA, "mu1": MIX_MU1, "mu2": MIX_MU2, "i0": MIX_I0}


class MixtureParameters(NamedTuple):
    """The two-phase closures, in the order of the constants above: g, h_min, φ^g (the pure
    grains' volume fraction), ρ^s*, ρ^f*, η^f, d, Manning n; the pure grains' (and the
    interface's) law code and parameters; the mixture grains' law code and parameters; φ^c,
    K2, K3, K4, φ_max, dilatancy (1 on, 0 off), the settling fraction, slip limit (1 on, 0
    off), 1/ρ^s*, γ = ρ^f*/ρ^s*, 150 η/d², φ_lo."""

    gravity: float
    h_min: float
    phi_g: float
    rho_s: float
    rho_f: float
    eta: float
    diameter: float
    manning_n: float
    grain_law: float
    grain_tan_delta: float
    grain_mu1: float
    grain_mu2: float
    grain_i0: float
    mix_law: float
    mix_tan_delta: float
    mix_mu1: float
    mix_mu2: float
    mix_i0: float
    phi_c: float
    k2: float
    k3: float
    k4: float
    phi_max: float
    dilatancy: float
    phi_settle: float
    slip_limit: float
    inv_rho_s: float
    gamma: float
    drag_k: float
    phi_lo: float


assert len(MixtureParameters._fields) == N_PARAMS
assert MixtureParameters._fields[PHI_LO] == "phi_lo" and MixtureParameters._fields[G] == "gravity"

# friction-law codes: graflow.physics.laws (the registry)
from graflow.physics.laws import MU_IV  # noqa: E402,F401
