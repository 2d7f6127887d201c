"""Atomic writes: a file or a whole directory appears complete or not at all. And `captured_output`, which keeps
what C and C++ libraries print on the process's stdout/stderr out of the user's terminal."""
from __future__ import annotations

import os
import re
import shutil
import stat
import sys
import tempfile


_SPECIAL_FILES = ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                  (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))


def file_problem(path: str) -> str | None:
    """Why `path` cannot be read as an input file, as the end of a sentence about it ('not found', 'is a
    directory, not a file', ...), or None. Checked before opening: reading a device such as /dev/zero never
    ends, and opening a FIFO waits for a writer."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return "not found"
    except OSError as exc:
        return f"cannot be read: {exc.strerror or exc}"
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    for test, kind in _SPECIAL_FILES:
        if test(mode):
            return f"is {kind}, not a regular file"
    if not os.access(path, os.R_OK):
        return "cannot be read: permission denied"
    return None


def replace_problem(target: str) -> str | None:
    """Why the directory `target` cannot be replaced by a new one (`new_directory_beside`, `swap_into_place`),
    or None: a new directory is made beside it and the old one's files are removed, so both `target` and the
    directory that holds it must be writable (checked with access(2): as root, permissions do not stop it)."""
    if os.path.lexists(target):
        if os.path.islink(target):
            return f"'{target}' is a symbolic link, which the new directory would replace; give the directory it " \
                   "points to"
        if not os.path.isdir(target):
            return f"'{target}' is not a directory"
        if not os.access(target, os.W_OK | os.X_OK):
            return f"'{target}' is read-only"
    parent = os.path.dirname(os.path.abspath(target))
    while not os.path.exists(parent):  # made by `new_directory_beside`
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        return f"'{parent}' is not a directory"
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"the directory that holds it, '{parent}', is read-only"
    return None


def temporary_prefix() -> str:
    """Temporary names carry the writer's pid, so that leftovers of a killed process can be told apart from the
    files a running build is writing (see `sweep_stale`)."""
    return f".tmp{os.getpid()}-"


_STALE = re.compile(r"\.tmp([0-9]+)-")


def _left_by_dead_process(name: str) -> bool:
    m = _STALE.search(name)
    if not m or int(m.group(1)) == os.getpid():
        return False
    try:
        os.kill(int(m.group(1)), 0)
        return False  # still running
    except ProcessLookupError:
        return True
    except OSError:
        return False  # running, as another user


def _recover_swap(target: str) -> None:
    """A process killed between the two renames of `swap_into_place` leaves the previous content of `target`
    under its '.old' name and no `target`: put it back; once `target` exists again, old copies are removed."""
    parent, base = os.path.split(target)
    olds = sorted((n for n in os.listdir(parent) if n.startswith(f".{base}.old.tmp") and _left_by_dead_process(n)),
                  key=lambda n: os.path.getmtime(os.path.join(parent, n)))
    if olds and not os.path.exists(target):
        os.rename(os.path.join(parent, olds.pop()), target)
    for name in olds:
        shutil.rmtree(os.path.join(parent, name), ignore_errors=True)


def sweep_stale(directory: str, prefix: str = "") -> None:
    """Remove the temporary files and directories in `directory` (whose names start with `prefix`) left by
    processes that no longer run: a build killed by SIGKILL cannot clean up after itself. Nothing ever reads a
    temporary name, so this is only tidying."""
    try:
        names = os.listdir(directory)
    except OSError:
        return
    for name in names:
        if not name.startswith(prefix) or not _left_by_dead_process(name) or ".old.tmp" in name:  # an old result is recovered, not removed
            continue
        path = os.path.join(directory, name)
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path, ignore_errors=True)
        else:
            try:
                os.unlink(path)
            except OSError:
                pass


def atomic_write(path: str, data, mode: str = "w") -> None:
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", prefix=temporary_prefix())
    try:
        with os.fdopen(fd, mode) as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def new_directory_beside(target: str) -> str:
    """A fresh temporary directory next to `target`, to be filled and then swapped in."""
    parent = os.path.dirname(os.path.abspath(target))
    os.makedirs(parent, exist_ok=True)
    _recover_swap(os.path.abspath(target))
    sweep_stale(parent, f".{os.path.basename(target)}")
    tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(target)}{temporary_prefix()}", dir=parent)
    os.chmod(tmp, 0o755)
    return tmp


def swap_into_place(tmp: str, target: str) -> None:
    """Replace `target` by the directory `tmp`; the old content is removed only after the swap."""
    target = os.path.abspath(target)
    old = None
    if os.path.exists(target):
        old = tempfile.mkdtemp(prefix=f".{os.path.basename(target)}.old{temporary_prefix()}",
                               dir=os.path.dirname(target))
        os.rmdir(old)
        os.rename(target, old)
    try:
        os.rename(tmp, target)
    except BaseException:
        if old:
            os.rename(old, target)  # the previous content under its own name again, not hidden until the next write
        raise
    if old:
        shutil.rmtree(old, ignore_errors=True)


def write_tree(target: str, files: dict) -> None:
    """Write {relative path: text} as the complete content of directory `target`, atomically."""
    tmp = new_directory_beside(target)
    try:
        for rel, text in sorted(files.items()):
            path = os.path.join(tmp, rel)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w") as fh:
                fh.write(text)
        swap_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


class captured_output:
    """Collects what is written to the file descriptors `fds` (1 stdout, 2 stderr) inside the block, C code
    included, into `.text` instead of showing it."""

    def __init__(self, *fds: int):
        self.fds = fds or (1, 2)
        self.text = ""

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self._file = tempfile.TemporaryFile(mode="w+b")
        self._saved = {fd: os.dup(fd) for fd in self.fds}
        for fd in self.fds:
            os.dup2(self._file.fileno(), fd)
        return self

    def __exit__(self, *exc):
        for fd, saved in self._saved.items():
            os.dup2(saved, fd)
            os.close(saved)
        self._file.seek(0)
        self.text = self._file.read().decode("utf-8", "replace")
        self._file.close()
        return False
