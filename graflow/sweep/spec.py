"""Sweep specifications: a base scene (a scene file or a case's run) and axes over its fields.

A spec file (YAML, TOML or JSON, read by the scene loader's bounded, duplicate-key-refusing
readers) looks like::

    title: Courant and Manning sweep
    base: dam_break.yaml            # a scene file, relative to the spec; or
    # case: {name: he-2022-dry, run: dry, cells: 100}
    design: grid                    # grid | zip | latin_hypercube
    axes:
      numerics.courant: [0.2, 0.4, 0.8]
      fluid.manning_n: {start: 0.0, stop: 0.02, num: 3}
    output_times: [0.0, 0.05, 0.1]  # optional: default the union of the members' times

Every axis is a dotted path into the scene (list items by index: ``gauges.stations.0.x``)
with a list of values, a range (``start``, ``stop``, ``num``, ``scale``) or, for a Latin
hypercube, bounds (``low``, ``high``, ``scale``). :func:`expand` makes every member's scene
and validates it; any invalid member fails the whole spec (:class:`SweepSpecError`, one line
per problem naming the member and the field).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt, ValidationError

from graflow.schemas.base import INHERITED_UNITS, format_value

__all__ = ["Axis", "CaseBase", "Member", "MetricSpec", "SweepPlan", "SweepSpec",
           "SweepSpecError", "expand", "load_spec", "parse_spec", "sweep_json_schema"]

Number = float | int
AxisValue = float | int | str | bool


class SweepSpecError(ValueError):
    """An invalid sweep spec or member; ``errors`` holds one line per problem."""

    def __init__(self, errors: list[str]):
        self.errors = list(errors)
        super().__init__("\n".join(self.errors))


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Axis(_Model):
    """One axis: ``values``, or a range ``start``..``stop`` in ``num`` points, or (Latin
    hypercube) the bounds ``low``..``high``; ``name`` is its coordinate's name."""

    values: list[AxisValue] | None = Field(
        None, min_length=1, description="the axis values, in order (numbers, strings or switches)")
    start: Number | None = Field(None, description="first value of a range")
    stop: Number | None = Field(None, description="last value of a range (included)")
    num: StrictInt | None = Field(None, ge=1, le=100_000,
                                  description="number of values of a range, >= 1")
    low: Number | None = Field(None, description="lower bound (latin_hypercube)")
    high: Number | None = Field(None, description="upper bound (latin_hypercube)")
    scale: Literal["linear", "log"] = Field(
        "linear", description="spacing of a range or of a sampled axis: linear or log")
    integer: StrictBool = Field(False, description="round the range's or sample's values to "
                                                   "integers (e.g. domain.cells)")
    name: str | None = Field(None, pattern=r"^[A-Za-z][A-Za-z0-9_]*$", max_length=64,
                             description="name of the axis's coordinate (default: the last "
                                         "part of its path)")


class CaseBase(_Model):
    """A run of an experiment case as the base scene."""

    name: str = Field(description="case name (graflow experiment --list)")
    run: str | None = Field(None, description="the case's run (default: its first)")
    cells: StrictInt | None = Field(None, ge=2, description="cells (default: the case's)")


class MetricSpec(_Model):
    """A comparison metric computed for every completed member against a measured curve."""

    kind: Literal["front_error", "gauge_error", "profile_error", "runout_error"] = Field(
        description="graflow.comparison metric")
    curve: str = Field(description="CSV of the measured curve (with its provenance sidecar), "
                                   "relative to the spec")
    threshold: float = Field(1e-3, gt=0, description="flow height of a front, in m")
    statistic: Literal["rms", "max_abs", "bias", "error"] = Field(
        "rms", description="which number of the metric's result is stored")


