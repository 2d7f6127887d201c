"""Faults of the machine rather than mistakes of the user, through the command line: a build killed at random
points, a result directory that cannot be written, the disk filling up during the write, a damaged build cache,
and an NLP too large for the memory. Each gives one line on stderr (or none, for a kill) and loses no result.

Every build here is forked from one process that has imported hybridc (`_Forker`): it then starts in
milliseconds instead of the second or two that importing numpy, SymEngine, CasADi and pinocchio takes, which
is what lets the kill loop's 42 builds fit in CI time. The spec is RABBIT with five cardinal nodes and L-BFGS,
whose code generates and compiles in a third of the exact Hessian's time; the builds that only have to succeed
start from the good gait, with options under which L-BFGS takes 6 iterations from it instead of 39."""
from __future__ import annotations

import glob
import json
import os
import random
import re
import select
import shutil
import signal
import stat
import subprocess
import sys
import time
import types

import pytest

from test_failures import RESULT_FILES, _compilers_running, _contents, _good_build, _one_error_line

pytestmark = pytest.mark.faults  # `pytest -m faults` runs these alone

_FORKER = r'''
import ctypes, json, os, resource, signal, sys, traceback
from hybridc import api, cli, pipeline  # noqa: F401 - imported once, before the builds are forked


def drop_permission_override():
    """Root without CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH and CAP_FOWNER: permission bits then stop it as they
    stop any user (a no-op for a user without them)."""
    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]

    libc = ctypes.CDLL(None, use_errno=True)
    header, data = Header(0x20080522, 0), (Data * 2)()  # _LINUX_CAPABILITY_VERSION_3
    if libc.capget(ctypes.byref(header), data) != 0:
        raise OSError(ctypes.get_errno(), "capget")
    for name in ("effective", "permitted", "inheritable"):
        setattr(data[0], name, getattr(data[0], name) & ~0b1110)
    if libc.capset(ctypes.byref(header), data) != 0:
        raise OSError(ctypes.get_errno(), "capset")


for line in sys.stdin:
    job = json.loads(line)
    pid = os.fork()
    if pid == 0:
        os.setpgid(0, 0)  # a group of its own: a kill takes its compilers too
        for fd, path in ((1, job["stdout"]), (2, job["stderr"])):
            os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), fd)
        sys.stdout, sys.stderr = open(1, "w", buffering=1), open(2, "w", buffering=1)
        if job.get("file_size_limit"):  # as a full disk: writes fail with EFBIG instead of a SIGXFSZ kill
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (job["file_size_limit"],) * 2)
        if job.get("as_user"):
            drop_permission_override()
        try:
            code = cli.main(job["args"])
        except SystemExit as exc:
            code = exc.code
        except BaseException:
            traceback.print_exc()
            code = 1
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    print(pid, flush=True)
    print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
'''


