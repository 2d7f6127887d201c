"""The pipeline, one stage after another: parse, model, symbolic, generate, compile, solve, verify.

Each stage takes the previous stage's value and returns a new one; `Pipeline` only times them and reports
a line of progress per stage.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field

from .spec.loader import load_spec
from .spec.checks import check_contact_links, check_names
from .hybrid.checks import check_system
from .solve.options import check_solver_options
from .model.limits import placeholder_limits, robot_length
from .model.multibody import load_multibody
from .hybrid.system import build_hybrid_system
from .symbolic.build import build_kernels, derive_kernels
from .symbolic.kernels import continued_from, nearly_implied_velocities
from .symbolic.info import KernelInfo
from .symbolic.model_kernels import model_kernels
from .nlp.problem import build_problem, check_size
from .codegen.emit import generate
from .compiler.build import build_library
from .errors import BuildError, loc_str
from .fileio import atomic_write
from .gait import directory as result_directory
from .provenance import source_digest

def _canonical(obj, runtime: bool = False):
    """A spec as plain values without file positions and, unless `runtime`, without what the generated code does
    not depend on: RUNTIME fields (spec/types.py), and of FINITENESS fields only which limits are finite."""
    if dataclasses.is_dataclass(obj):
        out = {"__class__": type(obj).__name__}  # two constraint types may have the same fields
        for f in dataclasses.fields(obj):
            kind = None if runtime else f.metadata.get("runtime")
            if f.name in ("loc", "file") or kind == "value":
                continue
            value = getattr(obj, f.name)
            out[f.name] = [math.isfinite(v) for v in value] if kind == "finiteness" else _canonical(value, runtime)
        return out
    if isinstance(obj, dict):
        return {str(k): _canonical(v, runtime) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_canonical(v, runtime) for v in obj]
    return str(obj) if isinstance(obj, str) else obj


def generation_key(system, hessian: bool) -> str:
    """What the generated code depends on: hybridc's own code, the spec's structure (`_canonical`), the URDF,
    whether Hessians are generated, and the decisions the kernels take numerically from runtime values (the
    outputs whose initial conditions a predecessor's constraints already fix, which depend on the nominal
    configuration and on α fixed by its bounds). Equal keys mean byte-identical generated code."""
    h = hashlib.sha256(source_digest().encode())
    h.update(repr(_canonical(system.spec)).encode())
    with open(system.spec.robot.urdf, "rb") as fh:
        h.update(fh.read())
    h.update(b"exact" if hessian else b"lbfgs")
    for dom in system.domains:
        c = continued_from(system, dom)
        h.update(repr((dom.name, sorted(c.eta), sorted(c.eta_velocity), sorted(c.outputs),
                       sorted(c.output_velocity))).encode())
    return h.hexdigest()[:20]


def placeholder_warnings(spec, mb) -> list:
    """'spec:line: robot.urdf: URDF 'x.urdf' line N: joint ...' for every URDF limit that looks like a placeholder (model/limits.py) and that the
    spec does not replace: a revolute range without a bound in bounds.coordinates, an effort without one in
    bounds.torque. The robot's length counts the spec's points."""
    from .model.numeric import PinocchioModel
    num = PinocchioModel(mb, spec.robot.gravity)
    q0 = [0.0] * mb.n
    length = robot_length(mb, [num.point(q0, p.link, p.offset) for p in spec.robot.points.values()])
    bounds = spec.bounds
    skip_range = list(mb.coordinates) if "all" in bounds.coordinates else list(bounds.coordinates)
    skip_effort = list(mb.coordinates) if "all" in bounds.torque else list(bounds.torque)
    found = placeholder_limits(spec.robot.urdf, mb.total_mass, spec.robot.gravity, length, skip_range, skip_effort)
    urdf = spec.robot.urdf
    return [f"{loc_str(urdf.loc)}: URDF '{urdf.written}' line {line}: {message}" for line, message in found]


_WARNED: set = set()


def conditioning_warnings(system) -> list:
    """A line for each fixed output whose ẏ2+ = 0 after an impact is nearly dependent on the other constraints
    (symbolic/kernels.py `nearly_implied_velocities`): a spec that is correct but that IPOPT solves badly."""
    found = {}
    for edge, dom, o, residual in nearly_implied_velocities(system):
        edges, worst = found.get(o.name, ([], 0.0))
        found[o.name] = (edges + [edge.name], max(worst, residual))
    lines = []
    for name, (edges, residual) in found.items():
        b = system.spec.bounds.alpha[name]
        at = ", ".join(f"'{e}'" for e in edges)
        lines.append(f"{loc_str(b.loc)}: output '{name}' has fixed coefficients, and its velocity condition "
                     f"dy/dt = 0 after the impact of edge{'s' if len(edges) > 1 else ''} {at} is nearly implied "
                     f"by the other constraints (relative residual up to {residual:.1e}): nearly dependent rows, "
                     f"which IPOPT regularises at every iteration; bound its coefficients instead of fixing "
                     f"them, e.g. [{b.lower - 0.05:g}, {b.upper + 0.05:g}]")
    return lines


CACHE_FORMAT = 1  # of the build cache's nlp-<key>.json


def write_cache_entry(path: str, library: str, nlp: dict, model: dict) -> None:
    """The kernels' interfaces of a compiled library, with the library's size and SHA-256, as JSON (reading it
    runs no code, unlike a pickle: build directories may be shared)."""
    library = os.path.abspath(library)
    with open(library, "rb") as fh:
        digest = hashlib.sha256(fh.read()).hexdigest()
    entry = {"format": CACHE_FORMAT, "library": library, "library_size": os.path.getsize(library),
             "library_sha256": digest, "nlp": {n: k.to_json() for n, k in nlp.items()},
             "model": {n: k.to_json() for n, k in model.items()}}
    atomic_write(path, json.dumps(entry) + "\n")


def read_cache_entry(path: str) -> dict | None:
    """A cache entry whose library is there and unchanged, else None (and a one-line note on stderr when the
    entry itself is damaged: it is then rebuilt)."""
    if not os.path.exists(path):
        return None
    try:
        with open(path) as fh:
            entry = json.load(fh)
        if entry.get("format") != CACHE_FORMAT:
            return None
        library = entry["library"]
        if not os.path.exists(library):
            return None  # a cleaned build directory: compiled again, objects permitting
        with open(library, "rb") as fh:
            data = fh.read()
        if len(data) != entry["library_size"] or hashlib.sha256(data).hexdigest() != entry["library_sha256"]:
            os.remove(library)  # linked again from its objects, which are checked by their own names
            raise ValueError(f"{os.path.basename(library)} changed since it was built")
        return {"library": library, "nlp": {n: KernelInfo.from_json(k) for n, k in entry["nlp"].items()},
                "model": {n: KernelInfo.from_json(k) for n, k in entry["model"].items()}}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        print(f"hybridc: cache entry {path} is damaged ({type(exc).__name__}: {exc}); rebuilding it",
              file=sys.stderr)
        return None


@dataclass
class Pipeline:
    spec_path: str
    build_root: str = ".hybridc-build"
    quiet: bool = False
    overrides: list = field(default_factory=list)  # 'KEY=VALUE' entries applied to the spec (`--set`)
    max_memory: int | None = None  # bytes an NLP's layout may take (`--max-memory`); default: half the machine's
    stage_times: dict = field(default_factory=dict)
    out = None
    kernel_info = None  # name -> KernelInfo of every compiled kernel, set by build()
    nlp_info = None  # the same for the NLP's kernels only
    key = None  # the generation key of the last build()

    def stage(self, name: str, fn, *args, note=None):
        t0 = time.perf_counter()
        value = fn(*args)
        dt = time.perf_counter() - t0
        self.stage_times[name] = self.stage_times.get(name, 0.0) + dt
        if not self.quiet:
            self.say(name, dt, note(value) if note else "")
        return value

    def say(self, name: str, seconds: float, text: str, decimals: int = 3) -> None:
        """One progress line of stage `name`: `[    solve]  12.345 s  text`."""
        print(f"[{name:>9}] {seconds:7.{decimals}f} s  {text}", file=self.out or sys.stdout, flush=True)

    # -- stages up to the NLP ------------------------------------------------------------------------------
    def front(self):
        spec = self.stage("parse", load_spec, self.spec_path, self.overrides,
                          note=lambda s: f"{s.name}: {len(s.domains)} domain(s), {len(s.edges)} edge(s)")
        mb = self.stage("model", self._model, spec,
                        note=lambda m: f"{m.name}: {m.n} coordinates, {len(m.links)} links, "
                                       f"{m.total_mass:.2f} kg, base {m.base}")
        return spec, mb

    def _model(self, spec):
        mb = load_multibody(spec.robot.urdf, spec.robot.base, spec.robot.loc)
        self.check_names(spec, mb)
        for line in placeholder_warnings(spec, mb):
            print(f"hybridc: warning: {line}", file=sys.stderr)
        return mb

    @staticmethod
    def check_names(spec, mb) -> None:
        """Every joint, coordinate and link the spec names exists in the model (did-you-mean where not), and no
        contact is on a link that does not move."""
        check_names(spec, mb.coordinates, mb.actuable, list(mb.links))
        check_contact_links(spec, mb.held)

    @staticmethod
    def system(spec, mb, max_memory: int | None = None):
        """The hybrid system, with the checks that need the model (eq. 16, output rank, phase variable) and the
        solver options."""
        check_size(spec, mb.n, max_memory)  # before anything is allocated per node
        system = build_hybrid_system(spec, mb)
        check_system(system)
        check_solver_options(spec.solver)
        for dom in system.domains:
            continued_from(system, dom)  # its errors (fixed outputs that disagree) before any warning
        for line in conditioning_warnings(system):
            if line not in _WARNED:  # once per process: a sweep checks the spec again at every point
                _WARNED.add(line)
                print(f"hybridc: warning: {line}", file=sys.stderr)
        return system

    def problem(self, hessian: bool | None = None):
        """Up to the NLP layout; Hessians are derived when the spec's solver uses them (or `hessian` says)."""
        spec, mb = self.front()
        system = self.system(spec, mb, self.max_memory)
        if hessian is None:
            hessian = spec.solver.hessian == "exact"
        return self._symbolic(system, hessian)

    def _symbolic(self, system, hessian: bool):
        derived, model = self.stage(
            "symbolic", lambda: (derive_kernels(build_kernels(system), hessian),
                                 derive_kernels(model_kernels(system), False)),
            note=lambda d: f"{len(d[0])} NLP and {len(d[1])} model kernels, "
                           f"{sum(len(k.jac) for k in d[0].values())} Jacobian and "
                           f"{sum(len(k.hess) for k in d[0].values())} Hessian expressions")
        problem = build_problem(system, derived)
        return system, derived, model, problem

    def generate(self, system, derived, model, problem):
        return self.stage("generate", generate, problem, derived, model,
                          note=lambda f: f"{len(f)} files, {sum(len(t) for t in f.values()) / 1e3:.0f} kB of C; "
                                         f"NLP {problem.n_x} variables, {problem.n_g} constraints, "
                                         f"{problem.jacobian_nnz} Jacobian non-zeros")

    def build(self, hessian: bool | None = None):
        """Everything up to a compiled library: (system, problem, library path). The kernels' interfaces and the
        library are cached under the generation key, so a spec whose structure is unchanged (other runtime
        values included) skips the symbolic, generate and compile stages; its layout is made anew from the
        cached interfaces and the spec's values."""
        spec, mb = self.front()
        system = self.system(spec, mb, self.max_memory)
        if hessian is None:
            hessian = spec.solver.hessian == "exact"
        self.key = key = generation_key(system, hessian)
        path = os.path.join(self.build_root, f"nlp-{key}.json")  # by content: a renamed spec finds it
        entry = read_cache_entry(path)
        if entry is not None:
            for name in ("symbolic", "generate", "compile"):
                self.stage(name, lambda: None, note=lambda _: f"unchanged, cached ({key})")
            self.nlp_info, model = entry["nlp"], entry["model"]
            self.kernel_info = {**self.nlp_info, **model}
            return system, build_problem(system, self.nlp_info), entry["library"]
        _, derived, model, problem = self._symbolic(system, hessian)
        files = self.generate(system, derived, model, problem)
        lib, _, _ = self.compile(system, files)
        self.nlp_info = {name: KernelInfo.of(dk) for name, dk in derived.items()}
        model_info = {name: KernelInfo.of(dk) for name, dk in model.items()}
        self.kernel_info = {**self.nlp_info, **model_info}
        write_cache_entry(path, lib, self.nlp_info, model_info)
        return system, problem, lib

    def layout(self, system):
        """The NLP of a system whose generation key is this build's: the cached kernels, the system's values."""
        return build_problem(system, self.nlp_info)

    def compile(self, system, files):
        return self.stage("compile", build_library, files, self.build_root,
                          note=lambda r: f"{os.path.basename(r[0])} "
                                         f"({r[1]} of {r[2]} translation units compiled, the rest cached)")


