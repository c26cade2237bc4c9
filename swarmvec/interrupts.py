"""Ctrl-C and SIGTERM held off while code that cannot take an exception at any line runs.

Python raises KeyboardInterrupt (or the sweep's SIGTERM exception) at whatever line the
main thread is on. Inside OmegaConf or Hydra that can be half-way through building a
node: a `finally` that restores the node's flags then fails on the half-built content
('NoneType' object has no attribute '_invalidate_flags_cache'), that error replaces the
interrupt, and OmegaConf wraps it as a ConfigKeyError. The run then ended as "unexpected
ConfigKeyError" (exit 70) instead of 143, or, when the composition caught the error and
composed the point again, did not stop at all. Within `held()` a signal is only noted;
it is delivered, to the handler that was in place, when the block ends.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def held():
    """Run the block with SIGINT and SIGTERM noted, not raised; on leaving it, deliver the
    first one noted to the handler that was installed before (a Python handler is called,
    the default action is taken by raising the signal again, an ignored one stays ignored).
    Nests; a no-op outside the main thread (where Python never raises them)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    before = {s: signal.getsignal(s) for s in SIGNALS}
    for s in SIGNALS:
        signal.signal(s, lambda signum, frame: noted.append(signum))
    try:
        yield
    finally:
        for s, h in before.items():
            signal.signal(s, h)
        if noted:
            _deliver(noted[0], before[noted[0]])


def _deliver(signum: int, handler) -> None:
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        signal.raise_signal(signum)
    # SIG_IGN (or None: a handler not installed from Python): nothing to do