class SweepSpec(_Model):
    """A parameter sweep over a base scene."""

    title: str = Field("graflow sweep", max_length=500, description="title of the sweep")
    base: str | None = Field(None, description="base scene file (YAML, TOML or JSON), relative "
                                               "to the spec")
    case: CaseBase | None = Field(None, description="or a run of an experiment case")
    design: Literal["grid", "zip", "latin_hypercube"] = Field(
        "grid", description="grid: every combination (a dimension per axis); zip: the i-th "
                            "values together; latin_hypercube: 'samples' members")
    axes: dict[str, list[AxisValue] | Axis] = Field(
        min_length=1, description="dotted scene path -> values, range or bounds")
    samples: StrictInt | None = Field(None, ge=1, le=100_000,
                                      description="members of a latin_hypercube design")
    seed: StrictInt = Field(0, ge=0, description="seed of the latin_hypercube design")
    output_times: list[float] | None = Field(
        None, min_length=1, description="times (s) the members are aligned on (default: the "
                                        "union of the members' output times)")
    metric: MetricSpec | None = Field(None, description="optional per-member metric")


def sweep_json_schema() -> dict[str, Any]:
    """JSON Schema of sweep spec files."""
    return SweepSpec.model_json_schema()


def _describe(exc: ValidationError, where: str = "") -> list[str]:
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]
                       if p not in ("list[union[float,int,str,bool]]", "Axis"))
        msg = err["msg"].replace("Value error, ", "")
        got = "" if err["type"] == "missing" else f" (got {format_value(err.get('input'))})"
        if err["type"] == "extra_forbidden":
            msg = "unknown field"
        lines.append(f"{where}{loc}: {msg}{got}")
    return sorted(set(lines), key=lines.index)