# -- after the solve: the closed loop and the report of a written gait ---------------------------------------------


def simulate(result, steps: int = 3, perturb: float = 0.01, seed: int = 0, epsilon=None, controller=None,
             stabilize: bool = True):
    """The closed-loop analysis of a solved gait (an api.Result): first step, Poincaré map, the spec's
    event-based law (unless not `stabilize`), perturbed steps."""
    # the simulator loads scipy.integrate, which doubles the time to import the pipeline (best of 5: 1.5 s
    # against 3.3 s on a loaded machine): only what simulates pays for it, not `hybridc check` or --no-report
    from .simulate.run import GaitResult, analyse
    gr = GaitResult(result.system, result.problem, result.compiled.kernels, result.x, result.directory,
                    result.summary or {})
    return analyse(gr, steps, perturb, seed, epsilon=epsilon, controller=controller, stabilize=stabilize)


def record_analysis(result, a, stage_times: dict | None = None, arrays: bool = False) -> None:
    """The analysis into the result's directory: the `stability` and `simulation` blocks of summary.json, and
    with `arrays` the simulation itself (simulation.npz)."""
    from .simulate.run import simulation_arrays, summary_blocks  # scipy.integrate, as in simulate()
    blocks = summary_blocks(a)
    result.summary = result_directory.update_summary(result.directory, blocks, stage_times)
    result_directory.update_gait_law(result.directory, blocks["stability"].get("event_law"))
    if arrays:
        result_directory.write_arrays(result.directory, "simulation.npz", simulation_arrays(a))


