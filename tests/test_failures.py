"""Failures that are not the user's typo, through the command line: a solve that does not converge, a missing or
failing C compiler, a build killed or interrupted while it compiles, and two builds at once in one build
directory. Each exits with one line on stderr and leaves earlier results as they were.

The specs are RABBIT with five cardinal nodes; they share one build directory, so each distinct spec compiles
once."""
from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")
RESULT_FILES = {"gait.yaml", "trajectories.npz", "solution.npz", "summary.json"}


def _spec(directory, name: str, max_iter: int = 1000, hessian: str = "exact", shin: str = "0.4") -> str:
    """RABBIT at 5 cardinal nodes; `shin` (the feet's offset, m) gives code of its own: the build cache keys on
    the generated code, not on the spec's name."""
    text = open(RABBIT).read()
    for old, new in (("cardinal_nodes: 13", "cardinal_nodes: 5"), ("name: rabbit", f"name: {name}"),
                     ("max_iter: 1000", f"max_iter: {max_iter}"), ("hessian: exact", f"hessian: {hessian}"),
                     ("offset: [0, 0, -0.4]", f"offset: [0, 0, -{shin}]")):
        assert old in text, old
        text = text.replace(old, new)
    path = os.path.join(directory, f"{name}-{max_iter}.yaml")
    with open(path, "w") as fh:
        fh.write(text)
    return path


def _hybridc(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "hybridc.cli", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=300)


def _contents(directory) -> dict:
    """{relative path: sha256} of every file under `directory`."""
    out = {}
    for base, _, names in os.walk(directory):
        for name in names:
            path = os.path.join(base, name)
            with open(path, "rb") as fh:
                out[os.path.relpath(path, directory)] = hashlib.sha256(fh.read()).hexdigest()
    return out


