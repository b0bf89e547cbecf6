"""Bounds on scene text, checked before or while it is parsed (size, nesting depth,
duplicate keys): shared by the scene-file loaders (:mod:`graflow.schemas.loading`) and
:meth:`graflow.schemas.scene.Scene.from_json`."""

from __future__ import annotations

import json
import re
from typing import Any

import numpy as np

from graflow.schemas.base import format_value

#: Largest scene file read (bytes); checked before the file is read.
MAX_FILE_BYTES = 4_000_000
#: Deepest nesting of mappings and lists in a scene file; checked before (JSON, TOML) or
#: while (YAML, as each node is composed) the file is parsed, never by recursing into it.
MAX_DEPTH = 64
#: Most nodes a YAML file may hold with its aliases expanded (an alias bomb expands to
#: billions); counted on the composed node graph, before anything is constructed.
MAX_EXPANDED_NODES = 1_000_000


class _InputError(Exception):
    """A scene file refused before or while parsing (size, depth, duplicate key, aliases)."""


_JSON_SKIP = re.compile(r'"(?:[^"\\]|\\.)*"')
_TOML_SKIP = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*')
_DEPTH_STEP = np.zeros(256, dtype=np.int8)
_DEPTH_STEP[[ord("["), ord("{")]] = 1
_DEPTH_STEP[[ord("]"), ord("}")]] = -1


def _bracket_depth(text: str, toml: bool) -> int:
    """Deepest nesting of ``[`` / ``{`` outside strings and comments (JSON; TOML and YAML's
    flow style, whose strings and comments are alike enough for a bound), found without parsing (vectorised: a 10 MB file takes milliseconds)."""
    bare = (_TOML_SKIP if toml else _JSON_SKIP).sub("", text)
    codes = np.frombuffer(bare.encode("utf-8", "replace"), dtype=np.uint8)
    if codes.size == 0:
        return 0
    return int(np.cumsum(_DEPTH_STEP[codes], dtype=np.int64).max(initial=0))


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _InputError(f"duplicate key {format_value(key)}")
        out[key] = value
    return out


def check_json_text(raw: str) -> None:
    """Refuse JSON text larger than :data:`MAX_FILE_BYTES`, nested deeper than
    :data:`MAX_DEPTH` or holding a duplicate key (:class:`_InputError`); text that is not
    JSON passes (the validator's message names the place)."""
    if len(raw) > MAX_FILE_BYTES:
        raise _InputError(f"{len(raw)} characters; scenes are at most {MAX_FILE_BYTES} bytes")
    if _bracket_depth(raw, toml=False) > MAX_DEPTH:
        raise _InputError(f"nested deeper than {MAX_DEPTH} levels")
    try:
        json.loads(raw, object_pairs_hook=_no_duplicates)
    except _InputError:
        raise
    except ValueError:
        pass
