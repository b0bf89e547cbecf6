"""The experiment registry (the ``graflow.experiments`` package) and building the cases of a
campaign.

Everything here happens before anything is written: an unknown name raises
:class:`UnknownExperimentError`, a case that does not build (bad parameters, a run whose scene
does not validate) raises :class:`CaseBuildError`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import Any


class CampaignInputError(ValueError):
    """Bad campaign input (unknown experiment, case that does not build); nothing written."""


class UnknownExperimentError(CampaignInputError):
    """A requested name is neither a case nor an alias; ``known`` lists the valid names."""

    def __init__(self, message: str, known: list[str]):
        super().__init__(message)
        self.known = known


class CaseBuildError(CampaignInputError):
    """A case's parameters or one of its scenes are invalid."""


class ExperimentsUnavailableError(CampaignInputError):
    """The ``graflow.experiments`` package cannot be imported."""


def load_experiments() -> ModuleType:
    """The ``graflow.experiments`` package (its REGISTRY, ALIASES and resolve)."""
    try:
        return importlib.import_module("graflow.experiments")
    except ImportError as exc:
        raise ExperimentsUnavailableError(
            f"cannot import the experiments package graflow.experiments: {exc}") from exc


def known_names(experiments: ModuleType | None = None) -> list[str]:
    exp = experiments or load_experiments()
    return sorted(set(exp.REGISTRY) | set(exp.ALIASES))


def resolve_names(names: list[str], experiments: ModuleType | None = None) -> list[str]:
    """Case names for ``names`` (aliases expanded, order kept, duplicates dropped)."""
    exp = experiments or load_experiments()
    if not names:
        raise UnknownExperimentError("no experiment named; known: "
                                     + ", ".join(known_names(exp)), known_names(exp))
    try:
        return list(exp.resolve(list(names)))
    except KeyError as exc:
        message = exc.args[0] if exc.args else str(exc)
        raise UnknownExperimentError(str(message), known_names(exp)) from None


def listing(experiments: ModuleType | None = None) -> tuple[list[dict], dict[str, list[str]]]:
    """``(cases, aliases)``: each case's name, title and reference; alias → case names."""
    exp = experiments or load_experiments()
    cases = [{"name": name, "title": str(getattr(cls, "title", "")),
              "reference": str(getattr(cls, "reference", ""))}
             for name, cls in sorted(exp.REGISTRY.items())]
    aliases = {alias: list(members) for alias, members in sorted(exp.ALIASES.items())}
    return cases, aliases


@dataclass
class BuiltCase:
    """One case, fully resolved: its model and its runs' scenes."""

    name: str
    case: Any  # the ExperimentCase instance
    scenes: dict[str, Any]  # run name -> graflow.schemas.Scene

    @property
    def cls(self) -> type:
        return type(self.case)


def min_cells(experiments: ModuleType | None = None) -> int:
    """The smallest resolution the case contract allows (ExperimentCase.cells's bound; a
    case that redeclares ``cells`` keeps it)."""
    exp = experiments or load_experiments()
    field = exp.ExperimentCase.model_fields.get("cells")
    for constraint in getattr(field, "metadata", ()):
        if getattr(constraint, "ge", None) is not None:
            return int(constraint.ge)
    return 1


def build_case(name: str, cells: int | None, experiments: ModuleType | None = None,
               options: dict | None = None) -> BuiltCase:
    """Instantiate case ``name`` (``cells`` overrides its default resolution, ``options``
    sets further case fields: a run selection) and build its scenes; raises
    :class:`CaseBuildError` with the message of whatever failed."""
    from pydantic import ValidationError

    from graflow.schemas import Scene, SceneError

    exp = experiments or load_experiments()
    cls = exp.REGISTRY[name]
    minimum = min_cells(exp)
    if cells is not None and cells < minimum:
        raise CaseBuildError(f"cells: must be >= {minimum} (got {cells})")
    kwargs = {} if cells is None else {"cells": cells}
    unknown = sorted(set(options or {}) - set(getattr(cls, "model_fields", {})))
    if unknown:
        raise CaseBuildError(f"experiment {name!r} has no run selection ({', '.join(unknown)})")
    kwargs.update(options or {})
    try:
        case = cls(**kwargs)
    except ValidationError as exc:
        raise CaseBuildError(f"experiment {name!r}: invalid parameters: {exc}") from None
    try:
        scenes = dict(case.runs())
    except (ValidationError, SceneError, ValueError, TypeError, KeyError) as exc:
        raise CaseBuildError(f"experiment {name!r}: cannot build its runs: {exc}") from None
    if not scenes:
        raise CaseBuildError(f"experiment {name!r} has no runs")
    for run, scene in scenes.items():
        if not isinstance(scene, Scene):
            raise CaseBuildError(f"experiment {name!r}: run {run!r} is a "
                                 f"{type(scene).__name__}, not a graflow.schemas.Scene")
        if not str(run) or "/" in str(run) or str(run).startswith("."):
            raise CaseBuildError(f"experiment {name!r}: run name {run!r} is not a file name")
    return BuiltCase(name=name, case=case, scenes=scenes)
