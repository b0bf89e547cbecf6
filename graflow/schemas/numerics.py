"""Parameters of the finite-volume scheme and of the output schedule."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import model_validator

from graflow.schemas.base import (Count, Real, NO_UNITS, SchemaModel, SchemaProblems, auto_or_real,
                                  quantity)

__all__ = ["AUTO_SCHEME", "Numerics"]

#: What ``'auto'`` means for ``numerics.courant``, ``limiter_theta`` and ``time_integrator``
#: on each path (``graflow.binding.scheme``): the setting with the lowest time to a given
#: error on that path's verification problems and cases (docs/numerics.md, "The default scheme").
#: One medium: Cr 0.5, θ 2 reached the errors of Cr 0.4, θ 1.3 in 0.846 of the time (geometric
#: mean over Stoker, he-2022-dry and taylor-noonan-2022-dry at N, 2N, 4N cells), with lower error
#: and lower time at every grid. Two phases: Cr 0.4, θ 1.3 (at Cr 0.5, θ 2 the two-phase Δt
#: and Δx convergence tests fail) and SSP-RK3 (docs/two-phase.md, Section 6).
AUTO_SCHEME = {
    "single_medium": {"courant": 0.5, "limiter_theta": 2.0, "time_integrator": "ssp_rk2"},
    "two_phase": {"courant": 0.4, "limiter_theta": 1.3, "time_integrator": "ssp_rk3"},
}
_ONE, _TWO = AUTO_SCHEME["single_medium"], AUTO_SCHEME["two_phase"]


class Numerics(SchemaModel):
    """Scheme parameters, end time and output schedule.

    Output times: give either ``output_interval`` (0, Δ, 2Δ, …, end_time) or an
    explicit ``output_times`` list, or neither (only 0 and end_time).
    """

    courant: auto_or_real(gt=0.0, le=1.0) = quantity(  # type: ignore[valid-type]
        "auto",
        description="Courant number of the time step, in (0, 1], or 'auto' (the default: "
        f"{_ONE['courant']:g} on the single-medium paths, pure fluid and pure grains; "
        f"{_TWO['courant']:g} on the two-phase path; docs/numerics.md, \"The default scheme\")",
        units="1",
        symbol="C",
    )
    limiter_theta: auto_or_real(ge=1.0, le=2.0) = quantity(  # type: ignore[valid-type]
        "auto",
        description="θ of the generalised minmod limiter (Eq. 104), in [1, 2], or 'auto' (the "
        f"default: {_ONE['limiter_theta']:g} on the single-medium paths, "
        f"{_TWO['limiter_theta']:g} on the two-phase path)",
        units="1",
        symbol="θ",
    )
    flux: Literal["central_upwind", "low_dissipation_central_upwind"] = quantity(
        "central_upwind",
        description="face flux of the single-medium paths (pure fluid, pure grains): "
        "'central_upwind' (Kurganov, Noelle & Petrova 2001; Kurganov & Petrova 2007) or "
        "'low_dissipation_central_upwind' (the same with the built-in anti-diffusion of "
        "Kurganov & Lin 2007: 16-19 % lower L1 error on dam breaks, mostly in rarefactions and "
        "at fronts, not lower RMS at shocks; positivity and rest states kept; docs/numerics.md). "
        "The two-phase path always uses the central-upwind flux",
        units=NO_UNITS,
    )
    h_min: Real = quantity(
        1e-4,
        description="thickness below which a cell is treated as dry, in m, in (0, 0.1]; keep it "
        "at most 1 % of the flow's depth (graflow run warns above that: the flow's margins lag "
        "by an error of about h_min over the depth)",
        units="m",
        gt=0.0,
        le=0.1,
    )
    # the bound admits geotechnical-centrifuge models: 1000 m s-2 is about 100 g (the Webb
    # et al. 2024 column collapses reach 28.1 g = 275.4 m s-2)
    gravity: Real = quantity(
        9.81,
        description="gravitational acceleration, in m s-2, in (0, 1000] (about 100 g: "
        "centrifuge models)",
        units="m s-2",
        symbol="g",
        gt=0.0,
        le=1000.0,
    )
    end_time: Real = quantity(description="simulated end time, in s, > 0", units="s", gt=0.0)
    output_interval: Real | None = quantity(
        None,
        description="interval between output snapshots, in s, > 0 (exclusive with output_times)",
        units="s",
        gt=0.0,
    )
    output_times: list[Real] | None = quantity(
        None,
        description="explicit output times, in s, sorted, within [0, end_time] (exclusive with output_interval)",
        units="s",
    )
    time_integrator: Literal["auto", "ssp_rk2", "ssp_rk3", "forward_euler"] = quantity(
        "auto",
        description="time integrator: 'ssp_rk2' (Heun / SSP Runge–Kutta 2), 'ssp_rk3' (Shu–Osher "
        "SSP Runge–Kutta 3), 'forward_euler' (first order) or 'auto' (the default: 'ssp_rk3' on "
        "the two-phase path, whose stiff sources split around its stages converge with 2–6 times "
        "smaller Δt errors than with 'ssp_rk2' (docs/two-phase.md, Section 6); 'ssp_rk2' on the "
        "single-medium paths)",
        units=NO_UNITS,
    )
    max_step_halvings: Count = quantity(
        4,
        description="how many times a time step one of whose stages gives a negative thickness "
        "is redone with half the step before the run stops, in [0, 8]",
        units="1",
        ge=0,
        le=8,
    )
    max_steps: Count = quantity(1_000_000_000, description="maximum number of time steps, >= 1", units="1", ge=1)

    @model_validator(mode="after")
    def _check_outputs(self) -> Numerics:
        if self.output_interval is not None and self.output_times is not None:
            raise SchemaProblems.single(
                ("output_times",), "give either output_interval or output_times, not both", self.output_times
            )
        problems = []
        times = self.output_times or []
        for i, t in enumerate(times):
            if not 0.0 <= t <= self.end_time:
                problems.append((("output_times", i), f"must be within [0, end_time={self.end_time}]", t))
            elif i > 0 and t < times[i - 1]:
                problems.append((("output_times", i), f"output_times must be sorted (previous is {times[i - 1]})", t))
        if problems:
            raise SchemaProblems(problems)
        return self

    def schedule_warnings(self) -> list[str]:
        """Output schedules that do not fit the run: valid, but probably not what was meant.

        ``graflow run`` prints them and records them in the file (``graflow_warnings``)."""
        if self.output_interval is not None and self.output_interval > self.end_time:
            return [f"numerics.output_interval = {self.output_interval:g} s is longer than "
                    f"numerics.end_time = {self.end_time:g} s: the output holds only t = 0 and "
                    "t = end_time"]
        return []

    def output_time_array(self) -> np.ndarray:
        """Sorted unique output times (s), always starting at 0 and ending at end_time.

        Times closer than 1e-9·end_time to each other are merged (0 and end_time win).
        """
        end = self.end_time
        tol = 1e-9 * end
        if self.output_interval is not None:
            n = int(np.floor(end / self.output_interval * (1.0 + 1e-12))) + 1
            candidates = self.output_interval * np.arange(n)
        elif self.output_times is not None:
            candidates = np.asarray(self.output_times, dtype=float)
        else:
            candidates = np.empty(0)
        inner = np.sort(candidates[(candidates > tol) & (candidates < end - tol)])
        kept = [0.0]
        for t in inner:
            if t - kept[-1] > tol:
                kept.append(float(t))
        kept.append(end)
        return np.asarray(kept, dtype=float)
