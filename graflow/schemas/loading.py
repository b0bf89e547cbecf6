"""Reading scene files and turning validation failures into readable errors.

>>> scene = load_scene("experiments/scenes/dam_break_wet.yaml")  # doctest: +SKIP

Any invalid scene raises :class:`SceneError`, whose ``str()`` has one line per
problem::

    domain.cells: Input should be greater than or equal to 2 (got 1)
    domain.lenght: unknown field (got 1.0); allowed fields: length, cells, origin, left, right
"""

from __future__ import annotations

import json
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from graflow.schemas.base import format_value
from graflow.schemas.errors import SceneError
from graflow.schemas.limits import (MAX_DEPTH, MAX_EXPANDED_NODES, MAX_FILE_BYTES,  # noqa: F401
                                     _bracket_depth, _InputError, _no_duplicates)
from graflow.schemas.scene import Scene

__all__ = ["SceneError", "load_scene", "parse_scene", "scene_json_schema"]



def parse_scene(mapping: Mapping[str, Any], source: str | Path | None = None) -> Scene:
    """Validate a mapping (e.g. parsed YAML) into a :class:`Scene`; raises :class:`SceneError`."""
    if not isinstance(mapping, Mapping):
        where = f"{source}: " if source is not None else ""
        raise SceneError([f"{where}a scene must be a mapping of sections, got {type(mapping).__name__}"], source)
    try:
        return Scene.model_validate(dict(mapping))
    except ValidationError as exc:
        raise SceneError.from_validation_error(exc, Scene, source) from None


# YAML 1.1 (PyYAML) reads 1e-3 as the string '1e-3': take YAML 1.2's floats, so that a
# strict number field accepts every float a user writes ('1e-3', '1E5', '.5', '-2.', '.inf').
_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)


class _SceneYamlLoader(yaml.SafeLoader):
    """PyYAML's safe loader, bounded and strict: duplicate keys are errors, nesting deeper
    than :data:`MAX_DEPTH` stops the composer (no recursion error), aliases may not expand
    to more than :data:`MAX_EXPANDED_NODES` nodes (nor refer to themselves), floats as in
    YAML 1.2."""

    def __init__(self, stream):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _InputError(f"nested deeper than {MAX_DEPTH} levels "
                                  f"(line {mark.line + 1}, column {mark.column + 1})")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, int] = {}
            for key_node, _ in node.value:  # the keys written here (a merged `<<: *x` may
                if key_node.tag == "tag:yaml.org,2002:merge":  # be overridden)
                    continue
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    continue  # PyYAML reports unhashable keys itself
                if key in seen:
                    raise _InputError(
                        f"duplicate key {format_value(key)} (line {key_node.start_mark.line + 1}; "
                        f"first at line {seen[key]})")
                seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


_SceneYamlLoader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:float"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_SceneYamlLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12,
                                       list("-+0123456789."))


def _expanded_size(root: yaml.Node) -> int:
    """Nodes of ``root`` with every alias expanded (memoised: linear in the composed graph);
    raises :class:`_InputError` above :data:`MAX_EXPANDED_NODES` or for a recursive alias."""
    sizes: dict[int, int] = {}
    active: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            children = (node.value if isinstance(node, yaml.SequenceNode)
                        else [n for pair in node.value for n in pair])
            sizes[key] = 1 + sum(sizes[id(c)] for c in children)
            active.discard(key)
            if sizes[key] > MAX_EXPANDED_NODES:
                raise _InputError(f"YAML aliases expand to more than {MAX_EXPANDED_NODES} "
                                  "values (an alias bomb?); write the values out")
            continue
        if key in sizes:
            continue
        if not isinstance(node, (yaml.SequenceNode, yaml.MappingNode)):
            sizes[key] = 1
            continue
        if key in active:
            raise _InputError("a YAML alias refers to a node that contains it (a recursive "
                              f"structure, line {node.start_mark.line + 1})")
        active.add(key)
        stack.append((node, True))
        children = (node.value if isinstance(node, yaml.SequenceNode)
                    else [n for pair in node.value for n in pair])
        stack.extend((c, False) for c in reversed(children) if id(c) not in sizes)
    return sizes[id(root)]


def _load_yaml(text: str) -> Any:
    loader = _SceneYamlLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _expanded_size(node)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def _read(path: Path) -> Any:
    suffix = path.suffix.lower()
    if suffix not in (".yaml", ".yml", ".toml", ".json"):
        raise SceneError([f"{path}: unsupported scene file type {suffix!r} (use .yaml, .yml, .toml or .json)"], path)
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise _InputError(f"{size} bytes; scene files are at most {MAX_FILE_BYTES} bytes")
    text = path.read_text(encoding="utf-8")
    if _bracket_depth(text, toml=suffix != ".json") > MAX_DEPTH:  # YAML: its flow style
        raise _InputError(f"nested deeper than {MAX_DEPTH} levels")
    if suffix in (".yaml", ".yml"):
        return _load_yaml(text)  # block-style nesting: bounded as it is composed
    if suffix == ".toml":
        return tomllib.loads(text)  # TOML itself forbids duplicate keys
    return json.loads(text, object_pairs_hook=_no_duplicates)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file (``.yaml``/``.yml``, ``.toml`` or ``.json``).

    Raises :class:`SceneError` if the file is missing, does not parse or is invalid.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneError([f"{path}: scene file not found"], path)
    try:
        data = _read(path)
    except SceneError:
        raise
    except _InputError as exc:
        raise SceneError([f"{path}: scene file refused: {exc}"], path) from None
    except (yaml.YAMLError, tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError,
            OSError, ValueError, RecursionError) as exc:
        # ValueError: e.g. an integer of more than 4300 digits; RecursionError: a guard
        # above missed a nesting (never expected)
        detail = " ".join(str(exc).split())
        if len(detail) > 300:
            detail = detail[:297] + "..."
        raise SceneError([f"{path}: could not parse scene file: {detail}"], path) from None
    if data is None:
        raise SceneError([f"{path}: scene file is empty"], path)
    return parse_scene(data, source=path)


def scene_json_schema() -> dict[str, Any]:
    """JSON schema of :class:`Scene` (field descriptions, bounds, ``units`` and ``symbol``)."""
    return Scene.model_json_schema()
