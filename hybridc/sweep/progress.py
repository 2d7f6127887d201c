"""A sweep's progress: a tqdm bar on a terminal (done, failed, running, the time left), one line per point
when the output is a pipe or a file, nothing with --quiet."""
from __future__ import annotations

import sys


class Progress:
    def __init__(self, total: int, kept: int, quiet: bool, out=None):
        self.out = out or sys.stdout
        self.quiet = quiet
        self.bar = None
        self.total = total
        self.finished = kept
        if not quiet and self.out.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=kept, unit="gait", file=self.out, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}]{postfix}")

    def state(self, solved: int, failed: int, running: int) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(f"done {solved}, failed {failed}, running {running}", refresh=True)

    def line(self, text: str, finished: bool = True) -> None:
        """A point finished (or an attempt failed and is retried: `finished` False)."""
        if finished:
            self.finished += 1
        if self.bar is not None:
            if finished:
                self.bar.update(1)
        elif not self.quiet:
            count = f"{self.finished}/{self.total}" if finished else "retry"
            print(f"[{'sweep':>9}] {count:>7}  {text}", file=self.out, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