def parse_spec(mapping: Mapping[str, Any], source: str | Path | None = None) -> SweepSpec:
    """Validate a mapping into a :class:`SweepSpec`; raises :class:`SweepSpecError`."""
    where = f"{source}: " if source is not None else ""
    if not isinstance(mapping, Mapping):
        raise SweepSpecError([f"{where}a sweep spec must be a mapping, got "
                              f"{type(mapping).__name__}"])
    try:
        return SweepSpec.model_validate(dict(mapping))
    except ValidationError as exc:
        raise SweepSpecError(_describe(exc, where)) from None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file (bounded like scene files: size, nesting, aliases,
    duplicate keys); raises :class:`SweepSpecError`."""
    data = load_mapping(path, what="sweep spec")
    return parse_spec(data, source=path)


def load_mapping(path: str | Path, what: str) -> Any:
    """The parsed content of a YAML, TOML or JSON file, through the scene loader's readers
    (size, nesting and YAML aliases bounded; duplicate keys refused); raises
    :class:`SweepSpecError` with one line naming the file."""
    import json
    import tomllib

    import yaml

    from graflow.schemas import loading

    path = Path(path)
    if not path.is_file():
        raise SweepSpecError([f"{path}: {what} file not found"])
    try:
        data = loading._read(path)
    except loading.SceneError as exc:
        raise SweepSpecError([line.replace("scene file", f"{what} file")
                              for line in exc.errors]) from None
    except loading._InputError as exc:
        raise SweepSpecError([f"{path}: {what} file refused: {exc}"]) from None
    except (yaml.YAMLError, tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError,
            OSError, ValueError, RecursionError) as exc:
        detail = " ".join(str(exc).split())
        if len(detail) > 300:
            detail = detail[:297] + "..."
        raise SweepSpecError([f"{path}: could not parse {what} file: {detail}"]) from None
    if data is None:
        raise SweepSpecError([f"{path}: {what} file is empty"])
    return data


@dataclass(frozen=True)
class Member:
    """One member: its index, its axis values and its validated scene."""

    index: int
    values: dict[str, Any]  # axis name -> value
    scene: Any  # graflow.schemas.Scene

    def label(self) -> str:
        return f"member {self.index} (" + ", ".join(
            f"{k}={v!r}" for k, v in self.values.items()) + ")"


@dataclass(frozen=True)
class AxisInfo:
    name: str
    path: str
    values: tuple  # the grid's / zip's values (sampled designs: the members' values)
    units: str
    long_name: str


@dataclass(frozen=True)
class SweepPlan:
    """The expanded spec: members, axes, design, base and where it came from."""

    spec: SweepSpec
    axes: tuple[AxisInfo, ...]
    members: tuple[Member, ...]
    shape: tuple[int, ...]  # grid: one length per axis; zip/latin_hypercube: (members,)
    base_label: str
    output_times: np.ndarray
    metric_curve: Path | None

    @property
    def design(self) -> str:
        return self.spec.design


def _axis_values(path: str, axis: list | Axis, design: str, spec: SweepSpec) -> list:
    where = f"axes.{path}"
    if isinstance(axis, list):
        axis = Axis(values=axis)
    given = {k for k in ("values", "start", "stop", "num", "low", "high")
             if getattr(axis, k) is not None}
    if design == "latin_hypercube":
        if given == {"values"}:
            raise SweepSpecError([f"{where}: a latin_hypercube axis needs bounds low and "
                                  f"high (got values)"])
        if given != {"low", "high"}:
            raise SweepSpecError([f"{where}: a latin_hypercube axis needs low and high "
                                  f"(got {', '.join(sorted(given)) or 'nothing'})"])
        if not axis.low < axis.high:
            raise SweepSpecError([f"{where}: low must be < high (got {axis.low}, {axis.high})"])
        if axis.scale == "log" and axis.low <= 0:
            raise SweepSpecError([f"{where}: a log scale needs low > 0 (got {axis.low})"])
        return []
    if given == {"values"}:
        values = list(axis.values)
    elif given == {"start", "stop", "num"}:
        if axis.scale == "log":
            if axis.start <= 0 or axis.stop <= 0:
                raise SweepSpecError([f"{where}: a log range needs start and stop > 0 "
                                      f"(got {axis.start}, {axis.stop})"])
            values = np.geomspace(axis.start, axis.stop, axis.num).tolist()
        else:
            values = np.linspace(axis.start, axis.stop, axis.num).tolist()
        if axis.integer:
            values = [int(round(v)) for v in values]
    else:
        raise SweepSpecError([f"{where}: give values, or start, stop and num (got "
                              f"{', '.join(sorted(given)) or 'nothing'})"])
    if design == "grid" and len(values) > 1:
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        if numeric:
            d = np.diff(np.asarray(values, float))
            if not (np.all(d > 0) or np.all(d < 0)):
                raise SweepSpecError([f"{where}: values of a grid axis must be strictly "
                                      f"increasing or decreasing (a coordinate; got {values})"])
        elif len(set(map(repr, values))) != len(values):
            raise SweepSpecError([f"{where}: values of a grid axis must differ (got {values})"])
    return values


def _lhs(spec: SweepSpec, axes: dict[str, Axis]) -> dict[str, list]:
    """Latin hypercube: one sample per stratum of every axis, strata permuted per axis."""
    n = spec.samples
    rng = np.random.default_rng(spec.seed)
    out = {}
    for path, axis in axes.items():
        u = (rng.permutation(n) + rng.random(n)) / n
        if axis.scale == "log":
            lo, hi = math.log(axis.low), math.log(axis.high)
            values = np.exp(lo + u * (hi - lo))
        else:
            values = axis.low + u * (axis.high - axis.low)
        out[path] = ([int(round(v)) for v in values] if axis.integer
                     else [float(v) for v in values])
    return out


def _set_path(data: dict, path: str, value: Any) -> None:
    """Set ``value`` at the dotted ``path`` of ``data`` (missing mappings are created)."""
    parts = path.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[:i + 1])
        if isinstance(node, list):
            if not part.lstrip("-").isdigit():
                raise KeyError(f"{where}: {'.'.join(parts[:i]) or 'the scene'} is a list; "
                               f"give an index (got {part!r})")
            k = int(part)
            if not -len(node) <= k < len(node):
                raise KeyError(f"{where}: index {k} out of range (the list has {len(node)} "
                               "items)")
            if last:
                node[k] = value
            else:
                if node[k] is None:
                    node[k] = {}
                node = node[k]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = {}
                node = node[part]
        else:
            raise KeyError(f"{where}: {'.'.join(parts[:i])} is a value "
                           f"({format_value(node)}), not a section")


def field_info(scene: Any, path: str) -> tuple[str, str]:
    """``(units, description)`` of the scene field at ``path`` (schema metadata)."""
    units, description = "", ""
    node = scene
    for part in path.split("."):
        if isinstance(node, (list, tuple)):
            try:
                node = node[int(part)]
            except (ValueError, IndexError):
                break
            continue
        if not isinstance(node, BaseModel):
            break
        fields = type(node).model_fields
        name = next((n for n, f in fields.items() if part in (n, f.alias)), None)
        if name is None:
            break
        extra = fields[name].json_schema_extra or {}
        field_units = extra.get("units", "") if isinstance(extra, dict) else ""
        if field_units != INHERITED_UNITS:
            units = str(field_units)
        description = fields[name].description or description
        node = getattr(node, name)
    return units, description


def _base_mapping(spec: SweepSpec, root: Path) -> tuple[dict, str]:
    """The base scene as a mapping (what the user wrote) and a label for it."""
    from graflow.schemas.loading import SceneError, parse_scene

    if (spec.base is None) == (spec.case is None):
        raise SweepSpecError(["base: give either base (a scene file) or case, not "
                              + ("both" if spec.base else "neither")])
    if spec.base is not None:
        path = Path(spec.base)
        path = path if path.is_absolute() else root / path
        try:
            data = load_mapping(path, what="scene")
            parse_scene(data, source=path)
        except SweepSpecError as exc:
            raise SweepSpecError([f"base: {line}" for line in exc.errors]) from None
        except SceneError as exc:
            raise SweepSpecError([f"base: {line}" for line in exc.errors]) from None
        return data, str(path)
    from graflow.campaign.cases import CampaignInputError, build_case, load_experiments

    case = spec.case
    try:
        experiments = load_experiments()
        if case.name not in experiments.REGISTRY:
            raise SweepSpecError([f"case.name: unknown case {case.name!r}; known: "
                                  + ", ".join(sorted(experiments.REGISTRY))])
        built = build_case(case.name, case.cells, experiments)
    except CampaignInputError as exc:
        raise SweepSpecError([f"case: {exc}"]) from None
    run = case.run if case.run is not None else next(iter(built.scenes))
    if run not in built.scenes:
        raise SweepSpecError([f"case.run: {run!r} is not a run of {case.name!r}; its runs: "
                              + ", ".join(built.scenes)])
    scene = built.scenes[run]
    data = scene.model_dump(mode="json", exclude_unset=True)
    if parse_scene(data) != scene:  # the unset fields are not all defaults: take them all
        data = scene.model_dump(mode="json")
    return data, f"{case.name}/{run}" + ("" if case.cells is None else f"@{case.cells}")


def _coerce(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def expand(spec: SweepSpec, root: str | Path = ".") -> SweepPlan:
    """Every member's scene, validated; :class:`SweepSpecError` naming each invalid member
    and field (nothing is run). ``root``: where relative paths of the spec start."""
    from graflow.schemas.loading import SceneError, parse_scene

    root = Path(root)
    base, base_label = _base_mapping(spec, root)
    design = spec.design
    problems: list[str] = []
    if design == "latin_hypercube" and spec.samples is None:
        problems.append("samples: a latin_hypercube design needs samples (the member count)")
    if design != "latin_hypercube" and spec.samples is not None:
        problems.append(f"samples: only a latin_hypercube design takes samples (design is "
                        f"{design!r})")
    values: dict[str, list] = {}
    for path, axis in spec.axes.items():
        if not path or any(not p for p in path.split(".")):
            problems.append(f"axes.{path}: not a dotted scene path")
            continue
        try:
            values[path] = _axis_values(path, axis, design, spec)
        except SweepSpecError as exc:
            problems += exc.errors
    reserved = {"member", "time", "x", "cell", "station", "gauge_time"}
    names = {}
    for path, axis in spec.axes.items():
        if isinstance(axis, Axis) and axis.name:
            names[path] = axis.name
            continue
        name = path.split(".")[-1]
        if not name[:1].isalpha() or name in reserved:  # the whole path, as one name
            name = "_".join(path.split("."))
            name = name if name[:1].isalpha() else "axis_" + name
        names[path] = name
    for name in set(names.values()):
        if list(names.values()).count(name) > 1:
            clash = [p for p, n in names.items() if n == name]
            problems.append(f"axes: {', '.join(clash)} all make the coordinate {name!r}; "
                            "give each a distinct name")
    problems += [f"axes.{p}: the coordinate name {n!r} is reserved; give another name"
                 for p, n in names.items() if n in reserved]
    if design == "zip":
        lengths = {p: len(v) for p, v in values.items()}
        if len(set(lengths.values())) > 1:
            problems.append("axes: a zip design needs axes of one length (got "
                            + ", ".join(f"{p}: {n}" for p, n in lengths.items()) + ")")
    if problems:
        raise SweepSpecError(problems)

    paths = list(spec.axes)
    if design == "grid":
        shape = tuple(len(values[p]) for p in paths)
        combos = [dict(zip(paths, (values[p][i] for p, i in zip(paths, idx))))
                  for idx in np.ndindex(*shape)]
    else:
        if design == "latin_hypercube":
            values = _lhs(spec, {p: spec.axes[p] for p in paths})
        n = len(values[paths[0]])
        shape = (n,)
        combos = [{p: values[p][i] for p in paths} for i in range(n)]
    if len(combos) > 100_000:
        raise SweepSpecError([f"axes: {len(combos)} members; a sweep has at most 100000"])

    members = []
    for index, combo in enumerate(combos):
        data = copy.deepcopy(base)
        combo = {p: _coerce(v) for p, v in combo.items()}
        shown = {names[p]: v for p, v in combo.items()}
        label = Member(index, shown, None).label()
        bad = False
        for path, value in combo.items():
            try:
                _set_path(data, path, value)
            except KeyError as exc:
                problems.append(f"{label}: {exc.args[0]}")
                bad = True
        if bad:
            continue
        try:
            scene = parse_scene(data)
        except SceneError as exc:
            problems += [f"{label}: {line}" for line in exc.errors]
            continue
        members.append(Member(index, shown, scene))
    if problems:
        if len(problems) > 50:
            problems = problems[:50] + [f"... and {len(problems) - 50} more problems"]
        raise SweepSpecError(problems)

    axes = []
    for path in paths:
        units, description = field_info(members[0].scene, path)
        axis_values = (tuple(values[path]) if design != "latin_hypercube"
                       else tuple(m.values[names[path]] for m in members))
        axes.append(AxisInfo(names[path], path, tuple(_coerce(v) for v in axis_values),
                             units, description or path))
    if spec.output_times is not None:
        times = np.asarray(sorted(set(spec.output_times)), float)
    else:
        times = np.unique(np.concatenate(
            [m.scene.numerics.output_time_array() for m in members]))
    curve = None
    if spec.metric is not None:
        curve = Path(spec.metric.curve)
        curve = curve if curve.is_absolute() else root / curve
        if not curve.is_file():
            raise SweepSpecError([f"metric.curve: no such file {str(curve)!r}"])
    return SweepPlan(spec=spec, axes=tuple(axes), members=tuple(members), shape=shape,
                     base_label=base_label, output_times=times, metric_curve=curve)
