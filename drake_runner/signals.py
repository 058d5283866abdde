"""Ctrl-C (SIGINT) and SIGTERM (what ``timeout`` and batch schedulers send) as exceptions, so that
every ``finally`` runs: no solver log in the temporary directory, no half-written results.

A signal that lands in Python code called back by a solver is caught by Drake's SNOPT wrapper and
re-raised as a ``RuntimeError`` (one during an extension module's import as an ``ImportError``):
leaving the block, such an error is turned back into the interruption.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


class Terminated(BaseException):
    """The process received SIGTERM."""


_received: list[type[BaseException]] = []


def _raise(signum, frame):
    kind = KeyboardInterrupt if signum == signal.SIGINT else Terminated
    _received.append(kind)
    raise kind


@contextmanager
def interruptible():
    """Within the block SIGINT raises ``KeyboardInterrupt`` and SIGTERM ``Terminated`` (main thread
    only); the previous handlers are restored after it."""
    if threading.current_thread() is not threading.main_thread():    # Python delivers signals there only
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    _received.clear()
    try:
        yield
    except Exception:            # e.g. SNOPT's RuntimeError or an ImportError that wraps the signal's
        if _received:
            raise _received[-1] from None
        raise
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
