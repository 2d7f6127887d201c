"""Code generation: one C file per kernel (value, sparse Jacobian, Lagrangian Hessian), a header, and the
problem file that loops each kernel over its nodes and exposes CasADi-convention entry points.

Output is deterministic: kernels in sorted order, inputs in block order, CSE temporaries numbered in order.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass

import jinja2

from ..symbolic.families import reference
from ..version import __version__
from .printer import cse_block

def _templates_dir() -> str:
    """templates/ of a source checkout, or the installed package hybridc.templates."""
    here = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "templates")
    if os.path.isdir(here):
        return here
    import hybridc.templates
    return os.path.dirname(hybridc.templates.__file__)


TEMPLATES = _templates_dir()


def _cjoin(values) -> str:
    """Comma-separated, wrapped every 20 values, so tables stay readable and diffs small."""
    items = [str(int(v)) if float(v).is_integer() and not isinstance(v, float) else repr(float(v)) for v in values]
    lines = [", ".join(items[k:k + 20]) for k in range(0, len(items), 20)]
    return ",\n  ".join(lines)


def _env() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), keep_trailing_newline=True,
                             trim_blocks=False, lstrip_blocks=False, undefined=jinja2.StrictUndefined)
    env.filters["cjoin"] = _cjoin
    return env


@dataclass
class CFunction:
    suffix: str
    signature: str
    comment: str
    loads: list
    temps: list
    body: list
    unused: list
    n_w: int
    prototypes: tuple = ()


# gcc's time grows faster than linearly with the length of one function (at -O0 mostly in the register
# allocator): a 12,000-statement Jacobian takes 18.7 s as one function and 7.1 s as six, and DURUS flat's whole
# library 93 s of CPU in parts of 2000 statements, 80 s in parts of 1000, 71 s of 500 and 66 s of 250; the
# parts also compile in parallel, one file each
CHUNK = 250
_ARGS = {"eval": "x, ix, p, out, w", "jac": "x, ix, p, out, m, w", "hess": "x, ix, p, lam, out, m, w"}
_ARG_NAMES = {"eval": ["x", "ix", "p", "out", "w"], "jac": ["x", "ix", "p", "out", "m", "w"],
              "hess": ["x", "ix", "p", "lam", "out", "m", "w"]}


def _split(fn: CFunction, kernel_name: str) -> list:
    """A long function as parts of at most CHUNK statements (sharing the work array) and a caller."""
    statements = fn.temps + fn.body
    if len(statements) <= CHUNK:
        return [fn]
    parts = []
    for k in range(0, len(statements), CHUNK):
        chunk = statements[k:k + CHUNK]
        text = "\n".join(chunk)
        refs = _input_refs(text)
        loads = [ld for ld in fn.loads if int(ld.split()[2][1:]) in refs]
        unused = [a for a in _ARG_NAMES[fn.suffix] if a not in ("x", "ix") and not _mentions(text, a)]
        if not loads:
            unused = ["x", "ix"] + unused
        parts.append(CFunction(f"{fn.suffix}_part{len(parts)}", fn.signature, f"{fn.comment} (part {len(parts)})",
                               loads, chunk, [], unused, fn.n_w))
    calls = [f"hc_{kernel_name}_{pt.suffix}({_ARGS[fn.suffix]});" for pt in parts]
    protos = tuple(f"void hc_{kernel_name}_{pt.suffix}({fn.signature});" for pt in parts)
    main = CFunction(fn.suffix, fn.signature, fn.comment, [], [], calls, [], fn.n_w, protos)
    return parts + [main]


def _function(suffix, comment, exprs, targets, kernel, extra_names=None, accumulate=False) -> CFunction:
    syms = kernel.input_symbols
    labels = [_comment_safe(x) for x in kernel.input_labels()]
    names = {s: f"v{j}" for j, s in enumerate(syms)}
    names.update({s: f"p[{k}]" for k, s in enumerate(kernel.params)})
    names.update(extra_names or {})
    definitions = kernel.tape.needed(exprs) if kernel.tape is not None else []
    temps, printed, n_w = cse_block(exprs, names, definitions=definitions)
    text = "\n".join(temps + printed)
    refs = _input_refs(text)
    used = [j for j in range(len(syms)) if j in refs]
    loads = [f"const double v{j} = x[ix[{j}]]; /* {labels[j]} */" for j in used]
    op = "+=" if accumulate else "="
    body = [f"{t} {op} {e};" for t, e in zip(targets, printed)]
    sig = {"eval": "const double *x, const hc_int *ix, const double *p, double *out, double *w",
           "jac": "const double *x, const hc_int *ix, const double *p, double *out, const hc_int *m, double *w",
           "hess": "const double *x, const hc_int *ix, const double *p, const double *lam, double *out, "
                   "const hc_int *m, double *w"}[suffix]
    unused = []
    if not used:
        unused += ["x", "ix"]
    if not any(_mentions(text, f"p[{k}]") for k in range(len(kernel.params))):
        unused.append("p")
    if n_w == 0:
        unused.append("w")
    if suffix == "hess" and "lam[" not in text:
        unused.append("lam")
    if not body:
        unused.append("out")
        if suffix != "eval":
            unused.append("m")
    return CFunction(suffix, sig, comment, loads, [t for t in temps], body, unused, n_w)


def _comment_safe(text: str) -> str:
    """Names from the spec and the URDF inside a C comment, which they must not end."""
    return text.replace("*/", "* /")


def _mentions(text: str, token: str) -> bool:
    return re.search(r"(?<![A-Za-z0-9_\[])" + re.escape(token) + r"(?![0-9A-Za-z_])", text) is not None


_INPUT_REF = re.compile(r"(?<![A-Za-z0-9_\[])v(\d+)(?![0-9A-Za-z_])")


def _input_refs(text: str) -> set:
    """The indices j of the kernel inputs `vj` a piece of C uses: one scan of the text, not one per input."""
    return {int(j) for j in _INPUT_REF.findall(text)}


def kernel_source(dk, functions=("eval", "jac", "hess")) -> tuple:
    """C sources of one kernel ({'eval', 'jac', 'hess'} -> text) and the size of the work array it needs. The
    sources do not name the spec: a spec renamed compiles to the same objects (compiler/build.py caches them by
    their text)."""
    k = dk.kernel
    makers = {
        "eval": lambda: _function("eval", "constraint or cost values", k.outputs,
                                  [f"out[{i}]" for i in range(len(k.outputs))], k),
        "jac": lambda: _function("jac", "Jacobian non-zeros (output, input): " + _pairs([(a, b) for a, b, _ in dk.jac]),
                                 [e for _, _, e in dk.jac], [f"out[m[{i}]]" for i in range(len(dk.jac))], k),
        "hess": lambda: _function("hess", "upper Hessian of sum_k lam[k] out[k]: "
                                  + _pairs([(a, b) for a, b, _ in dk.hess]), [e for _, _, e in dk.hess],
                                  [f"out[m[{i}]]" for i in range(len(dk.hess))], k,
                                  extra_names={s: f"lam[{i}]" for i, s in enumerate(dk.multipliers)},
                                  accumulate=True),
    }
    fns = [makers[f]() for f in ("eval", "jac", "hess") if f in functions]  # only what is asked for
    fns = [part for f in fns for part in _split(f, k.name)]
    blocks = ", ".join(f"{n}[{len(s)}]" for n, s in k.inputs)
    env = _env()
    sources = {}
    for fn in fns:  # one file per function: gcc works on them in parallel and caches each
        sources[fn.suffix] = env.get_template("kernel.c.j2").render(
            name=k.name, description=_comment_safe(k.description), reference=reference(k.equations),
            version=__version__,
            n_in=len(k.input_symbols), n_out=len(k.outputs), blocks=blocks, jac_nnz=len(dk.jac),
            hess_nnz=len(dk.hess), functions=[fn])
    return sources, max(f.n_w for f in fns)


def _pairs(pairs) -> str:
    if len(pairs) > 12:
        return f"{len(pairs)} entries"
    return " ".join(f"({a},{b})" for a, b in pairs) or "none"


def generate(problem, derived: dict, model: dict | None = None) -> dict:
    """All generated files: {relative path: text}. `model` holds the derived model kernels (value and
    Jacobian only, not looped over nodes)."""
    files = {}
    sz_w = 0
    for name in sorted(model or {}):
        srcs, n_w = kernel_source(model[name], functions=("eval", "jac"))
        sz_w = max(sz_w, n_w)
        for suffix, src in srcs.items():
            files[f"model/{name}_{suffix}.c"] = src
    kinfo = []
    for use in problem.kernels:
        dk = derived[use.info.name]
        k = dk.kernel
        srcs, n_w = kernel_source(dk)
        for suffix, src in srcs.items():
            files[f"kernels/{k.name}_{suffix}.c"] = src
        sz_w = max(sz_w, n_w)
        inst = use.instances
        info = dict(name=k.name, reference=reference(k.equations), n_inst=len(inst), n_in=len(k.input_symbols),
                    n_p=len(k.params), objective=k.objective, jac_nnz=len(dk.jac), hess_nnz=len(dk.hess),
                    ix=[int(v) for i in inst for v in i.inputs], p_offset=use.p_offset,
                    row=[int(i.row) for i in inst],
                    jmap=[int(v) for i in inst for v in (i.jac_map if i.jac_map is not None else [])],
                    jcol=[int(j) for _, j, _ in dk.jac],
                    hmap=[int(v) for i in inst for v in i.hess_map])
        kinfo.append(info)
    grad_buf = max([i["jac_nnz"] for i in kinfo if i["objective"]] + [1])
    sz_w += grad_buf
    jac_sp = _csc(problem.jac_rows, problem.jac_cols, problem.n_x)
    hess_sp = _csc(problem.hess_rows, problem.hess_cols, problem.n_x)
    entry = [
        dict(name="nlp_f", comment="objective f(x)", inputs=[("x", "sp_x"), ("p", "sp_p")],
             outputs=[("f", "sp_scalar")], body="if (res[0]) res[0][0] = eval_f(arg[0], arg[1], w);"),
        dict(name="nlp_g", comment="constraints g(x)", inputs=[("x", "sp_x"), ("p", "sp_p")],
             outputs=[("g", "sp_g")], body="if (res[0]) eval_g(arg[0], arg[1], res[0], w);"),
        dict(name="nlp_grad_f", comment="objective and its gradient", inputs=[("x", "sp_x"), ("p", "sp_p")],
             outputs=[("f", "sp_scalar"), ("grad_f_x", "sp_x")],
             body="if (res[0]) res[0][0] = eval_f(arg[0], arg[1], w);\n  if (res[1]) eval_grad_f(arg[0], arg[1], res[1], w);"),
        dict(name="nlp_jac_g", comment="constraints and their sparse Jacobian (CSC)",
             inputs=[("x", "sp_x"), ("p", "sp_p")], outputs=[("g", "sp_g"), ("jac_g_x", "sp_jac")],
             body="if (res[0]) eval_g(arg[0], arg[1], res[0], w);\n  if (res[1]) eval_jac_g(arg[0], arg[1], res[1], w);"),
        dict(name="nlp_hess_l", comment="upper triangle of the Hessian of the Lagrangian (CSC)",
             inputs=[("x", "sp_x"), ("p", "sp_p"), ("lam_f", "sp_scalar"), ("lam_g", "sp_g")],
             outputs=[("triu_hess_gamma_x_x", "sp_hess")],
             body="if (res[0]) eval_hess(arg[0], arg[1], arg[2] ? arg[2][0] : 0.0, arg[3] ? arg[3] : zeros_g, res[0], w);"),
    ]
    env = _env()
    files["problem.c"] = env.get_template("problem.c.j2").render(
        version=__version__, n_x=problem.n_x, n_g=problem.n_g, n_p=len(problem.params),
        jac_nnz=problem.jacobian_nnz, hess_nnz=len(problem.hess_rows), sz_w=sz_w, kernels=kinfo,
        grad_buf=grad_buf, jac_sp=jac_sp, hess_sp=hess_sp, entry_points=entry)
    files["hybridc.h"] = env.get_template("hybridc.h.j2").render(
        version=__version__, kernels=[i["name"] for i in kinfo],
        model_kernels=sorted(model or {}))
    return files


def _csc(rows, cols, ncol) -> list:
    """colind (ncol + 1) followed by the row indices of a CSC matrix whose entries are in CSC order."""
    import numpy as np
    colind = np.zeros(ncol + 1, dtype=np.int64)
    np.add.at(colind, np.asarray(cols, dtype=np.int64) + 1, 1)
    colind = np.cumsum(colind)
    return [int(v) for v in colind] + [int(r) for r in rows]
