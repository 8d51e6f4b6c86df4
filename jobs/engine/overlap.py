"""One background thread that finishes items behind the caller, in order, with a bounded
number in flight: a frame worker traces frame ``f + 1`` while frame ``f`` is composited,
encoded, written and verified.

The heavy parts on both sides leave Python's lock: drjit while it traces, numpy, zlib and
OpenImageIO while they encode, the disk while it syncs. Each item is finished by the same
functions on the same data as it would be in line, so its bytes are the same; the caller waits
whenever ``depth`` items are already behind, so memory holds at most ``depth + 1`` frames.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

from mukade.errors import bad_input

#: the environment variable that sets how many items are finished behind the caller
VARIABLE = "MUKADE_OVERLAP"
#: how many, where it is not set: a frame worker composites and writes two frames while it
#: traces the next (one is as fast here; two ride out a slow disk write)
OVERLAP = 2


def overlap_depth(default: int) -> int:
    """How many items a worker finishes behind the one it works on: ``MUKADE_OVERLAP`` if set
    (0 turns the overlap off), else ``default``."""
    text = os.environ.get(VARIABLE)
    if text is None:
        return default
    if not text.strip().isdigit() or int(text) > 64:
        raise bad_input(f"{VARIABLE}={text!r}: expected a whole number from 0 to 64")
    return int(text)


class Behind:
    """``submit(fn, *args)`` runs ``fn(*args)`` on the one background thread (in line if
    ``depth`` is 0) and returns the results finished by then, oldest first, holding at most
    ``depth`` unfinished; :meth:`drain` waits for the rest. An item's exception is raised
    by the call that collects it; leaving the ``with`` block for an exception cancels what
    has not started and waits for what has."""

    def __init__(self, depth: int, name: str = "mukade-behind"):
        self.depth = depth
        self._pool = ThreadPoolExecutor(1, thread_name_prefix=name) if depth > 0 else None
        self._pending: deque[Future] = deque()

    def submit(self, fn: Callable, *args) -> list:
        if self._pool is None:
            return [fn(*args)]
        self._pending.append(self._pool.submit(fn, *args))
        done = []
        while self._pending and (len(self._pending) > self.depth or self._pending[0].done()):
            done.append(self._pending.popleft().result())
        return done

    def drain(self) -> list:
        done = []
        while self._pending:
            done.append(self._pending.popleft().result())
        return done

    def __enter__(self) -> Behind:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=kind is not None)
