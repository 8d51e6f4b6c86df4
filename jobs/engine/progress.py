"""A progress bar with rate and ETA for the terminal (plain lines when not a terminal)."""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    m, s = divmod(seconds, 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Counts finished items. The time to the first one (workers starting, kernels compiled)
    is shown as such; the rate and the ETA come from the items after it, so that the start-up
    is not spread over the rest of the run (a first frame after 8 s once read as 41 minutes
    to go)."""

    def __init__(self, total: int, label: str, stream=None, width: int = 28):
        self.total = max(total, 1)
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.done = 0
        self.start = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last_line = -1
        #: (time, count) at the first update: where the steady rate is measured from
        self._first: tuple[float, int] | None = None

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.perf_counter()
        elapsed = now - self.start
        if self._first is None:
            self._first = (now, self.done)
        since, counted = now - self._first[0], self.done - self._first[1]
        frac = self.done / self.total
        if counted > 0 and since > 0:
            per = since / counted
            rate = f"{per:.2f} s/frame  ETA {_clock((self.total - self.done) * per)}"
        elif self.done >= self.total:
            rate = f"{elapsed / self.done:.2f} s/frame  ETA {_clock(0)}"
        else:
            rate = f"first after {elapsed:.1f} s  ETA --:--"
        text = (f"{self.label} {self.done}/{self.total} "
                f"[{'#' * int(frac * self.width):<{self.width}}] {frac * 100:3.0f}% {rate}")
        if self.tty:
            self.stream.write("\r" + text + "\x1b[K")      # clear what a longer line left
            self.stream.flush()
        else:
            step = int(frac * 10)
            if step != self._last_line or self.done == self.total:
                self._last_line = step
                self.stream.write(text + "\n")
                self.stream.flush()

    def finish(self) -> float:
        elapsed = time.perf_counter() - self.start
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
        return elapsed