class _Forker:
    """A process with hybridc imported that forks one `hybridc` command at a time."""

    def __init__(self, logs):
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")  # as cli.main sets them
        self.proc = subprocess.Popen([sys.executable, "-c", _FORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     bufsize=0, env=env)
        self.logs, self.count, self.running = logs, 0, None

    def line(self) -> str:
        """One line of the forker, read byte by byte: nothing past it is buffered, so `select` tells whether
        the next one (a build's exit status) is there."""
        out = b""
        while not out.endswith(b"\n"):
            byte = os.read(self.proc.stdout.fileno(), 1)
            assert byte, "the forker died"
            out += byte
        return out.decode()

    def start(self, *args, **options) -> "_Build":
        if self.running is not None:  # left running by a failed test: its exit status comes first
            self.running.kill()
            self.running.wait()
        self.count += 1
        out, err = (os.path.join(self.logs, f"{self.count}.{k}") for k in ("out", "err"))
        for path in (out, err):  # there before the build writes to them
            open(path, "w").close()
        job = {"args": [str(a) for a in args], "stdout": out, "stderr": err, **options}
        self.proc.stdin.write((json.dumps(job) + "\n").encode())
        self.running = _Build(self, int(self.line()), out, err)
        return self.running

    def run(self, *args, **options) -> "_Build":
        build = self.start(*args, **options)
        build.wait()
        return build

    def close(self) -> None:
        if self.running is not None:
            self.running.kill()
        self.proc.stdin.close()
        try:
            self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.proc.kill()


class _Build:
    def __init__(self, forker, pid, out, err):
        self.forker, self.pid, self.out, self.err, self.returncode = forker, pid, out, err, None

    @property
    def stdout(self) -> str:
        with open(self.out) as fh:
            return fh.read()

    @property
    def stderr(self) -> str:
        with open(self.err) as fh:
            return fh.read()

    def ended(self) -> bool:
        return self.returncode is not None or bool(select.select([self.forker.proc.stdout], [], [], 0)[0])

    def wait(self) -> int:
        if self.returncode is None:
            self.returncode = int(self.forker.line())
            self.forker.running = None
        return self.returncode

    def wait_until(self, ready, timeout: float = 120.0) -> bool:
        """Poll `ready()` until it holds (True) or the build ends first (False)."""
        deadline = time.monotonic() + timeout
        while not ready():
            if self.ended():
                return ready()
            assert time.monotonic() < deadline, self.stdout
            time.sleep(0.0005)
        return True

    def kill(self) -> None:
        try:
            os.killpg(self.pid, signal.SIGKILL)
        except ProcessLookupError:  # ended already
            pass


ORDER = ("parse", "model", "symbolic", "generate", "compile", "solve", "verify", "write")


def _stage_times(stdout: str) -> dict:
    return {m.group(1): float(m.group(2)) for m in re.finditer(r"^\[ *(\w+)\] +([0-9.]+) s", stdout, re.M)}


def _stopped_in(stdout: str) -> str:
    """The stage a build was in when it stopped: the one after its last progress line."""
    done = [name for name in re.findall(r"^\[ *(\w+)\]", stdout, re.M) if name in ORDER]
    if not done:
        return "parse"
    return ORDER[ORDER.index(done[-1]) + 1] if done[-1] != "write" else "after write"


@pytest.fixture(scope="module")
def faults(tmp_path_factory):
    """The forker, and a directory with a build directory, the spec and its good gait in `good/`; `warm` are
    the options that start a build from that gait, `times` the stage times of the first (cold) build."""
    root = tmp_path_factory.mktemp("faults")
    logs = root / "logs"
    logs.mkdir()
    forker = _Forker(str(logs))
    spec, first = _good_build(root, "rabbit_faults", hessian="limited-memory", run=forker.run)
    warm = ["--set", "initial_guess.type=file", "--set", f"initial_guess.path={root / 'good'}",
            "--set", "solver.tol=1e-4", "--set", "solver.options.limited_memory_initialization=constant"]

    def build(out, *extra, **options):
        return forker.run("build", spec, "--out", out, "--build-dir", root / "build", "--no-report", *warm, *extra,
                          **options)

    yield types.SimpleNamespace(root=root, forker=forker, spec=spec, warm=warm, times=_stage_times(first.stdout),
                                build_dir=root / "build", build=build)
    forker.close()


def _copy_of_good(faults, name: str):
    out = faults.root / name
    shutil.copytree(faults.root / "good", out)
    return out, _contents(out)


def _leftovers(out) -> list:
    """Temporary or old copies of a result directory beside it."""
    return [n for n in os.listdir(out.parent) if n.startswith(f".{out.name}.")]


def _complete(out) -> bool:
    """`out` holds a whole, successful result."""
    if not (out.is_dir() and RESULT_FILES <= set(os.listdir(out))):
        return False
    return json.loads((out / "summary.json").read_text())["success"] is True


# --------------------------------------------------------------------------------------------------------------
# the build cache (the first two rows, in one line each and through the command line)


def test_a_cut_short_cache_entry_is_rebuilt_with_one_note(faults):
    (entry,) = glob.glob(str(faults.build_dir / "nlp-*.json"))
    text = open(entry).read()
    with open(entry, "w") as fh:
        fh.write(text[: len(text) // 2])
    proc = faults.build(faults.root / "after_cut")
    assert proc.returncode == 0, proc.stderr
    assert re.fullmatch(rf"hybridc: cache entry {re.escape(entry)} is damaged \(JSONDecodeError: .+\); "
                        r"rebuilding it\n", proc.stderr), proc.stderr
    assert re.search(r"^\[ generate\] +[0-9.]+ s  \d+ files", proc.stdout, re.M), proc.stdout
    assert json.load(open(entry))["library_size"] > 0
    assert _complete(faults.root / "after_cut")


def test_an_emptied_library_is_linked_again_with_one_note(faults):
    (library,) = glob.glob(str(faults.build_dir / "libhybridc-*.so"))
    open(library, "wb").close()
    proc = faults.build(faults.root / "after_empty")
    assert proc.returncode == 0, proc.stderr
    assert re.fullmatch(r"hybridc: cache entry \S+ is damaged \(ValueError: libhybridc-\w+\.so changed since it "
                        r"was built\); rebuilding it\n", proc.stderr), proc.stderr
    assert re.search(r"^\[  compile\] .* \(0 of \d+ translation units compiled", proc.stdout, re.M), proc.stdout
    assert os.path.getsize(library) > 0 and _complete(faults.root / "after_empty")


# --------------------------------------------------------------------------------------------------------------
# the size guard (the row of cardinal_nodes: 20000, on a machine of 1 GB)


def test_a_large_nlp_is_refused_before_it_is_laid_out(faults, monkeypatch, capsys):
    import hybridc.pipeline as pipeline
    from hybridc.cli import main

    def forbidden(*args, **kwargs):
        raise AssertionError("laid out before the size was checked")

    monkeypatch.setattr(pipeline, "build_hybrid_system", forbidden)
    monkeypatch.setattr(pipeline, "build_problem", forbidden)
    rc = main(["check", faults.spec, "--set", "domains.right_stance.cardinal_nodes=20000", "--max-memory", "1G"])
    err = capsys.readouterr().err
    assert rc == 2
    assert _one_error_line(types.SimpleNamespace(stderr=err)) == (
        f"{faults.spec}:21: domains.right_stance: the NLP would have at least 999,975 variables ('right_stance': "
        "39,999 nodes of 25 variables), more than the 166,666 that fit in --max-memory 1 GB; use fewer "
        "cardinal_nodes, or a larger --max-memory")


# --------------------------------------------------------------------------------------------------------------
# the result directory


def test_a_read_only_result_directory_is_one_line_and_loses_nothing(faults):
    out, before = _copy_of_good(faults, "read_only")
    holder = faults.root / "read_only_holder"
    holder.mkdir()
    paths = [out, *(out / n for n in os.listdir(out)), holder]
    for path in paths:
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        # root too: the build runs without the capabilities that write past permission bits
        proc = faults.build(out, as_user=True)
        assert proc.returncode == 2, proc.stderr
        assert _one_error_line(proc) == (f"cannot write the result to '{out}': '{out}' is read-only; earlier "
                                         "results are untouched; make it writable or choose another --out")
        assert "[    solve]" not in proc.stdout  # refused before the solve, which would be lost
        assert _contents(out) == before and not _leftovers(out)

        proc = faults.build(holder / "res", as_user=True)
        assert proc.returncode == 2, proc.stderr
        assert _one_error_line(proc) == (f"cannot write the result to '{holder / 'res'}': the directory that "
                                         f"holds it, '{holder}', is read-only; earlier results are untouched; "
                                         "make it writable or choose another --out")
        assert os.listdir(holder) == []
    finally:
        for path in paths:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)


def test_a_disk_that_fills_up_during_the_write_leaves_the_old_result(faults):
    out, before = _copy_of_good(faults, "disk_full")
    sizes = {name: os.path.getsize(out / name) for name in RESULT_FILES}
    limit = 16384  # gait.yaml and trajectories.npz fit, solution.npz does not: the write fails half-way
    assert sizes["gait.yaml"] < limit and sizes["trajectories.npz"] < limit < sizes["solution.npz"], sizes
    proc = faults.build(out, "--quiet", file_size_limit=limit)
    assert proc.returncode == 1, proc.stderr
    assert _one_error_line(proc) == f"cannot write the result to '{out}': File too large; earlier results are untouched"
    assert _contents(out) == before and not _leftovers(out)


# --------------------------------------------------------------------------------------------------------------
# a build killed at random points

# the progress line that ends the stage before each stage; those of the symbolic, generate and compile stages
# print only when they run, that is when the cache has no entry for the spec (and for compile, no library)
AFTER = {"symbolic": "model", "generate": "symbolic", "compile": "generate", "solve": "compile", "write": "verify"}
ROUNDS = ["symbolic"] * 4 + ["generate"] * 4 + ["compile"] * 3 + ["solve"] * 4 + ["write"] * 5


def test_a_build_killed_anywhere_loses_nothing_and_the_next_one_succeeds(faults):
    """SIGKILL (no clean-up) to the build and its compilers at a random point of a random stage, 20 times; after
    each kill the result directory holds the earlier gait byte for byte (or, killed after the swap, the complete
    new one), and the next build succeeds, with no note and no leftovers. A build that ended before its signal
    (the write lasts milliseconds) does not count, and its round comes again."""
    rng = random.Random(18)
    out, before = _copy_of_good(faults, "killed")
    good = _contents(faults.root / "good")
    times = dict(faults.times)  # then those of the last build that ran the stage: the warm solve's, the load's
    hits, plan = [], rng.sample(ROUNDS, len(ROUNDS))
    while plan:
        assert len(hits) < 2 * len(ROUNDS), hits
        target = plan.pop(0)
        if target in ("symbolic", "generate", "compile"):
            for path in glob.glob(str(faults.build_dir / "nlp-*.json")):
                os.remove(path)
        if target == "compile":  # linked anew from the objects, one of which (a small one) is compiled again
            for path in glob.glob(str(faults.build_dir / "libhybridc-*.so")):
                os.remove(path)
            objects = sorted(glob.glob(str(faults.build_dir / "obj" / "*.o")), key=os.path.getsize)
            os.remove(rng.choice(objects[:4]))
        args = ["build", faults.spec, "--out", out, "--build-dir", faults.build_dir, "--no-report"]
        victim = faults.forker.start(*args, *faults.warm)
        started = victim.wait_until(lambda: re.search(rf"^\[ *{AFTER[target]}\]", victim.stdout, re.M))
        assert started, f"{target}: {victim.stdout}{victim.stderr}"
        if target == "compile":
            victim.wait_until(lambda: _compilers_running(victim.pid))
            delay = rng.uniform(0.0, 0.02)  # a small unit compiles and links in about 0.1 s on a quiet machine
        elif target == "write":  # the write lasts a few ms: from the moment its temporary directory appears
            victim.wait_until(lambda: [n for n in os.listdir(out.parent) if n.startswith(f".killed.tmp{victim.pid}-")])
            delay = rng.uniform(0.0, times["write"])
        else:
            delay = rng.uniform(0.0, 0.9 * times[target])
        time.sleep(delay)
        victim.kill()
        rc = victim.wait()
        hit = _stopped_in(victim.stdout) if rc == -signal.SIGKILL else "not killed"
        hits.append((target, hit, round(delay, 3)))
        assert rc in (-signal.SIGKILL, 0), (rc, victim.stderr)
        assert victim.stderr == ""
        if rc == 0:
            plan.append(target)

        if not out.exists():  # killed between the swap's two renames: the earlier gait waits under its old name
            (old,) = [n for n in _leftovers(out) if n.startswith(".killed.old.tmp")]
            assert _contents(out.parent / old) == before
        elif _contents(out) != before:  # only the swap at the end of the write changes it, and then completely
            assert hit in ("write", "after write", "not killed"), hits
            assert _complete(out)

        proc = faults.build(out)
        assert proc.returncode == 0, (hits, proc.stderr)
        assert proc.stderr == "", (hits, proc.stderr)  # not even a note: a kill leaves no damaged cache entry
        assert _complete(out) and not _leftovers(out), (hits, _leftovers(out))
        before = _contents(out)
        times.update({name: t for name, t in _stage_times(proc.stdout).items() if t > 0})  # not the cached ones

    print("(stage aimed at, stage killed in, delay s):", hits)  # shown with -rP
    assert {"symbolic", "generate", "compile", "solve", "write"} <= {hit for _, hit, _ in hits}, hits
    assert _contents(faults.root / "good") == good
