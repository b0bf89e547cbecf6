"""graflow's validation experiments (paper Section 4), one module per experiment.

``REGISTRY`` maps each case name to its class; ``ALIASES`` maps a group name (for example
``taylor-noonan``) to the cases it runs. ``graflow experiment NAME`` runs them into a campaign
directory (:mod:`graflow.campaign`).

The package is ``graflow.experiments`` (the repository's ``experiments/`` folder, linked into
``graflow/`` and installed there); imported under any other name it raises ImportError, so
that one registry exists per process.
"""

if __name__ != "graflow.experiments":
    raise ImportError(f"the validation cases are the package graflow.experiments "
                      f"(import graflow.experiments), not {__name__!r}")

from .base import ALIASES, REGISTRY, ExperimentCase, Signature, register, resolve  # noqa: E402

__all__ = ["ALIASES", "REGISTRY", "ExperimentCase", "Signature", "register", "resolve"]

# importing the case modules registers them
from . import (ceccato_2020, he_2022, leonardi_2015_drum,  # noqa: E402,F401
               taylor_noonan_2022, webb_2024)
