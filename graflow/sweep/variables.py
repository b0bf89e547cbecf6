"""Metadata of the variables a sweep adds to the members' output variables.

The members' own variables keep the attributes of :data:`graflow.variables.VARIABLES`; the
rows here, in the same :class:`~graflow.variables.VariableSpec` style, describe each member
(status, wall time, scene, diagnostic, store key). Their ``dims`` are the sweep's member
dimensions, which depend on the design: one per axis for a grid, ``member`` otherwise.
"""

from __future__ import annotations

import numpy as np

from graflow.variables import VariableSpec

#: Values of ``member_status``.
MEMBER_STATUSES: tuple[str, ...] = ("completed", "blew_up", "failed")
#: Fill value of an integer member variable where the member has no value.
INT_FILL = -128
MEMBER = ("member",)

SWEEP_VARIABLES: dict[str, VariableSpec] = {s.name: s for s in (
    VariableSpec("member", "1", "index of the sweep member", MEMBER, location="member",
                 description="0-based position of the member in the spec's design",
                 dtype="int32"),
    VariableSpec("member_status", "", "status of the sweep member", MEMBER,
                 location="member", dtype="int8",
                 description="completed: the run reached its end time; blew_up: NaN or "
                             "negative thickness (its fields are kept up to the last good "
                             "state); failed: the run raised (no fields)",
                 attrs=(("flag_values", np.arange(len(MEMBER_STATUSES), dtype="int8")),
                        ("flag_meanings", " ".join(MEMBER_STATUSES)))),
    VariableSpec("member_wall_time", "s", "wall-clock time of the member's run", MEMBER,
                 location="member", description="the solver's own timing of the run"),
    VariableSpec("member_steps", "1", "time steps taken by the member's run", MEMBER,
                 location="member", dtype="int64"),
    VariableSpec("member_scene", "", "fully resolved scene of the sweep member (JSON)",
                 MEMBER, location="member", dtype="str"),
    VariableSpec("member_diagnostic", "", "why the member blew up or failed", MEMBER,
                 location="member", dtype="str",
                 description="empty for a member that completed"),
    VariableSpec("member_key", "", "key of the member's record in the result store", MEMBER,
                 location="member", dtype="str",
                 description="SHA-256 of the fully resolved scene and the graflow version"),
)}


def metric_spec(kind: str, statistic: str, curve: str, units: str) -> VariableSpec:
    """The row of a per-member comparison metric (``metric_<kind>``)."""
    return VariableSpec(f"metric_{kind}", units or "m",
                        f"{statistic} of {kind} against the measured curve {curve}", MEMBER,
                        location="member",
                        description="graflow.comparison metric; missing where the member did "
                                    "not complete or the metric could not be computed")
