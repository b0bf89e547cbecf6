"""The experiment-case contract shared by every case module and by graflow.campaign."""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
from typing import ClassVar

from pydantic import BaseModel, ConfigDict, Field

REGISTRY: dict[str, type["ExperimentCase"]] = {}
ALIASES: dict[str, tuple[str, ...]] = {}


@dataclass(frozen=True)
class Signature:
    """A behaviour the paper reports, checked on graflow's results.

    ``passed`` is True/False, or None when it cannot be decided (missing data); the report
    shows each one with its ``detail`` (the measured numbers)."""

    name: str
    description: str
    passed: bool | None
    detail: str


@dataclass(frozen=True)
class Measurement:
    """A measured curve a case can be scored against (a CSV file in data/<case>/)."""

    file: str  # file name inside data/<case>/
    run: str  # which run of the case it belongs to
    kind: str  # "profile", "gauge", "front", "runout"
    description: str


class ExperimentCase(BaseModel):
    """Base of every case: a pydantic model whose fields are the case's parameters (each
    with its source in the description) and whose methods build the scenes and judge them.

    Subclasses set the class variables and implement :meth:`runs` and :meth:`signatures`.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: ClassVar[str]
    title: ClassVar[str]
    reference: ClassVar[str]
    profile_times: ClassVar[tuple[float, ...]] = ()  # the paper's snapshot times [s]
    measurements: ClassVar[tuple[Measurement, ...]] = ()
    data_folder: ClassVar[str | None] = None  # data/<folder>/ (default: the case name)
    compared_in_signatures: ClassVar[bool] = False  # measured data scored by signatures()

    cells: int = Field(description="number of cells of the runs (resolution)", ge=10)

    @abstractmethod
    def runs(self) -> dict:
        """Run name → :class:`graflow.schemas.Scene`."""

    @abstractmethod
    def signatures(self, results: dict) -> list[Signature]:
        """Judge the paper's reported behaviour on ``results`` (run name → xr.Dataset)."""

    def sensitivities(self) -> dict[str, dict]:
        """Label → field overrides of the values the case had to choose (the paper leaves
        them open); the campaign reruns the case with each and reports the change."""
        return {}

    def gauges(self) -> dict[str, float]:
        """Gauge name → position [m] (empty: no gauge plot)."""
        return {}

    def metric_rows(self, results: dict, variants: dict[str, dict] | None = None
                    ) -> list[dict]:
        """Further rows of the campaign's metrics (:func:`metric_row`; the campaign fills in
        the case): with ``variants`` None from the runs' ``results`` (run → xr.Dataset), else
        from the :meth:`sensitivities` reruns (label → run → xr.Dataset). Default: none."""
        return []

    def report_sections(self, entry: dict, rows: list[dict], out_dir) -> list[str]:
        """Further markdown lines of the case's section of report.md (``entry``: the case's
        campaign record, its runs' NetCDF files under ``out_dir``; ``rows``: its metrics).
        A case may write plots under ``out_dir`` and link them. Default: none."""
        return []


def metric_row(run: str | None, kind: str, metric: str, status: str, value: float | None,
               units: str = "", detail: str = "", score: dict | None = None) -> dict:
    """A row for :meth:`ExperimentCase.metric_rows` (the columns of
    graflow.campaign.metrics.COLUMNS; ``score``: the numbers behind it, kept in metrics.json)."""
    out = {"case": "", "run": run, "kind": kind, "metric": metric, "status": status,
           "passed": None, "value": value, "units": units, "detail": detail,
           "description": ""}
    if score is not None:
        out["score"] = score
    return out


def register(cls: type[ExperimentCase]) -> type[ExperimentCase]:
    REGISTRY[cls.name] = cls
    return cls


def resolve(names: list[str]) -> list[str]:
    """Expand aliases, keep order, reject unknown names with the list of known ones."""
    out: list[str] = []
    for name in names:
        for case in ALIASES.get(name, (name,)):
            if case not in REGISTRY:
                known = ", ".join(sorted(set(REGISTRY) | set(ALIASES)))
                raise KeyError(f"unknown experiment {name!r}; known: {known}")
            if case not in out:
                out.append(case)
    return out
