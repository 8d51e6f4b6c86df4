"""One error type: its exit statuses, how the command line prints it, MUKADE_DEBUG, a closed
standard output, and errors that cross process boundaries."""

from __future__ import annotations

import os
import pickle
import subprocess

import pytest
from helpers import MUKADE

from mukade.errors import BAD_INPUT, FAILED, INTERRUPTED, MukadeError, cannot_write
from mukade.jobs.runner.cli import main


def test_an_error_keeps_its_lines_and_status_across_processes():
    exc = MukadeError(["one", "two"], BAD_INPUT)
    again = pickle.loads(pickle.dumps(exc))
    assert again.lines == ["one", "two"] and again.status == BAD_INPUT
    assert str(again) == "one\ntwo"
    assert {BAD_INPUT, FAILED, INTERRUPTED} == {2, 1, 130}


def test_a_write_error_names_the_file_once():
    exc = cannot_write("out/frames/frame_00001.png", OSError(28, "No space left on device"))
    assert str(exc).startswith("cannot write out/frames/frame_00001.png: No space left on "
                               "device; ")
    assert str(exc).count("cannot write") == 1 and "run the same command again" in str(exc)


def test_bad_input_and_run_time_failures_print_differently(tiny_job, tmp_path, capsys):
    assert main(["validate", str(tiny_job("job.fps=0"))]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    held = tmp_path / "out"
    held.mkdir()
    (held / ".mukade").write_text("a file where a folder belongs")
    assert main(["simulate", str(tiny_job()), "--out", str(held)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("mukade: ") and "Traceback" not in err


def test_mukade_debug_shows_the_traceback(tiny_job):
    job = tiny_job("job.fps=0")
    quiet = subprocess.run([MUKADE, "validate", str(job)], capture_output=True, text=True)
    loud = subprocess.run([MUKADE, "simulate", str(job), "--out", os.devnull + "-x"],
                          capture_output=True, text=True, env=dict(os.environ, MUKADE_DEBUG="1"))
    assert quiet.returncode == loud.returncode == 2
    assert "Traceback" not in quiet.stderr
    assert "Traceback" in loud.stderr and "job.fps: 0 is out of range" in loud.stderr


def test_a_closed_standard_output_ends_quietly():
    res = subprocess.run(f"'{MUKADE}' list | head -1", shell=True, capture_output=True,
                         text=True, executable="/bin/bash")
    assert res.stdout.startswith("paper/") and res.stderr == ""
    status = subprocess.run(f"set -o pipefail; '{MUKADE}' list | head -0", shell=True,
                            capture_output=True, text=True, executable="/bin/bash")
    assert status.stderr == "" and status.returncode == 141


@pytest.mark.parametrize("args, fragment", [
    (["run"], "usage"),
    (["list", "--nonsense"], "unrecognized arguments"),
])
def test_bad_arguments_are_bad_input(args, fragment):
    res = subprocess.run([MUKADE, *args], capture_output=True, text=True)
    assert res.returncode == 2 and fragment in res.stderr


def test_a_ctrl_c_during_a_lazy_import_waits_for_the_import(tmp_path, monkeypatch):
    """console.import_whole holds a SIGINT back until the module is imported, then raises
    it: a library cut half-way through its import (trimesh) would fail later instead."""
    import sys

    from mukade.jobs.engine.console import import_whole
    (tmp_path / "slow_library.py").write_text(
        "import os, signal\nos.kill(os.getpid(), signal.SIGINT)\nfinished = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(KeyboardInterrupt):
        import_whole("slow_library")
    assert sys.modules["slow_library"].finished                 # the import ran to its end
    del sys.modules["slow_library"]
