"""``python -m mukade`` and the ``mukade`` program: the command line.

A stop while the command line is still being imported (a second or more on a slow machine:
numpy, the job format, the engine) ends as any other stop does, with one line and the
shell's status, instead of a traceback."""

from __future__ import annotations

import signal
import sys

from mukade.errors import INTERRUPTED, TERMINATED, Terminated


def _terminate(signum, frame):
    raise Terminated()


def main() -> int:
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        from mukade.jobs.runner.cli import main as command_line
    except Terminated:
        print("mukade: stopped by SIGTERM", file=sys.stderr)
        return TERMINATED
    except KeyboardInterrupt:
        print("mukade: interrupted", file=sys.stderr)
        return INTERRUPTED
    finally:
        signal.signal(signal.SIGTERM, previous)
    return command_line()


if __name__ == "__main__":
    sys.exit(main())