def record_mujoco(result, run, summary: bool = True) -> None:
    """A MuJoCo run into the result's directory: mujoco.npz, and (with `summary`) the `mujoco` block of
    summary.json."""
    if summary:
        result.summary = result_directory.update_summary(result.directory,
                                                         {"mujoco": {**run.to_dict(), "hybridc_code": source_digest()}})
    result_directory.write_arrays(result.directory, "mujoco.npz", run.arrays)


def record_robustness(result, block: dict) -> None:
    """Robustness figures (simulate/robustness.py) into summary.json's `robustness` block."""
    result.summary = result_directory.update_summary(result.directory,
                                                     {"robustness": {**block, "hybridc_code": source_digest()}})


def write_report(result, a, **render) -> str:
    """report.html (and animation.gif) of a written gait and its analysis; returns the report's path."""
    from .report.html import report_files  # the simulator's modules, as in simulate()
    gait = result_directory.read(result.directory).gait
    files = report_files(result, a, gait, **render)
    for name, data in files.items():
        path = result_directory.write_file(result.directory, name, data)
    return path  # report.html is rendered last


def analyse_written(pipeline: Pipeline, result, steps: int = 3, perturb: float = 0.01, seed: int = 0) -> None:
    """What `hybridc build` does after a verified gait is written: a short simulation with the stability
    analysis (`[ simulate]`), recorded in summary.json, then report.html (`[   report]`). The gait is verified
    and written already: a failure here is reported (on stderr and in summary.json) but does not undo it."""
    from .simulate.run import orbit_words  # scipy.integrate, as in simulate()

    try:
        a = pipeline.stage(
            "simulate", simulate, result, steps, perturb, seed,
            note=lambda r: (f"first step {r.first_error['max_q_error']:.1e} from the optimised one; Poincaré max "
                            f"|eigenvalue| {r.stability.max_eigenvalue:.4f} "
                            f"({'stable' if r.stability.stable else 'NOT stable'})"
                            + (f", with the event-based law {r.law.max_eigenvalue:.4f} "
                               f"({'stable' if r.law.stable else 'NOT stable'})" if r.law is not None else
                               "; event-based law not designed" if r.law_error else "")
                            + f"; {steps} steps from "
                            f"{100 * perturb:g} %: {'admissible' if r.perturbed.admissible else 'NOT admissible'}, "
                            f"{orbit_words(r)}"))
    except Exception as exc:  # noqa: BLE001 - reported, the verified gait stays
        msg = f"{type(exc).__name__}: {exc}"
        print(f"hybridc: warning: the closed-loop simulation failed ({msg}); the gait is written, without "
              "stability analysis or report", file=sys.stderr)
        result.summary = result_directory.update_summary(result.directory, {"stability": {"error": msg}})
        return
    result.analysis = a
    record_analysis(result, a, {"simulate": pipeline.stage_times["simulate"]})
    try:
        pipeline.stage("report", lambda: write_report(result, a, gif_steps=min(2, steps), fps=12.0),
                       note=lambda p: os.path.relpath(p))
    except Exception as exc:  # noqa: BLE001 - reported, the verified gait and its analysis stay
        print(f"hybridc: warning: report.html was not written ({type(exc).__name__}: {exc})", file=sys.stderr)
        return
    result.summary = result_directory.update_summary(result.directory, {}, {"report": pipeline.stage_times["report"]})


