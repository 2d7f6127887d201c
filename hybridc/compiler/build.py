"""Compile generated C into a shared library: files in parallel, objects cached by a hash of their source.

An unchanged spec regenerates identical sources, so every object and the library itself are found in the
cache and the rebuild does not call gcc at all. The sources do not name the spec, and one build directory
serves every spec: a renamed spec, or two specs with the same structure, share objects and library. Files are written to a temporary name and renamed, so an
interrupted build never leaves a half-written object that a later build would trust.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import uuid
from concurrent.futures import ThreadPoolExecutor

from ..errors import BuildError
from ..fileio import atomic_write, sweep_stale, temporary_prefix

CFLAGS = ["-fPIC", "-std=c99", "-Wall", "-Wextra", "-fno-math-errno"]
# Generated kernels are compiled without optimisation by default: gcc's optimisers are superlinear in the
# length of a straight-line function (RABBIT's dynamics Hessian, 140 kB: 3.8 s at -O1, 0.7 s at -O0), and the
# kernels are a few per cent of a solve either way (RABBIT: 24 ms of function time at -O0 against 22 ms at
# -O1, in a 0.41 s solve), while the whole cold compile drops from 3.5 s to 2.1 s. HYBRIDC_OPT=1 (or 2)
# optimises the short files for long solves; files of AUTO_O1_LIMIT characters or more stay at -O0.
AUTO_O1_LIMIT = 30_000


def optimisation_flag(source: str, level: str | None = None) -> str:
    level = level or os.environ.get("HYBRIDC_OPT", "0")
    if level in ("auto", "1", "2") and len(source) >= AUTO_O1_LIMIT and not source.startswith("#include"):
        return "-O0"
    if level == "auto":
        return "-O1"
    return f"-O{level}"


def compiler() -> str:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        where = "named by the CC environment variable" if "CC" in os.environ else "the default, CC is not set"
        raise BuildError(f"C compiler '{cc}' not found on PATH ({where}); install gcc or set CC to a C compiler")
    return cc


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p.encode() if isinstance(p, str) else p)
        h.update(b"\0")
    return h.hexdigest()[:20]


def _run(cmd, what: str) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"cannot run C compiler '{cmd[0]}': {exc.strerror or exc}") from None
    if proc.returncode != 0:
        output = (proc.stderr or "") + (proc.stdout or "")
        lines = [ln for ln in output.splitlines() if "error" in ln.lower()] or output.splitlines()
        first = lines[0].strip() if lines else f"exit code {proc.returncode} and no output"
        raise BuildError(f"C compiler {cmd[0]} failed on {what}: {first}")


def _translation_units(files: dict) -> dict:
    """Long sources compile alone; short ones are bundled (by #include) into units of about
    AUTO_O1_LIMIT characters, since starting gcc costs more than compiling a small kernel."""
    units, bundle, size = {}, [], 0

    def flush():
        nonlocal bundle, size
        if bundle:
            name = f"bundle{len([u for u in units if u.startswith('bundle')]):02d}.c"
            units[name] = "".join(f'#include "{rel}"\n' for rel in bundle) + "".join(
                f"/* {rel}: {_digest(files[rel])} */\n" for rel in bundle)
            bundle, size = [], 0

    for rel in sorted(p for p in files if p.endswith(".c")):
        n = len(files[rel])
        if n >= AUTO_O1_LIMIT:
            units[rel] = files[rel]
            continue
        if size + n > AUTO_O1_LIMIT:
            flush()
        bundle.append(rel)
        size += n
    flush()
    return units


def build_library(files: dict, build_dir: str, jobs: int | None = None, optimise: str | None = None) -> tuple:
    """Compile {relative path: source} into a shared library.

    Returns (library path, translation units compiled now, translation units in all)."""
    cc = compiler()
    header = files.get("hybridc.h", "")
    obj_dir = os.path.join(build_dir, "obj")
    os.makedirs(obj_dir, exist_ok=True)
    for directory in (build_dir, obj_dir, os.path.join(build_dir, "src")):  # leftovers of killed builds; never
        sweep_stale(directory)  # read, only tidied
    units = _translation_units(files)
    objects, todo = [], []
    for rel, text in units.items():
        flags = [optimisation_flag(text, optimise), *CFLAGS]
        key = _digest(cc, " ".join(flags), header, text)
        obj = os.path.join(obj_dir, f"{os.path.basename(rel)[:-2]}-{key}.o")
        objects.append(obj)
        if not os.path.exists(obj):
            todo.append((rel, obj, flags))
    # biggest first, so the long files do not end up last on one core
    todo.sort(key=lambda item: -len(units[item[0]]))
    lib_key = _digest(*[os.path.basename(o) for o in objects])
    lib = os.path.join(build_dir, f"libhybridc-{lib_key}.so")
    if os.path.exists(lib):
        return lib, 0, len(units)
    src_dir = os.path.join(build_dir, "src", lib_key)  # one library's sources: builds of other specs share build_dir
    if todo:
        for rel, text in {**files, **units}.items():  # for the compiler and for a person debugging
            atomic_write(os.path.join(src_dir, rel), text)

    def compile_one(item):
        rel, obj, flags = item
        tmp = _temporary(obj)
        try:
            _run([cc, *flags, "-I", src_dir, "-c", os.path.join(src_dir, rel), "-o", tmp], rel)
            os.replace(tmp, obj)
        finally:
            _remove(tmp)

    pool = ThreadPoolExecutor(max_workers=jobs or os.cpu_count() or 2)
    try:
        for future in [pool.submit(compile_one, item) for item in todo]:
            future.result()  # the first failure, in the order submitted
    finally:  # on a failure or an interrupt, do not start the files still waiting
        pool.shutdown(wait=True, cancel_futures=True)
    tmp = _temporary(lib)
    try:
        _run([cc, "-shared", "-o", tmp, *objects, "-lm"], "linking")
        os.replace(tmp, lib)
    finally:
        _remove(tmp)
    return lib, len(todo), len(units)


def _temporary(path: str) -> str:
    """A name beside `path` that no other build (or a killed one's leftover compiler) writes to: objects and
    libraries appear under their final name only when complete, by a rename."""
    return f"{path}{temporary_prefix()}{uuid.uuid4().hex[:8]}"


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
