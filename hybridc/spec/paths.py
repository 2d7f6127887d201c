"""Dotted key paths into a spec: `bounds.desired_velocity`, `domains.stance.unilateral[0].min`,
`constraints[2].lower[1]`. The same notation names an entry of the YAML (`--set`, overrides) and a value of the
typed spec (a bound or parameter the compiled problem reads at solve time)."""
from __future__ import annotations

import dataclasses
import re

from ..errors import SpecError

_PART = re.compile(r"([^.\[\]]+)|\[(-?[0-9]+)\]")


def key_parts(key: str) -> list:
    """'constraints[0].value' -> ['constraints', 0, 'value']; a clear error for anything else."""
    parts, pos = [], 0
    for m in _PART.finditer(key):
        if key[pos:m.start()] not in ("", "."):
            break
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if pos != len(key) or not parts or not isinstance(parts[0], str):
        raise SpecError(None, f"--set {key}: not a key path; write keys with dots and list entries as [i], "
                              "e.g. domains.stance.cardinal_nodes or constraints[0].value")
    return parts


def value_at(obj, path: str):
    """The value at `path` in a typed spec (dataclass attributes, mapping keys, list indices)."""
    for part in key_parts(path):
        if isinstance(part, int) or isinstance(obj, dict):
            obj = obj[part]
        elif dataclasses.is_dataclass(obj):
            obj = getattr(obj, part)
        else:
            raise KeyError(path)
    return obj
