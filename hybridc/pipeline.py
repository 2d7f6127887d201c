"""The pipeline, one stage after another: parse, model, symbolic, generate, compile, solve, verify.

Each stage takes the previous stage's value and returns a new one; `Pipeline` only times them and reports
a line of progress per stage.
"""
from __future__ import annotations

import copy
import functools
import hashlib
import os
import pickle
import sys
import time
from dataclasses import dataclass, field

from .spec.loader import load_spec
from .spec.checks import check_names
from .hybrid.checks import check_system
from .solve.options import check_solver_options
from .model.multibody import load_multibody
from .hybrid.system import build_hybrid_system
from .symbolic.build import build_kernels, derive_kernels
from .symbolic.model_kernels import model_kernels
from .nlp.problem import build_problem
from .codegen.emit import generate
from .compile.build import build_library
from .compile.library import KernelInfo
from .fileio import atomic_write

_PACKAGE = os.path.dirname(os.path.abspath(__file__))


@functools.lru_cache(maxsize=None)
def source_digest() -> str:
    """Hash of hybridc's own code and templates: generated code depends on them as much as on the spec. Computed
    once per process (a build asks for it for the cache key and for its closed-loop analysis)."""
    from .codegen.emit import TEMPLATES
    h = hashlib.sha256()
    for root in (_PACKAGE, TEMPLATES):
        for base, dirs, names in os.walk(root):
            dirs.sort()
            for name in sorted(names):
                if name.endswith((".py", ".j2")):
                    with open(os.path.join(base, name), "rb") as fh:
                        h.update(name.encode() + fh.read())
    return h.hexdigest()


def _generation_key(spec) -> str:
    """What the generated code depends on: the spec without its solver options, initial guess and tolerance,
    and without file positions, so that tuning the solve does not regenerate the C."""
    import dataclasses

    def canon(obj):
        if dataclasses.is_dataclass(obj):
            return {f.name: canon(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                    if f.name not in ("loc", "solver", "initial_guess", "verify_tolerance", "file")}
        if isinstance(obj, dict):
            return {str(k): canon(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [canon(v) for v in obj]
        return str(obj) if isinstance(obj, str) else obj

    return repr(canon(spec))


@dataclass
class Pipeline:
    spec_path: str
    build_root: str = ".hybridc-build"
    quiet: bool = False
    stage_times: dict = field(default_factory=dict)
    out = None
    kernel_info = None  # name -> KernelInfo of every compiled kernel, set by build()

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
        spec = self.stage("parse", load_spec, self.spec_path,
                          note=lambda s: f"{s.name}: {len(s.domains)} domain(s), {len(s.edges)} edge(s)")
        mb = self.stage("model", self._model, spec,
                        note=lambda m: f"{m.name}: {m.n} coordinates, {len(m.links)} links, "
                                       f"{m.total_mass:.2f} kg, base {m.base}")
        return spec, mb

    def _model(self, spec):
        mb = load_multibody(spec.robot.urdf, spec.robot.base, spec.robot.loc)
        check_names(spec, mb.coordinates, mb.actuable, list(mb.links))
        return mb

    @staticmethod
    def system(spec, mb):
        """The hybrid system, with the checks that need the model (eq. 16, output rank, phase variable) and the
        solver options."""
        system = build_hybrid_system(spec, mb)
        check_system(system)
        check_solver_options(spec.solver)
        return system

    def problem(self, hessian: bool | None = None):
        """Up to the NLP layout; Hessians are derived when the spec's solver uses them (or `hessian` says)."""
        spec, mb = self.front()
        system = self.system(spec, mb)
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
        return self.stage("generate", generate, problem, derived, system.name, model,
                          note=lambda f: f"{len(f)} files, {sum(len(t) for t in f.values()) / 1e3:.0f} kB of C; "
                                         f"NLP {problem.n_x} variables, {problem.n_g} constraints, "
                                         f"{problem.jacobian_nnz} Jacobian non-zeros")

    def build(self, hessian: bool | None = None):
        """Everything up to a compiled library: (system, problem, library path). The NLP layout and the
        library are cached under a key of the spec, the URDF and hybridc's own code, so an unchanged spec
        skips the symbolic, generate and compile stages."""
        spec, mb = self.front()
        system = self.system(spec, mb)
        if hessian is None:
            hessian = spec.solver.hessian == "exact"
        h = hashlib.sha256(source_digest().encode())
        h.update(_generation_key(spec).encode())
        with open(spec.robot.urdf, "rb") as fh:
            h.update(fh.read())
        h.update(b"exact" if hessian else b"lbfgs")
        key = h.hexdigest()[:20]
        cache = os.path.join(self.build_root, system.name, f"nlp-{key}.pickle")
        if os.path.exists(cache):
            with open(cache, "rb") as fh:
                entry = pickle.load(fh)
            if os.path.exists(entry["library"]):
                for name in ("symbolic", "generate", "compile"):
                    self.stage(name, lambda: None, note=lambda _: f"unchanged, cached ({key})")
                self.kernel_info = entry["kernels"]
                return system, entry["problem"], entry["library"]
        _, derived, model, problem = self._symbolic(system, hessian)
        files = self.generate(system, derived, model, problem)
        lib, _, _ = self.compile(system, files)
        slim = copy.copy(problem)
        slim.kernels = []  # the layout is all that solving and verifying need
        self.kernel_info = {name: KernelInfo.of(dk) for name, dk in {**derived, **model}.items()}
        atomic_write(cache, pickle.dumps({"problem": slim, "library": os.path.abspath(lib),
                                          "kernels": self.kernel_info}), mode="wb")
        return system, problem, lib

    def compile(self, system, files):
        build_dir = os.path.join(self.build_root, system.name)
        return self.stage("compile", build_library, files, build_dir,
                          note=lambda r: f"{os.path.basename(r[0])} "
                                         f"({r[1]} of {r[2]} translation units compiled, the rest cached)")
