"""The continuation's order: which points can start, and from which solved point each starts.

The seed starts from the spec's initial guess; every other point once a neighbour has finished, from the nearest
solved point (its neighbour, or past a failed one), so that chains run outward from the seed and a grid fills
from solved neighbours. A point that fails is retried once: from a solved neighbour it did not start from, else
from a cold start; it is then failed and the sweep goes on around it. Pure bookkeeping, no solving: the runner
asks it what to start and tells it what finished.
"""
from __future__ import annotations

from .grid import Grid, distance

COLD = None  # the source of a point started from the spec's initial guess


class Plan:
    def __init__(self, grid: Grid, solved=(), failed=()):
        """`solved`: points verified already (a resumed sweep); `failed`: points to leave alone."""
        self.grid = grid
        self.state = {p: "pending" for p in grid.points}
        self.state.update({p: "solved" for p in solved})
        self.state.update({p: "failed" for p in failed})
        self.tried = {p: [] for p in grid.points}  # the sources each attempt started from

    def count(self, state: str) -> int:
        return sum(1 for s in self.state.values() if s == state)

    @property
    def finished(self) -> bool:
        return not any(s in ("pending", "running") for s in self.state.values())

    def ready(self) -> list:
        """Pending points that may start now, nearest the seed first."""
        seed = self.grid.seed
        out = [p for p, s in self.state.items() if s == "pending" and (
            p == seed or any(self.state[n] in ("solved", "failed") for n in self.grid.neighbours(p)))]
        if not out and not any(s == "running" for s in self.state.values()):
            # nothing finished next to what is left (the seed was resumed as failed): start nearest the seed
            out = [p for p, s in self.state.items() if s == "pending"]
        return sorted(out, key=lambda p: (distance(p, seed), p))

    def source(self, point: tuple):
        """Where `point` starts: the nearest solved point (its neighbours first), or COLD when none is."""
        solved = [p for p, s in self.state.items() if s == "solved"]
        if not solved:
            return COLD
        return min(solved, key=lambda p: (distance(p, point), distance(p, self.grid.seed), p))

    def start(self, point: tuple, source) -> None:
        self.state[point] = "running"
        self.tried[point].append(source)

    def finish(self, point: tuple, solved: bool):
        """Record an attempt. Returns the source of the retry the point gets now, or False when it has none
        (solved, or failed twice, or failed from a cold start with no other solved neighbour)."""
        if solved:
            self.state[point] = "solved"
            return False
        tried = self.tried[point]
        if len(tried) < 2:
            others = [n for n in self.grid.neighbours(point) if self.state[n] == "solved" and n not in tried]
            if others:
                return min(others, key=lambda p: (distance(p, self.grid.seed), p))
            if COLD not in tried:
                return COLD
        self.state[point] = "failed"
        return False

    def needed(self, point: tuple) -> bool:
        """Whether a solved point is likely to be a start again: some neighbour has not finished. (A point past a
        failed one may still start from it: the runner reads a start it let go from the point's directory.)"""
        return any(self.state[n] in ("pending", "running") for n in self.grid.neighbours(point))
