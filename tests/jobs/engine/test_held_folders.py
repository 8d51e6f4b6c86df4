"""Everything under the run's folder is held, not trusted: a folder replaced mid-run (by a
link out of the run, or by another folder) stops the run before anything is written through
it, and files that vanish mid-run give no manifest that lists them."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import pytest
from helpers import MUKADE

from mukade.jobs.runner.cli import main

pytestmark = pytest.mark.slow
LONG = ("job.duration=8.0", "stills.times=[4.0]", "stills.contact_sheet=0")


def run_until(job, out: Path, frames: int) -> subprocess.Popen:
    """A run in a process of its own, once it has recorded ``frames`` frames."""
    proc = subprocess.Popen([MUKADE, "run", str(job), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ledger = out / ".mukade" / "frames.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if ledger.exists() and len(ledger.read_text().splitlines()) >= frames:
            return proc
        time.sleep(0.02)
    pytest.fail(f"the run did not get to {frames} frames: {proc.communicate()[1]}")


@pytest.mark.parametrize("how", ["link out", "another folder"])
def test_a_frames_folder_replaced_mid_run_stops_it_and_nothing_is_written_through(
        how, tiny_job, tmp_path, llvm_variant):
    out, outside = tmp_path / "run", tmp_path / "outside"
    outside.mkdir()
    proc = run_until(tiny_job(*LONG), out, 3)
    moved = tmp_path / "moved"
    os.rename(out / "frames", moved)
    if how == "link out":
        (out / "frames").symlink_to(outside, target_is_directory=True)
    else:
        (out / "frames").mkdir()
    before = len(list(moved.iterdir()))
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 1, err
    assert "was replaced during the run" in err and "Traceback" not in err
    assert list(outside.iterdir()) == []                      # nothing written outside
    if how == "another folder":
        assert list((out / "frames").iterdir()) == []
    assert len(list(moved.iterdir())) <= before + 2           # at most the frames in flight
    assert not (out / "manifest.json").exists()


def test_frames_removed_mid_run_give_no_manifest_and_the_next_run_makes_them_again(
        tiny_job, tmp_path, llvm_variant):
    out = tmp_path / "run"
    job = tiny_job(*LONG)
    proc = run_until(job, out, 5)
    for path in (out / "frames").iterdir():
        path.unlink()
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 1, err
    assert "vanished or changed during it" in err and "Traceback" not in err
    assert not (out / "manifest.json").exists()
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    frames = sorted(p.name for p in (out / "frames").iterdir())
    assert len(frames) == 80


def test_a_run_without_kept_frames_removes_its_cache_and_finishes(tiny_job, tmp_path,
                                                                  llvm_variant):
    """render.frames = false: the frames for the video and the contact sheet live in a cache
    of the state folder, which the run removes itself; it is not a folder that vanished."""
    out = tmp_path / "run"
    job = tiny_job("render.frames=false", "stills.contact_sheet=4")
    for _ in range(2):
        assert main(["run", str(job), "--out", str(out), "-q"]) == 0
        assert (out / "manifest.json").is_file() and (out / "contact_sheet.png").is_file()
        assert not (out / ".mukade" / "frames").exists() and not (out / "frames").exists()