def finish(pipeline: Pipeline, result, out: str, t0: float, report: bool = True) -> str:
    """Verify a solve, write it to `out` (a failed one to `out.failed`, raising BuildError after), then keep the
    previous analysis if `out` held exactly this gait, else simulate and report. Returns the directory."""
    tol = result.system.spec.verify_tolerance
    pipeline.stage("verify", result.verify,
                   note=lambda r: f"largest constraint violation {r.max_violation:.2e} "
                                  f"({'within' if r.max_violation <= tol else 'EXCEEDS'} {tol:g}), "
                                  "re-evaluated with pinocchio + numpy")
    kept = result_directory.kept_analysis(out, result.problem.x_names, result.x, source_digest()) \
        if result.success else None
    if kept is not None:
        from .simulate.event_law import law_spec  # scipy.integrate, as in simulate(); only for a gait kept
        spec = law_spec(result.system.spec.stabilize)
        if kept["blocks"].get("stability", {}).get("event_law", {}).get("design") != (spec and spec.design()):
            kept = None  # the same gait, but the spec's stabilize changed: the law is designed again

    written = pipeline.stage("write", lambda: result.write(out, dict(pipeline.stage_times), time.perf_counter() - t0),
                             note=lambda d: os.path.relpath(d))
    if not result.success:
        raise BuildError(f"no gait: {result.summary['failure']['message']}; last iterate saved in "
                         f"{os.path.relpath(written)} (not converged; earlier results untouched)")
    if kept is not None:  # the same gait as the previous build: its simulation and report still hold
        result_directory.restore_analysis(written, kept)
        for name in ("simulate", "report"):
            pipeline.stage(name, lambda: None, note=lambda _: "unchanged gait, kept from the previous build")
    elif report:
        analyse_written(pipeline, result)
    return written
