"""Where a sweep's points run: Dask distributed (an embedded LocalCluster, or an existing cluster's scheduler),
or this process one point after another. Both answer `submit(fn, *args)` and `next()` -> (handle, value or
exception); distributed is imported only here, when a sweep runs on it."""
from __future__ import annotations

import logging
import os
import signal
import threading

from ..errors import BuildError


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class DaskRunner:
    """A Dask client: on the cluster at `scheduler`, else on a LocalCluster this sweep starts and stops, one
    worker process per core (or `workers`) with one thread each (a solve is single-threaded C)."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        from distributed import Client, LocalCluster, as_completed
        self.cluster = None
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise BuildError(f"--scheduler {scheduler}: no Dask scheduler answers there "
                                 f"({type(exc).__name__}: {exc})") from None
        else:
            # the workers ignore Ctrl-C, which a terminal sends to them too: the sweep stops them itself, and
            # they would print a traceback each (they inherit the disposition while they are spawned)
            main = threading.current_thread() is threading.main_thread()
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
            try:
                # the scheduler's HTTP server runs whatever the address: on a free port, not on a busy 8787
                self.cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                                            dashboard_address=":0", silence_logs=logging.ERROR)
            finally:
                if main:
                    signal.signal(signal.SIGINT, previous)
            self.client = Client(self.cluster)
        # Ctrl-C or SIGTERM in a wait on the client raises in its event loop's callback too, which tornado would
        # log as an error with a traceback above the sweep's one line; any other failure reaches the sweep as
        # the task's exception
        self._tornado = logging.getLogger("tornado.application")
        self._tornado_level = self._tornado.level
        self._tornado.setLevel(logging.CRITICAL)
        self.completed = as_completed()

    @property
    def slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def where(self) -> str:
        n = len(self.client.nthreads())
        kind = "a LocalCluster" if self.cluster is not None else f"the cluster at {self.client.scheduler.address}"
        return f"on {n} Dask worker{'s' if n != 1 else ''} of {kind}"

    def run_everywhere(self, fn, *args) -> None:
        self.client.run(fn, *args)  # a worker's exception is raised here, as it was raised there

    def submit(self, fn, *args):
        future = self.client.submit(fn, *args, pure=False)
        self.completed.add(future)
        return future

    def next(self):
        future = next(self.completed)
        try:
            return future, future.result()
        except Exception as exc:  # noqa: BLE001 - handed to the caller, which decides
            return future, exc

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self._tornado.setLevel(self._tornado_level)


class SerialRunner:
    """This process, one point after another: no cluster (the Python API's `workers=0`, and benchmarks)."""

    slots = 1

    def __init__(self):
        self.queue = []

    def where(self) -> str:
        return "in this process"

    def run_everywhere(self, fn, *args) -> None:
        fn(*args)

    def submit(self, fn, *args):
        handle = object()
        self.queue.append((handle, fn, args))
        return handle

    def next(self):
        handle, fn, args = self.queue.pop(0)
        try:
            return handle, fn(*args)
        except (KeyboardInterrupt, SystemExit):
            raise
        except Exception as exc:  # noqa: BLE001 - handed to the caller, as from a worker
            return handle, exc

    def close(self) -> None:
        self.queue.clear()
