"""The pipeline, one stage after another: parse, model, symbolic, generate, compile, solve, verify.

Each stage takes the previous stage's value and returns a new one; `Pipeline` only times them and reports
a line of progress per stage.
"""
from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from .spec.loader import load_spec
from .spec.checks import check_names
from .model.multibody import load_multibody
from .hybrid.system import build_hybrid_system
from .symbolic.build import build_kernels, derive_kernels
from .symbolic.model_kernels import model_kernels
from .nlp.problem import build_problem
from .codegen.emit import generate
from .compile.build import build_library


@dataclass
class Pipeline:
    spec_path: str
    build_root: str = ".hybridc-build"
    quiet: bool = False
    stage_times: dict = field(default_factory=dict)
    out = None

    def stage(self, name: str, fn, *args, note=None):
        t0 = time.perf_counter()
        value = fn(*args)
        dt = time.perf_counter() - t0
        self.stage_times[name] = self.stage_times.get(name, 0.0) + dt
        if not self.quiet:
            text = note(value) if note else ""
            print(f"[{name:>9}] {dt:7.3f} s  {text}", file=self.out or sys.stdout, flush=True)
        return value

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

    def problem(self, hessian: bool = True):
        spec, mb = self.front()
        system = build_hybrid_system(spec, mb)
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

    def compile(self, system, files):
        build_dir = os.path.join(self.build_root, system.name)
        return self.stage("compile", build_library, files, build_dir,
                          note=lambda r: f"{os.path.basename(r[0])} "
                                         f"({r[1]} of {r[2]} translation units compiled, the rest cached)")