def _good_build(root, name: str, hessian: str = "exact", run=None):
    """The specs' URDF into `root`, the spec `name`, and its gait built into `root/good` with the build directory
    `root/build`, by `run(*args)` (default: the command line); returns (the spec's path, the finished build)."""
    os.makedirs(root / "robots")
    shutil.copy(os.path.join(ROOT, "specs", "robots", "rabbit.urdf"), root / "robots" / "rabbit.urdf")
    spec = _spec(str(root), name, hessian=hessian)
    proc = (run or _hybridc)("build", spec, "--out", str(root / "good"), "--build-dir", str(root / "build"),
                             "--no-report")
    assert proc.returncode == 0, proc.stderr
    return spec, proc


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A directory with the specs' URDF, a build directory shared by every test here, and a good RABBIT gait in
    `good/`."""
    root = tmp_path_factory.mktemp("failures")
    _good_build(root, "rabbit_small")
    return root


def _one_error_line(proc) -> str:
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("hybridc: error: "), lines[0]
    return lines[0][len("hybridc: error: "):]


def test_a_failed_solve_reports_why_and_keeps_the_good_gait(work):
    out = work / "res"
    shutil.copytree(work / "good", out)
    before = _contents(out)
    spec = _spec(str(work), "rabbit_small", max_iter=3)  # same generated code: the library is cached
    proc = _hybridc("build", spec, "--out", str(out), "--build-dir", str(work / "build"), "--no-report")
    assert proc.returncode == 1
    assert re.search(r"\[  compile\] +[0-9.]+ s  unchanged, cached", proc.stdout), proc.stdout
    message = _one_error_line(proc)
    m = re.fullmatch(r"no gait: IPOPT returned Maximum_Iterations_Exceeded after 3 iterations; "
                     r"max constraint violation (\S+) \(tolerance 1e-06\); worst families: (.+); "
                     r"largest violations: (.+); last iterate saved in (\S+) "
                     r"\(not converged; earlier results untouched\)", message)
    assert m, message
    assert float(m.group(1)) > 1e-6
    assert re.search(r"\b(dynamics\.inverse_dynamics|collocation|dynamics\.output_dynamics|reset_plastic_impact\.impact"
                     r"|reset_plastic_impact\.position_reset|reset_no_impact|initial_conditions|force_guard"
                     r"|position_guard)\b \d", m.group(2))
    assert re.search(r"right_stance\[\d+\]", m.group(3)), m.group(3)  # the domain and node
    assert os.path.abspath(m.group(4)) == str(out) + ".failed"  # relative to the working directory

    assert _contents(out) == before  # the good gait is untouched
    failed = work / "res.failed"
    assert RESULT_FILES <= set(os.listdir(failed))
    assert "converged: false" in (failed / "gait.yaml").read_text()
    summary = json.loads((failed / "summary.json").read_text())
    assert summary["success"] is False and summary["status"] == "Maximum_Iterations_Exceeded"
    failure = summary["failure"]
    assert failure["status"] == "Maximum_Iterations_Exceeded" and failure["iterations"] == 3
    assert failure["max_constraint_violation"] == pytest.approx(float(m.group(1)), rel=0.01)
    assert failure["families"] and failure["worst"]
    assert failure["message"] in message


def test_a_missing_compiler_is_one_line(work, tmp_path):
    env = dict(os.environ, CC="no-such-cc")
    spec = _spec(str(work), "rabbit_no_cc", hessian="limited-memory")
    proc = _hybridc("build", spec, "--out", str(tmp_path / "res"), "--build-dir", str(tmp_path / "build"), env=env)
    assert proc.returncode == 1
    assert _one_error_line(proc) == ("C compiler 'no-such-cc' not found on PATH (named by the CC environment "
                                     "variable); install gcc or set CC to a C compiler")
    assert not (tmp_path / "res").exists() and not (tmp_path / "res.failed").exists()


def test_a_failing_compiler_names_itself_and_its_first_error(work, tmp_path):
    cc = tmp_path / "broken-cc"
    cc.write_text('#!/bin/sh\nexec gcc -include /nonexistent/config.h "$@"\n')
    cc.chmod(cc.stat().st_mode | stat.S_IEXEC)
    env = dict(os.environ, CC=str(cc))
    spec = _spec(str(work), "rabbit_broken_cc", hessian="limited-memory")
    proc = _hybridc("build", spec, "--out", str(tmp_path / "res"), "--build-dir", str(tmp_path / "build"), env=env)
    assert proc.returncode == 1
    message = _one_error_line(proc)
    assert re.fullmatch(rf"C compiler {re.escape(str(cc))} failed on \S+\.c: .*fatal error: /nonexistent/config.h: "
                        r"No such file or directory", message), message
    assert not (tmp_path / "res").exists()
    obj = tmp_path / "build" / "obj"
    assert not [n for n in os.listdir(obj)]  # no object, not even a temporary one


def _start(spec, out, build):
    # SIGINT as at a terminal, whatever the test runner inherited: a runner started in the background of a
    # non-interactive shell ignores SIGINT, and its children (the build, its compilers) would too
    return subprocess.Popen([sys.executable, "-m", "hybridc.cli", "build", spec, "--out", str(out), "--build-dir",
                             str(build), "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _compilers_running(pgid: int) -> bool:
    """Whether a C compiler (gcc's driver or its cc1) runs in the process group `pgid` (Linux /proc)."""
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                stat_line = fh.read()
        except OSError:
            continue
        name = stat_line[stat_line.index("(") + 1:stat_line.rindex(")")]
        fields = stat_line[stat_line.rindex(")") + 2:].split()
        if int(fields[2]) == pgid and name in ("cc1", "gcc", "cc", "as"):
            return True
    return False


def _interrupt_during_compile(proc, sig) -> tuple:
    """Wait for the generate stage's line (the compile stage then runs), send `sig` to the build's process
    group (the build and its compilers), and return what the build printed (stdout, stderr)."""
    seen = []
    for line in proc.stdout:
        seen.append(line)
        if re.match(r"\[ generate\]", line):
            break
    assert seen and seen[-1].startswith("[ generate]"), "".join(seen)
    # signal once a compiler of the build is running (a fixed delay lost the race on an idle machine, where the
    # whole compile stage took 1.3 s)
    deadline = time.monotonic() + 30.0
    while not _compilers_running(proc.pid):
        assert time.monotonic() < deadline and proc.poll() is None, "no compiler process was seen"
        time.sleep(0.005)
    os.killpg(proc.pid, sig)
    rest, err = proc.communicate(timeout=60)
    text = "".join(seen) + rest
    assert "[  compile]" not in text, f"the compile stage finished before the {sig.name}:\n{text}"
    return text, err


def test_an_interrupted_build_leaves_results_and_the_next_build_picks_up(work):
    out, build = work / "interrupted", work / "build"
    shutil.copytree(work / "good", out)
    before = _contents(out)
    spec = _spec(str(work), "rabbit_interrupted", shin="0.4001")  # code not compiled yet
    libraries = {n for n in os.listdir(build) if n.endswith(".so")}

    # SIGINT (Ctrl-C) while compiling: exit 130, one line, results untouched
    proc = _start(spec, out, build)
    _, err = _interrupt_during_compile(proc, signal.SIGINT)
    assert proc.returncode == 130, err
    assert err.splitlines() == ["hybridc: interrupted; earlier results are untouched"], err
    assert _contents(out) == before

    # SIGKILL while compiling: no chance to clean up
    proc = _start(spec, out, build)
    _interrupt_during_compile(proc, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    assert _contents(out) == before
    obj_dir = build / "obj"
    for name in os.listdir(obj_dir):  # under its final name an object is complete; the rest are temporaries
        if name.endswith(".o"):
            assert (obj_dir / name).read_bytes()[:4] == b"\x7fELF", name
        else:
            assert re.search(r"\.o\.tmp\d+-", name), name
    assert {n for n in os.listdir(build) if n.endswith(".so")} == libraries  # never linked
    # a half-written object as a killed compiler leaves it: under a temporary name, which no build reads
    (obj_dir / f"bundle00-0123456789abcdef0123.o.tmp{proc.pid}-0badc0de").write_bytes(b"\x7fELF\x02")

    # the next build compiles what is missing, reuses what is complete, and replaces the result
    proc = _hybridc("build", spec, "--out", str(out), "--build-dir", str(build), "--no-report")
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"\[  compile\] +[0-9.]+ s  libhybridc-\w+\.so \((\d+) of (\d+) translation units compiled",
                  proc.stdout)
    assert m, proc.stdout
    assert RESULT_FILES <= set(os.listdir(out))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True and summary["status"] == "Solve_Succeeded"
    assert summary["spec"] == spec
    assert not [n for n in os.listdir(obj_dir) if ".tmp" in n]  # the killed build's temporaries are gone
    assert not [n for n in os.listdir(work) if n.startswith(".interrupted")]


def test_two_builds_at_once_share_a_build_directory(work):
    build = work / "build"
    specs = [_spec(str(work), name, hessian="limited-memory", shin=shin)
             for name, shin in (("rabbit_left", "0.4002"), ("rabbit_right", "0.4003"))]
    procs = [_start(spec, work / f"parallel{k}", build) for k, spec in enumerate(specs)]
    outputs = [p.communicate(timeout=300) for p in procs]
    for k, (p, (stdout, stderr)) in enumerate(zip(procs, outputs)):
        assert p.returncode == 0, stderr
        # the units of code both specs have may be compiled by either build; their own code by each
        m = re.search(r"\[  compile\] +[0-9.]+ s  libhybridc-\w+\.so \((\d+) of (\d+) translation units", stdout)
        assert m and 0 < int(m[1]) <= int(m[2]), stdout
        summary = json.loads((work / f"parallel{k}" / "summary.json").read_text())
        assert summary["success"] is True and summary["spec"] == specs[k]
        assert RESULT_FILES <= set(os.listdir(work / f"parallel{k}"))


def _reaped() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def test_a_result_swap_cut_short_is_undone(tmp_path):
    """A build killed between the two renames of a result directory's swap leaves the old result under a
    temporary name and none under its own: the next write puts it back before going on."""
    from hybridc.fileio import new_directory_beside

    target = tmp_path / "res"
    old = tmp_path / f".res.old.tmp{_reaped()}-abc123"
    old.mkdir()
    (old / "gait.yaml").write_text("the previous gait\n")
    leftover = tmp_path / f".res.tmp{_reaped()}-def456"  # the new result, never swapped in
    leftover.mkdir()
    tmp = new_directory_beside(str(target))
    assert (target / "gait.yaml").read_text() == "the previous gait\n"
    assert sorted(os.listdir(tmp_path)) == sorted(["res", os.path.basename(tmp)])


def test_an_interrupt_during_the_solve_leaves_the_good_gait(work, monkeypatch, capsys):
    """Ctrl-C while IPOPT runs: exit 130, one line, the earlier result byte for byte, no `.failed` left behind
    (the solve is too short to hit with a real signal, so the interrupt is raised from inside it)."""
    import hybridc.api as api
    from hybridc.cli import main

    out = work / "interrupted_in_solve"
    shutil.copytree(work / "good", out)
    before = _contents(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(api, "solve", interrupted)
    spec = _spec(str(work), "rabbit_small")
    rc = main(["build", spec, "--out", str(out), "--build-dir", str(work / "build"), "--no-report"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 130
    assert len(err) == 1 and err[0].startswith("hybridc: interrupted")
    assert _contents(out) == before
    assert not os.path.exists(str(out) + ".failed")
    assert not [n for n in os.listdir(work) if n.startswith(".interrupted_in_solve")]  # no temporary result directory


def _stopped_build(work, monkeypatch, capsys, name: str, sig=None, *extra) -> tuple:
    """The good gait copied to `work/name`, then built again with `extra` arguments; with `sig`, the solve sends
    itself that signal at its third iteration (a real signal, delivered while IPOPT runs). Returns (exit code,
    the stderr lines, the result directory, its contents before)."""
    import hybridc.api as api
    from hybridc.cli import main

    out = work / name
    shutil.copytree(work / "good", out)
    before = _contents(out)
    real = api.solve

    def signalled(problem, library, solver, x0, warm, progress, interval, *rest):
        def at_iteration(iteration, *_):
            if iteration == 2:
                os.kill(os.getpid(), sig)
        return real(problem, library, solver, x0, warm, at_iteration, 0.0, *rest)

    if sig is not None:
        monkeypatch.setattr(api, "solve", signalled)
    spec = _spec(str(work), "rabbit_small")
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)  # as at a terminal (see _start)
    try:
        rc = main(["build", spec, "--out", str(out), "--build-dir", str(work / "build"), "--no-report", "--quiet",
                   *extra])
    finally:
        signal.signal(signal.SIGINT, inherited)
        monkeypatch.undo()  # a restart from the iterate solves for real
    return rc, capsys.readouterr().err.strip().splitlines(), out, before


def _restarts_from(work, failed, iterations: int, solve: bool = False) -> None:
    """`failed` holds IPOPT's last iterate after `iterations` iterations, and `initial_guess: {type: file}` on it
    starts the same problem from exactly that point (and, with `solve`, converges from it)."""
    import hybridc

    summary = json.loads((failed / "summary.json").read_text())
    assert summary["success"] is False and summary["iterations"] == iterations
    assert "converged: false" in (failed / "gait.yaml").read_text()
    stored = np.load(failed / "solution.npz")["x"]
    compiled = hybridc.compile(_spec(str(work), "rabbit_small"), build_dir=str(work / "build"),
                               overrides={"initial_guess": {"type": "file", "path": str(failed)}})
    p = compiled.problem
    assert np.array_equal(np.clip(compiled._start(compiled.system, p, None), p.x_lb, p.x_ub),
                          np.clip(stored, p.x_lb, p.x_ub))
    if solve:
        result = compiled.solve()
        assert result.success, result.failure()


def test_max_time_ends_the_solve_and_keeps_the_last_iterate(work, monkeypatch, capsys):
    # far less than one iteration: IPOPT stops at its first check of the clock, on any machine
    rc, err, out, before = _stopped_build(work, monkeypatch, capsys, "timed", None, "--max-time", "1e-9")
    assert rc == 1 and len(err) == 1, err
    m = re.fullmatch(r"hybridc: error: no gait: IPOPT returned Maximum_WallTime_Exceeded after ([01]) iterations; "
                     r".*; last iterate saved in (\S+) \(not converged; earlier results untouched\)", err[0])
    assert m, err[0]
    assert os.path.abspath(m.group(2)) == str(out) + ".failed"
    assert _contents(out) == before
    _restarts_from(work, work / "timed.failed", int(m.group(1)))


def test_sigterm_during_the_solve_keeps_the_last_iterate(work, monkeypatch, capsys):
    rc, err, out, before = _stopped_build(work, monkeypatch, capsys, "terminated", signal.SIGTERM)
    assert rc == 1 and len(err) == 1, err
    assert re.fullmatch(r"hybridc: error: no gait: stopped by SIGTERM after 3 iterations; max constraint "
                        r"violation .*; last iterate saved in \S+terminated\.failed \(not converged; earlier "
                        r"results untouched\)", err[0]), err[0]
    assert _contents(out) == before
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the solve's handler is gone
    _restarts_from(work, work / "terminated.failed", 3, solve=True)


def test_ctrl_c_during_the_solve_keeps_the_last_iterate_beside_the_good_gait(work, monkeypatch, capsys):
    rc, err, out, before = _stopped_build(work, monkeypatch, capsys, "ctrl_c", signal.SIGINT)
    assert rc == 130
    assert len(err) == 1 and re.fullmatch(r"hybridc: interrupted; earlier results are untouched; last iterate "
                                          r"saved in \S+ctrl_c\.failed", err[0]), err
    assert _contents(out) == before
    _restarts_from(work, work / "ctrl_c.failed", 3)
