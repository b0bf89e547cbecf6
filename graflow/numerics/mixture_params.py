"""Layout of the flat parameter vector of the two-phase kernels (built once by the solver
from the validated scene; kernels index it with these constants)."""

G, H_MIN, PHI_G, RHO_S, RHO_F, ETA, DIAM, MANNING = 0, 1, 2, 3, 4, 5, 6, 7
GRAIN_LAW, GRAIN_P0, GRAIN_P1, GRAIN_P2 = 8, 9, 10, 11  # pure-grain / interface friction
MIX_LAW, MIX_P0, MIX_P1, MIX_P2 = 12, 13, 14, 15  # basal friction of the mixture grains
PHI_C, K2, K3, K4, PHI_MAX, DILATANCY, PHI_SETTLE, SLIP_LIMIT = 16, 17, 18, 19, 20, 21, 22, 23
# derived once from the above (so that kernels multiply instead of divide): 1/ρ^s*, γ = ρ^f*/ρ^s*,
# and the drag prefactor 150 η/d² of C^d = 150 η (φ^s)²/(φ^f d²) (Eq. 7; the 150 is
# physics.mixture.KOZENY_CARMAN)
INV_RHO_S, GAMMA, DRAG_K = 24, 25, 26
# floor φ_lo of the equilibrium packing φ^eq (graflow.physics.dilatancy)
PHI_LO = 27
N_PARAMS = 28

# friction-law codes: graflow.physics.laws (the registry)
from graflow.physics.laws import MU_IV  # noqa: E402,F401
