"""Errors that reach the user as one clear line instead of a traceback."""
from __future__ import annotations

import difflib


class HybridcError(Exception):
    """Base of every error hybridc reports to the user; `exit_code` is what the CLI returns."""

    exit_code = 1


class SpecError(HybridcError):
    """A mistake in the user's spec: points at file:line and the key path, with a hint when one helps."""

    exit_code = 2

    def __init__(self, loc, message: str, hint: str | None = None):
        self.loc = loc
        self.message = message
        self.hint = hint
        super().__init__(self.format())

    def format(self) -> str:
        where = f"{loc_str(self.loc)}: " if self.loc is not None else ""
        text = f"{where}{self.message}"
        if self.hint:
            text += f"; {self.hint}"
        return text


class BuildError(HybridcError):
    """A failure that is not the user's typo: the compiler, the solver, the verification."""

    exit_code = 1


def loc_str(loc) -> str:
    return f"{loc.file}:{loc.line}: {loc.path}"


def did_you_mean(name: str, candidates) -> str | None:
    """'did you mean X?' for the nearest candidate, or None if nothing is close."""
    cands = sorted(set(candidates))
    close = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in cands}
        close = [c for c in cands if c.lower().startswith(name.lower()) or name.lower().startswith(c.lower())]
        close = close[:1] or ([lowered[name.lower()]] if name.lower() in lowered else [])
    return f"did you mean '{close[0]}'?" if close else None
