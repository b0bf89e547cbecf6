"""Gauge stations: fixed positions sampled as time series."""

from __future__ import annotations

from pydantic import model_validator

from graflow.schemas.base import Real, NO_UNITS, SchemaModel, SchemaProblems, quantity

__all__ = ["Gauges", "Station"]


class Station(SchemaModel):
    """One named gauge station."""

    name: str = quantity(
        description="station name: a letter then letters, digits, '_' or '-'",
        units=NO_UNITS,
        pattern=r"^[A-Za-z][A-Za-z0-9_-]*$",
    )
    x: Real = quantity(description="station position along the bed, in m, within the domain", units="m")


class Gauges(SchemaModel):
    """Stations sampled every ``interval`` seconds."""

    interval: Real = quantity(description="sampling interval of the station time series, in s, > 0", units="s", gt=0.0)
    stations: list[Station] = quantity(
        description="gauge stations (at least one, unique names)", units=NO_UNITS, min_length=1
    )

    @model_validator(mode="after")
    def _check_names(self) -> Gauges:
        seen: dict[str, int] = {}
        problems = []
        for i, st in enumerate(self.stations):
            if st.name in seen:
                problems.append(
                    ((("stations", i, "name")), f"duplicate station name (also stations[{seen[st.name]}])", st.name)
                )
            seen.setdefault(st.name, i)
        if problems:
            raise SchemaProblems(problems)
        return self
