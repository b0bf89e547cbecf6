"""Named rows of the stacked two-phase state, of its geometry array, and the flow-regime codes.

The stacked state ``U`` (and its edge values, fluxes and per-cell copies) has 8 rows, four
(h, q) pairs (:mod:`graflow.numerics.multilayer`); each thickness-like row is even and its
momentum follows it:

=====  =====  ===========================  ======================
row    name   variable                     per unit
=====  =====  ===========================  ======================
0      HG     h^g (pure-grain layer)       m (per unit φ^g)
1      QG     h^g ū^g                      m² s⁻¹
2      HF     h^pf (pure-fluid layer)      m
3      QF     h^pf ū^pf                    m² s⁻¹
4      HS     h^m φ^s (mixture grains)     m
5      QS     h^m φ^s ū^s                  m² s⁻¹
6      HW     h^m φ^f (mixture fluid)      m
7      QW     h^m φ^f ū^f                  m² s⁻¹
=====  =====  ===========================  ======================

Numba treats these module-level integers as compile-time constants: ``U[HS, j]`` compiles to
the same code as ``U[4, j]``.
"""

HG, QG, HF, QF, HS, QS, HW, QW = range(8)
ROWS = 8

#: rows of the geometry array ``geo`` of the two-phase kernels (graflow.grid): the face
#: weight r_e (1 on a plane), 1/r at the cell centre, the hoop coefficient of the
#: axisymmetric pressure source, and the bed's tangential velocity (the rotating drum)
GEO_R_FACE, GEO_INV_R, GEO_HOOP, GEO_U_WALL = range(4)
N_GEO = 4

#: slots of the failure record ``bad`` the steppers fill when a stage fails: the offending
#: interior cell, the work buffer holding its values (1: U1, 2: U2) and the offending row
BAD_CELL, BAD_BUFFER, BAD_ROW = range(3)

#: flow-regime codes of the ``flow_regime`` output (its CF flag_values); the names are its
#: flag_meanings (graflow.variables.FLOW_REGIMES is this tuple)
EMPTY, PURE_GRAINS, PURE_FLUID, SATURATED, UNDER_SATURATED, OVER_SATURATED = range(6)
REGIME_NAMES: tuple[str, ...] = ("empty", "pure_grains", "pure_fluid", "saturated_mixture",
                                 "under_saturated", "over_saturated")
