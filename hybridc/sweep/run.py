"""`hybridc sweep`: a library of gaits from one compiled problem (docs/sweep.md).

The spec is compiled once; every point is a solve of that library with the point's runtime values, started
from a solved neighbour (plan.py) with its primal and dual solution, on Dask workers (cluster.py, point.py).
Each point is written as `hybridc build` writes a result, under <out>/points/<index>/, the moment it is solved,
so an interrupted sweep keeps its finished points and a rerun of the same command solves only the rest. The
library (library.py) and its report (report.py) are written at the end.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

from ..errors import BuildError, HybridcError, SpecError
from ..solve.signals import handling
from .grid import Grid, parse_vary, with_spec_values
from .plan import COLD, Plan
from .point import SweepTerminated
from .progress import Progress


def read_varies(spec: str, sets, texts) -> list:
    """The --vary options read and checked against the spec, each value at both ends of its range as if it
    were given with --set; errors name the --vary they come from. Fast: no numerical library is loaded."""
    from ..spec.loader import load_spec
    varies = [parse_vary(t) for t in texts]
    base = load_spec(spec, sets)
    varies = [with_spec_values(v, base) for v in varies]
    Grid(varies)  # one key or two, each once
    for v in varies:
        for value in (v.start, v.stop):
            override = v.override(value)
            try:
                load_spec(spec, list(sets) + [override])
            except SpecError as exc:
                raise _as_vary(exc, v, override) from None
    return varies


def _as_vary(exc: SpecError, vary, override: str) -> SpecError:
    """An error of the override a --vary makes, told as that --vary's."""
    key, _, value = override.partition("=")

    def told(text):
        if text is None:
            return None
        return text.replace(f"--set {key}={value}", f"--vary {vary.text}").replace(f"--set {key}", f"--vary {key}")
    return SpecError(exc.loc, told(exc.message), told(exc.hint))


@dataclass
class Library:
    """What a sweep made: the grid, one row per point (library.py), where it is written, and its times."""

    grid: Grid
    rows: dict  # point -> row
    out: str
    times: dict
    where: str
    tasks: list = field(default_factory=list)  # (seconds inside the task, from submit to result) per attempt

    @property
    def failed(self) -> list:
        return [p for p, r in self.rows.items() if r["status"] != "solved"]


def sweep(spec: str, vary, *, out: str | None = None, sets=(), build_dir: str = ".hybridc-build",
          quiet: bool = True, scheduler: str | None = None, workers: int | None = None, stability: bool = True,
          duals: bool = True, max_memory: int | None = None, progress_out=None) -> Library:
    """Solve the library of `spec` over `vary` ('KEY=START:STOP:COUNT', one or two), write it to `out`
    (default results/<name>-sweep) and return it. `workers` 0 solves in this process without Dask; otherwise
    a LocalCluster of `workers` processes (default one per core) runs, or the cluster at `scheduler`.
    `duals` False warm-starts from the neighbour's x alone; `stability` False skips the closed-loop analysis
    (no max |eigenvalue|)."""
    sets = list(sets)
    texts = [vary] if isinstance(vary, str) else list(vary)
    grid = Grid(read_varies(os.fspath(spec), sets, texts))  # mistakes before the numerical libraries load
    spec = os.path.abspath(os.fspath(spec))
    from .. import api
    from .library import write_library
    from .point import prepare, read_row, remember

    t0 = time.perf_counter()
    compiled = api.compile(spec, sets, build_dir=build_dir, max_memory=max_memory)
    times = {"compile_s": time.perf_counter() - t0}
    _refuse_code_changes(compiled, grid)
    out = os.path.abspath(out or os.path.join("results", f"{compiled.name}-sweep"))
    job = {"spec": spec, "overrides": sets, "build_dir": os.path.abspath(build_dir), "key": compiled.pipeline.key,
           "max_memory": max_memory, "out": out, "duals": duals, "stability": stability}
    remember(job, compiled)

    rows = {p: _resumed(read_row(d)) for p, d in _kept(compiled, grid, sets, out).items()}
    plan = Plan(grid, solved=rows)
    progress = Progress(len(grid), len(rows), quiet, progress_out)
    t1 = time.perf_counter()
    runner = _runner(scheduler, workers) if not plan.finished else None  # all kept: no cluster to start
    tasks = []
    try:
        with _terminate_between_solves():
            if runner is not None:
                runner.run_everywhere(prepare, job)
            times["start_workers_s"] = time.perf_counter() - t1
            t2 = time.perf_counter()
            if runner is not None:
                tasks = _solve_points(plan, runner, job, rows, progress)
    finally:
        progress.close()
        where = runner.where() if runner is not None else "without workers (every point was kept)"
        if runner is not None:
            runner.close()
    times["points_s"] = time.perf_counter() - t2
    library = Library(grid, rows, out, times, where, tasks)
    write_library(library, compiled, job)
    return library


@contextmanager
def _terminate_between_solves():
    """SIGTERM stops the sweep as Ctrl-C does: between solves here (a solve in this process stops at its next
    iteration and raises SweepTerminated from solve_point), and while this process waits for Dask workers."""
    def terminated(signum, frame):
        raise SweepTerminated("SIGTERM")

    with handling((signal.SIGTERM,), terminated):
        yield


