"""Signal handlers for the length of a block: a solve that stops IPOPT at its next iteration, a sweep that
stops between solves."""
from __future__ import annotations

import contextlib
import signal
import threading


@contextlib.contextmanager
def handling(signals, handler):
    """`handler` for each of `signals` while the block runs, then the previous handlers again. Only the main
    thread can set handlers, and a signal the process ignores stays ignored (SIGINT in a background job)."""
    watched = [s for s in signals if signal.getsignal(s) is not signal.SIG_IGN] \
        if threading.current_thread() is threading.main_thread() else []
    previous = {s: signal.signal(s, handler) for s in watched}
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
