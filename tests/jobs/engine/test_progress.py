"""The progress line: the start-up is reported as such, the ETA comes from the steady rate."""

import io

import pytest

from mukade.jobs.engine import progress as progress_module
from mukade.jobs.engine.progress import Progress


@pytest.fixture
def clock(monkeypatch):
    now = [100.0]
    monkeypatch.setattr(progress_module.time, "perf_counter", lambda: now[0])
    return now


def lines(stream):
    return stream.getvalue().strip().splitlines()


def test_a_slow_start_does_not_inflate_the_eta(clock):
    out = io.StringIO()
    bar = Progress(301, "rendering", stream=out)
    clock[0] += 8.0                           # workers start, kernels load: the first frame
    bar.update()
    assert lines(out)[-1].endswith("first after 8.0 s  ETA --:--")
    for _ in range(30):                       # then 0.2 s a frame
        clock[0] += 0.2
        bar.update()
    last = lines(out)[-1]
    assert "0.20 s/frame" in last
    assert last.endswith("ETA 0:54")          # 270 frames to go at 0.2 s, not 41 minutes


def test_a_single_item_ends_with_its_time(clock):
    out = io.StringIO()
    bar = Progress(1, "rendering", stream=out)
    clock[0] += 3.0
    bar.update()
    assert lines(out)[-1].endswith("3.00 s/frame  ETA 0:00")
    assert bar.finish() == pytest.approx(3.0)


def test_a_terminal_line_is_redrawn_in_place(clock):
    class Tty(io.StringIO):
        def isatty(self):
            return True
    out = Tty()
    bar = Progress(4, "rendering", stream=out)
    for _ in range(4):
        clock[0] += 0.5
        bar.update()
    text = out.getvalue()
    assert text.count("\r") == 4 and "\n" not in text
    assert text.endswith("4/4 [" + "#" * 28 + "] 100% 0.50 s/frame  ETA 0:00\x1b[K")