def _solve_points(plan: Plan, runner, job: dict, rows: dict, progress: Progress) -> list:
    """The continuation: keep every worker busy with the points the plan has made ready, each from its
    source's solution; record each finished point in `rows`. Returns (task, round trip) seconds per attempt."""
    from .point import read_start, solve_point
    grid = plan.grid
    starts, running, submitted, tasks = {}, {}, {}, []

    def submit(point, source):
        if source is COLD:
            start = None
        else:
            if source not in starts:
                starts[source] = read_start(os.path.join(job["out"], "points", grid.name(source)))
            start = {**starts[source], "time_scale": grid.time_scale(point, source)}
        plan.start(point, source)
        handle = runner.submit(solve_point, job, grid.name(point), grid.overrides(point), start)
        running[handle], submitted[handle] = point, time.perf_counter()

    while not plan.finished:
        for point in plan.ready()[:runner.slots - len(running)]:
            submit(point, plan.source(point))
        progress.state(plan.count("solved"), plan.count("failed"), len(running))
        if not running:
            break
        handle, value = runner.next()
        point = running.pop(handle)
        if isinstance(value, BaseException):
            raise value
        tasks.append((value["worker_time_s"], time.perf_counter() - submitted.pop(handle)))
        row, source = value["row"], plan.tried[point][-1]
        retry = plan.finish(point, row["status"] == "solved")
        if row["status"] == "solved":
            starts[point] = value["start"]
        text = f"point {grid.name(point)} ({grid.label(point)}): {_outcome(row)} from {_from(grid, source)}"
        if retry is not False:
            progress.line(f"{text}; retrying from {_from(grid, retry)}", finished=False)
            submit(point, retry)
            continue
        rows[point] = {**row, "start": _from(grid, source), "attempts": len(plan.tried[point])}
        progress.line(text)
        for p in [p for p in starts if not plan.needed(p)]:
            del starts[p]  # read again from its directory should a point past a failed one need it
    progress.state(plan.count("solved"), plan.count("failed"), 0)
    return tasks


def _runner(scheduler, workers):
    from .cluster import DaskRunner, SerialRunner
    if workers == 0 and not scheduler:
        return SerialRunner()
    return DaskRunner(scheduler, workers)


def _refuse_code_changes(compiled, grid: Grid) -> None:
    """A sweep compiles once: a key whose values change the generated code cannot be swept."""
    from ..api import CodeChange
    for v in grid.varies:
        for value in (v.start, v.stop):
            try:
                compiled.variant([v.override(value)])
            except CodeChange:
                raise SpecError(None, f"--vary {v.key}: changes the generated code, not only a runtime value; a "
                                      "sweep compiles once, so it varies runtime values only (bounds, constraint "
                                      "values, cost weights, solver options): build each value with hybridc "
                                      "build --set instead") from None


def _kept(compiled, grid: Grid, sets: list, out: str) -> dict:
    """{point: directory} of the points already verified in `out` for this spec, these values and this layout."""
    from ..gait import directory as result_directory
    from ..spec.loader import normalise_overrides
    kept = {}
    for point in grid.points:
        directory = os.path.join(out, "points", grid.name(point))
        if not os.path.exists(os.path.join(directory, "summary.json")):
            continue
        try:
            stored = result_directory.read(directory)
        except HybridcError:
            continue  # damaged: solved again
        s = stored.summary
        expected = [f"{k}={v}" for k, v in normalise_overrides(sets + grid.overrides(point))]
        if s.get("success") and os.path.abspath(s.get("spec") or "") == compiled.pipeline.spec_path and \
                s.get("overrides") == expected and stored.x_names == list(compiled.problem.x_names):
            kept[point] = directory
    return kept


def _resumed(row: dict) -> dict:
    return {**row, "start": "kept from an earlier run", "attempts": 0}


def _from(grid: Grid, source) -> str:
    return "the spec's initial guess" if source is COLD else f"point {grid.name(source)}"


def _outcome(row: dict) -> str:
    what = "solved" if row["status"] == "solved" else f"FAILED ({row['ipopt_status']})"
    return f"{what} in {row['iterations']} iterations, {row['solve_time_s']:.2f} s"


def cmd_sweep(args) -> int:
    """The command line's `hybridc sweep` (cli.py parses it)."""
    t0 = time.perf_counter()
    try:
        library = sweep(args.spec, args.vary, out=args.out, sets=args.set, build_dir=args.build_dir,
                        quiet=args.quiet, scheduler=args.scheduler, workers=args.workers,
                        stability=not args.no_stability, max_memory=args.max_memory)
    except KeyboardInterrupt:
        print("hybridc: interrupted; every finished point is kept under its points/ directory, and the same "
              "command continues the sweep", file=sys.stderr, flush=True)
        return 130
    except SweepTerminated:
        print("hybridc: terminated (SIGTERM); every finished point is kept under its points/ directory, and the "
              "same command continues the sweep", file=sys.stderr, flush=True)
        return 143
    n, failed = len(library.grid), library.failed
    t = library.times
    print(f"{n - len(failed)} of {n} gaits in {t['points_s']:.1f} s {library.where} (compile "
          f"{t['compile_s']:.1f} s, workers {t['start_workers_s']:.1f} s; total {time.perf_counter() - t0:.1f} s); "
          f"wrote {os.path.relpath(os.path.join(library.out, 'library.yaml'))}, library.npz and report.html")
    if failed:
        names = ", ".join(library.grid.name(p) for p in failed)
        raise BuildError(f"{len(failed)} of {n} points failed ({names}); library.yaml and report.html mark them, "
                         f"and their last iterates are in points/<index>.failed")
    return 0
