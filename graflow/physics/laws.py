"""The friction-law registry: every basal and inter-layer friction law, registered once.

Each :class:`FrictionLaw` holds the kernel code the steppers branch on, the roles it may play
(the fluid layer's bed, the pure grains' bed and the interface between layers, the mixture
grains' bed), its parameters in the order the kernels read them (name, units, meaning), the
schema fields it is bound from, its coefficient formula (written once here; the schemas'
vectorised ``friction_coefficient`` call it), the implicit friction step of a single layer,
and the test that verifies that step against a closed form or an ODE.

:func:`bind_friction` turns a validated rheology (any object with a ``kind`` and the schema's
fields) into ``(code, parameters)`` for one role and raises :class:`UnknownFrictionLawError`
for a kind the registry does not hold or that the role does not accept. The kernels test the
codes they accept one by one and return NaN for any other, which the steppers report as a
blown-up run; binding makes that unreachable.

Adding a law (docs/contributing.md): its coefficient and velocity functions in
:mod:`graflow.physics.friction` (or :mod:`graflow.physics.mixture`), one entry in
:data:`FRICTION_LAWS`, a schema model with the same ``kind``, its branch in the kernels that
play its roles, and its verification test.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from graflow.physics.friction import (coulomb_velocity, manning_velocity,
                                      mu_i_velocity, mu_of_inertial_number)
from graflow.physics.mixture import mu_iv_velocity, mu_of_viscous_number

# kernel codes (graflow.numerics.stepper and graflow.numerics.mixture_sources branch on them)
NO_FRICTION, MANNING, COULOMB, MU_I, MU_IV = 0, 1, 2, 3, 4

#: the roles a law can play
FLUID_BED = "fluid_bed"        # the pure-fluid layer on the bed (Eq. 71)
GRAIN_BED = "grain_bed"        # the pure-grain layer on the bed (Eqs. 68, 82)
INTERFACE = "interface"        # between the pure-grain layer and the mixture (Eqs. 48–49)
MIXTURE_BED = "mixture_bed"    # the mixture grains on the bed (Eq. 86)
ROLES = (FLUID_BED, GRAIN_BED, INTERFACE, MIXTURE_BED)


@dataclass(frozen=True)
class LawParameter:
    """One kernel parameter of a law: its name, units (UDUNITS) and meaning."""

    name: str
    units: str
    meaning: str


@dataclass(frozen=True)
class FrictionLaw:
    """One friction law (see the module docstring)."""

    kind: str
    code: int
    roles: frozenset[str]
    equations: str
    parameters: tuple[LawParameter, ...]
    schema_fields: tuple[str, ...]
    bind: Callable[..., tuple[float, ...]]
    coefficient: Callable | None
    velocity: Callable | None
    verification: str


class UnknownFrictionLawError(ValueError):
    """A rheology kind the registry does not hold, or one its role does not accept."""


def _bind_none(rheology, grains=None) -> tuple[float, ...]:
    return ()


def _bind_manning(fluid, grains=None) -> tuple[float, ...]:
    return (float(fluid.manning_n),)


def _bind_coulomb(rheology, grains=None) -> tuple[float, ...]:
    return (float(np.tan(np.radians(rheology.friction_angle))),)


def _bind_mu_i(rheology, grains=None) -> tuple[float, ...]:
    if grains is None:
        raise UnknownFrictionLawError("mu_i: the grains (diameter, volume fraction) are needed "
                                      "to bind the inertial-number scale I0")
    i0 = rheology.inertial_number_scale(grains.diameter, grains.volume_fraction)
    return (float(rheology.mu1), float(rheology.mu2), float(i0), float(grains.diameter),
            float(grains.volume_fraction))


def _bind_mu_iv(rheology, grains=None) -> tuple[float, ...]:
    return (float(rheology.mu1), float(rheology.mu2), float(rheology.i0))


_MU1 = LawParameter("mu1", "1", "friction coefficient at rest (I or Iv → 0)")
_MU2 = LawParameter("mu2", "1", "friction coefficient at large I or Iv")

FRICTION_LAWS: dict[str, FrictionLaw] = {law.kind: law for law in (
    FrictionLaw("none", NO_FRICTION, frozenset({FLUID_BED}), "-", (), (), _bind_none, None,
                None, "tests/verification/test_dam_breaks.py"),
    FrictionLaw("manning", MANNING, frozenset({FLUID_BED}), "71",
                (LawParameter("manning_n", "s m-1/3", "Manning roughness n"),),
                ("manning_n",), _bind_manning, None, manning_velocity,
                "tests/unit/physics/test_friction.py"),
    FrictionLaw("coulomb", COULOMB, frozenset({GRAIN_BED, INTERFACE, MIXTURE_BED}),
                "68, 106–107",
                (LawParameter("tan_delta", "1", "tangent of the basal friction angle"),),
                ("friction_angle",), _bind_coulomb, None, coulomb_velocity,
                "tests/unit/physics/test_friction.py"),
    FrictionLaw("mu_i", MU_I, frozenset({GRAIN_BED, INTERFACE}), "81–83, 106–107",
                (_MU1, _MU2, LawParameter("i0", "1", "inertial-number scale I0"),
                 LawParameter("diameter", "m", "grain diameter d"),
                 LawParameter("volume_fraction", "1", "grain volume fraction φ^g")),
                ("mu1", "mu2", "beta", "length_scale"), _bind_mu_i, mu_of_inertial_number,
                mu_i_velocity, "tests/unit/physics/test_friction.py"),
    FrictionLaw("mu_iv", MU_IV, frozenset({MIXTURE_BED}), "86, 105–107",
                (_MU1, _MU2, LawParameter("i0", "1", "viscous-number scale I0^s")),
                ("mu1", "mu2", "i0"), _bind_mu_iv, mu_of_viscous_number, mu_iv_velocity,
                "tests/unit/physics/test_mixture.py"),
)}

#: kernel code → law
BY_CODE: dict[int, FrictionLaw] = {law.code: law for law in FRICTION_LAWS.values()}


def laws_for(role: str) -> tuple[str, ...]:
    """The kinds a role accepts, in registry order."""
    if role not in ROLES:
        raise ValueError(f"unknown friction role {role!r}; roles: {', '.join(ROLES)}")
    return tuple(k for k, law in FRICTION_LAWS.items() if role in law.roles)


def bind_friction(role: str, rheology, grains=None) -> tuple[int, tuple[float, ...]]:
    """``(code, parameters)`` of ``rheology`` (its ``kind`` and schema fields) in ``role``;
    for :data:`FLUID_BED`, ``rheology`` is the fluid (Manning where n > 0, else none)."""
    if role == FLUID_BED:
        kind = "manning" if rheology.manning_n > 0.0 else "none"
    else:
        kind = getattr(rheology, "kind", None)
    law = FRICTION_LAWS.get(kind)
    allowed = laws_for(role)
    if law is None or kind not in allowed:
        raise UnknownFrictionLawError(
            f"{role}: friction law {kind!r} is not registered for this role; "
            f"allowed: {', '.join(allowed)}")
    return law.code, law.bind(rheology, grains)
