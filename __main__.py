"""``python -m mukade`` and the ``mukade`` program: the command line.

The command line is imported inside the same guard that runs it
(:func:`mukade.jobs.engine.console.run_command`), so a stop while it is still being imported
(a second or more on a slow machine: numpy, the job format, the engine) ends as any other
stop does, with one line and the shell's status, instead of a traceback."""

from __future__ import annotations

import sys

from mukade.jobs.engine.console import run_command


def _command_line() -> int:
    from mukade.jobs.runner.cli import main as command_line
    return command_line()


def main() -> int:
    return run_command(_command_line)


if __name__ == "__main__":
    sys.exit(main())
