"""The points of a sweep: `--vary KEY=START:STOP:COUNT` read and checked, the grid of their values, each point's
overrides, the seed point and the grid's neighbours."""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..errors import SpecError
from ..spec.paths import key_parts, value_at
from ..spec.types import AverageVelocity, Bound

EXAMPLE = "constraints[0].value=0.5:1.0:21"


@dataclass(frozen=True)
class Vary:
    """One varied key: COUNT values from START to STOP, evenly spaced."""

    key: str
    start: float
    stop: float
    count: int
    text: str  # as written, for messages
    bound: bool = False  # the key is a [lower, upper] bound: each value v is set as [v, v]
    spec_value: tuple | None = None  # the spec's own value(s) of the key
    integer: bool = False  # the spec holds a whole number there: the values are written as such
    speed: bool = False  # a walking speed (v_d's bound, an average velocity): a neighbour's gait is time-scaled

    @property
    def values(self) -> np.ndarray:
        return np.linspace(self.start, self.stop, self.count)

    def override(self, value: float) -> str:
        v = str(int(round(value))) if self.integer else repr(float(value))
        return f"{self.key}=[{v}, {v}]" if self.bound else f"{self.key}={v}"

    def seed(self) -> int:
        """The point that starts from the spec's initial guess: the one nearest the spec's own value if that lies
        in the range (for a bound, its lower end, else its upper end: a gait the spec solves for with a speed
        between bounds sits at one of them, DURUS's at the lower), else the middle of the range."""
        lo, hi = min(self.start, self.stop), max(self.start, self.stop)
        inside = [v for v in self.spec_value or () if lo - 1e-12 <= v <= hi + 1e-12]
        if inside:
            return int(np.argmin(np.abs(self.values - inside[0])))
        return (self.count - 1) // 2


def _fail(text: str, why: str) -> SpecError:
    return SpecError(None, f"--vary {text}: {why}")


def parse_vary(text: str) -> Vary:
    """'KEY=START:STOP:COUNT' -> Vary; a one-line error naming it for anything else."""
    key, sep, rng = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise _fail(text, f"expected KEY=START:STOP:COUNT, e.g. {EXAMPLE}")
    try:
        key_parts(key)
    except SpecError as exc:
        raise _fail(text, exc.message.split(": ", 1)[1]) from None
    parts = rng.split(":")
    if len(parts) != 3:
        raise _fail(text, f"expected START:STOP:COUNT after '{key}=', e.g. {EXAMPLE}")
    try:
        start, stop = float(parts[0]), float(parts[1])
    except ValueError:
        raise _fail(text, f"START and STOP must be numbers, got '{parts[0]}' and '{parts[1]}'") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise _fail(text, "START and STOP must be finite")
    try:
        count = int(parts[2])
    except ValueError:
        raise _fail(text, f"COUNT must be a whole number of points, got '{parts[2]}'") from None
    if count < 1 or (count == 1 and start != stop):
        raise _fail(text, "COUNT must be at least 2 for a range (1 only when START equals STOP)")
    if count > 1 and start == stop:
        raise _fail(text, f"START and STOP are equal: {count} points would all be the same")
    return Vary(key, start, stop, count, text)


def with_spec_values(vary: Vary, spec) -> Vary:
    """The Vary told what the spec itself holds at its key: whether the key is a bound, and its value there. A
    key the typed spec does not hold (yet) is a number; the spec's own check of the override says otherwise."""
    try:
        own = value_at(spec, vary.key)
    except (KeyError, IndexError, AttributeError, TypeError):
        return vary
    speed = is_speed(spec, vary.key)
    if isinstance(own, Bound):
        return Vary(vary.key, vary.start, vary.stop, vary.count, vary.text, True, (own.lower, own.upper),
                    speed=speed)
    if isinstance(own, bool) or not isinstance(own, (int, float)):
        raise _fail(vary.text, f"{vary.key} is not a number or a [lower, upper] bound; a sweep varies numbers")
    integer = isinstance(own, int)
    if integer and not np.allclose(vary.values, np.round(vary.values)):
        raise _fail(vary.text, f"{vary.key} is a whole number; choose START, STOP and COUNT that give whole "
                               "numbers")
    return Vary(vary.key, vary.start, vary.stop, vary.count, vary.text, False, (float(own),), integer, speed)


def is_speed(spec, key: str) -> bool:
    """Whether the key is a walking speed: the desired velocity's bound, or an average velocity's value."""
    if key == "bounds.desired_velocity":
        return True
    parts = key_parts(key)
    if len(parts) == 3 and parts[0] == "constraints" and parts[2] == "value":
        try:
            return isinstance(value_at(spec, f"constraints[{parts[1]}]"), AverageVelocity)
        except (KeyError, IndexError, AttributeError, TypeError):
            return False
    return False


class Grid:
    """The points of a sweep: one Vary a line, two a grid. A point is a tuple of indices, one per key; its flat
    index (row-major) names its directory."""

    def __init__(self, varies: list):
        keys = [v.key for v in varies]
        for k in keys:
            if keys.count(k) > 1:
                raise SpecError(None, f"--vary {k}: given twice; vary each key once")
        if not 1 <= len(varies) <= 2:
            raise SpecError(None, f"--vary given {len(varies)} times: a sweep varies one key (a line of gaits) or "
                                  "two (a grid)")
        self.varies = varies
        self.shape = tuple(v.count for v in varies)
        self.points = list(itertools.product(*(range(n) for n in self.shape)))
        self.seed = tuple(v.seed() for v in varies)

    def __len__(self) -> int:
        return len(self.points)

    def index(self, point: tuple) -> int:
        return int(np.ravel_multi_index(point, self.shape))

    def name(self, point: tuple) -> str:
        """The point's directory under points/: its flat index, zero-padded so that a listing sorts."""
        return f"{self.index(point):0{max(3, len(str(len(self) - 1)))}d}"

    def values(self, point: tuple) -> dict:
        return {v.key: float(v.values[i]) for v, i in zip(self.varies, point)}

    def time_scale(self, point: tuple, source: tuple) -> float:
        """How many times faster the point walks than its source: the ratio of their values of the varied speeds
        (1 where no speed varies, or a speed is 0)."""
        factor = 1.0
        for v, i, j in zip(self.varies, point, source):
            if v.speed and v.values[j] != 0.0 and v.values[i] / v.values[j] > 0.0:
                factor *= float(v.values[i] / v.values[j])
        return factor

    def overrides(self, point: tuple) -> list:
        return [v.override(v.values[i]) for v, i in zip(self.varies, point)]

    def neighbours(self, point: tuple) -> list:
        out = []
        for axis, n in enumerate(self.shape):
            for step in (-1, 1):
                i = point[axis] + step
                if 0 <= i < n:
                    out.append(point[:axis] + (i,) + point[axis + 1:])
        return out

    def label(self, point: tuple) -> str:
        return ", ".join(f"{k}={v:.6g}" for k, v in self.values(point).items())


def distance(a: tuple, b: tuple) -> float:
    return float(np.hypot(*(np.subtract(a, b))) if len(a) == 2 else abs(a[0] - b[0]))
