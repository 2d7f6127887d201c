"""Which hybridc made a file: a hash of its own code and templates. Generated code depends on them as much as on
the spec, and a closed-loop analysis is reused only if the same code made it."""
from __future__ import annotations

import functools
import hashlib
import os

from .codegen.emit import TEMPLATES

_PACKAGE = os.path.dirname(os.path.abspath(__file__))


@functools.lru_cache(maxsize=None)
def source_digest() -> str:
    """SHA-256 of hybridc's .py files and Jinja templates, computed once per process."""
    h = hashlib.sha256()
    for root in (_PACKAGE, TEMPLATES):
        for base, dirs, names in os.walk(root):
            dirs.sort()
            for name in sorted(names):
                if name.endswith((".py", ".j2")):
                    with open(os.path.join(base, name), "rb") as fh:
                        h.update(name.encode() + fh.read())
    return h.hexdigest()
