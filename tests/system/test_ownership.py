"""Ownership: a run removes or writes over only what its folder's own records prove mukade
wrote (and, to remove it, that it is unchanged), never by its name and never a whole tree.
Everything else is left; a file of anyone else's where the run writes stops it first."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mukade.jobs.runner.cli import main

SHORT = ("job.duration=0.5", "stills.times=[0.5]", "stills.contact_sheet=0")


def tree(folder: Path) -> dict[str, bytes]:
    """{path: bytes} of every file under ``folder``, its state folder left out."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and ".mukade" not in p.relative_to(folder).parts}


def listed(out: Path) -> set[str]:
    manifest = json.loads((out / "manifest.json").read_text())
    names = set()
    for entry in manifest["outputs"]:
        names.update(e["path"] for e in entry.get("contents", [entry]))
    return names


def plant(folder: Path, files: dict[str, bytes]) -> None:
    for name, data in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(data)


def test_files_of_the_users_where_a_run_writes_stop_it_before_anything_is_written(
        tiny_job, tmp_path, capsys, llvm_variant):
    """--allow-nonempty-out on a folder of the user's: their video, figure and a frame are
    where the run writes; it refuses, names them, and writes nothing."""
    out = tmp_path / "mine"
    theirs = {"video.mp4": b"my holiday", "figure.png": b"my figure", "sweep.csv": b"a,b\n",
              "plots/summary.png": b"my summary", "frames/frame_00001.png": b"my frame",
              "manifest.json": b'{"mine": true}'}
    plant(out, theirs)
    assert main(["run", str(tiny_job(*SHORT)), "--out", str(out), "--allow-nonempty-out",
                 "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "video.mp4" in err and "no record of the folder says mukade wrote them" in err
    assert tree(out) == theirs                         # nothing written, nothing removed
    # the same with a manifest.json of the user's only, for `simulate`
    other = tmp_path / "other"
    plant(other, {"manifest.json": b"my notes"})
    assert main(["simulate", str(tiny_job(*SHORT)), "--out", str(other),
                 "--allow-nonempty-out", "-q"]) == 2
    assert "manifest.json" in capsys.readouterr().err
    assert tree(other) == {"manifest.json": b"my notes"}


def test_files_of_the_users_elsewhere_in_the_folder_are_left_as_they_are(
        tiny_job, tmp_path, capsys, llvm_variant):
    out = tmp_path / "mine"
    theirs = {"sweep.csv": b"a,b\n", "plots/summary.png": b"my summary",
              "frames/my_frame.png": b"mine", "best/notes.txt": b"notes",
              "stills/frame_00099.png": b"named like mukade's, but mine", "notes.md": b"#"}
    plant(out, theirs)
    job = tiny_job(*SHORT, "plots.enabled=true")
    assert main(["run", str(job), "--out", str(out), "--allow-nonempty-out", "-q"]) == 0
    now = tree(out)
    assert {k: now[k] for k in theirs} == theirs
    assert not set(theirs) & listed(out)               # the manifest lists the run's own
    # a second run that makes fewer files removes its own old ones, and none of theirs
    assert main(["run", str(job), "--out", str(out), "-q", "--set", "plots.enabled=false",
                 "--set", "video.enabled=false"]) == 0
    now = tree(out)
    assert {k: now[k] for k in theirs} == theirs
    assert not (out / "video.mp4").exists() and not (out / "plots" / "distance.png").exists()
    assert set(now) == set(theirs) | listed(out) | {"manifest.json"}


def test_a_sweeps_best_folder_keeps_what_the_user_put_in_it(tmp_path, data_dir, capsys,
                                                            llvm_variant):
    out = tmp_path / "sweep"
    job = data_dir / "jobs" / "sweep.toml"
    small = ["--set", "sweep.best=2", "--set", "job.duration=0.5", "--set",
             "stills.times=[0.5]", "--set", "render.width=96", "--set", "render.height=54",
             "--set", "render.spp=1", "--set", "stills.contact_sheet=0"]
    assert main(["run", str(job), "--out", str(out), "-q", *small]) == 0
    assert (out / "best" / "video.mp4").is_file()
    assert 'href="best/index.html"' in (out / "index.html").read_text()     # its page links
    assert 'src="video.mp4"' in (out / "best" / "index.html").read_text()   # the best's page
    plant(out, {"best/notes.txt": b"which mix?", "best/nested/deep.txt": b"deep"})
    capsys.readouterr()
    assert main(["simulate", str(job), "--out", str(out), "-q", *small]) == 0
    err = capsys.readouterr().err
    assert (out / "best" / "notes.txt").read_bytes() == b"which mix?"
    assert (out / "best" / "nested" / "deep.txt").read_bytes() == b"deep"
    assert not (out / "best" / "video.mp4").exists()           # the old run's, removed
    assert not (out / "best" / "frames").exists()
    assert "best/index.html" not in (out / "index.html").read_text()       # none to link
    assert "warning: left" in err and "best" in err and "notes.txt" in err


def test_a_changed_file_of_an_earlier_run_is_left_with_a_warning(tiny_job, tmp_path, capsys,
                                                                  llvm_variant):
    """A frame past the new run's end that the user changed is not provably mukade's any
    more: it stays; the unchanged ones go."""
    out = tmp_path / "run"
    assert main(["run", str(tiny_job(*SHORT, "job.duration=1.0")), "--out", str(out),
                 "-q"]) == 0
    (out / "frames" / "frame_00008.png").write_bytes(b"retouched by hand")
    capsys.readouterr()
    assert main(["run", str(tiny_job(*SHORT)), "--out", str(out), "-q"]) == 0
    err = capsys.readouterr().err
    assert (out / "frames" / "frame_00008.png").read_bytes() == b"retouched by hand"
    assert not (out / "frames" / "frame_00009.png").exists()
    assert not (out / "frames" / "frame_00005.png").exists()
    assert "frames/frame_00008.png" in err and "not as it is now" in err


def test_a_run_killed_between_recording_a_frame_and_naming_it_leaves_it_provably_ours(
        tiny_job, tmp_path, capsys, llvm_variant):
    """A worker records a frame before it renames the frame into place; killed between the
    two, its record (in the worker's own file, read after the folder's) names a version
    that never reached the disk. The version that is there, an earlier run's, is still
    provably mukade's: the next, shorter run removes it without a warning."""
    out = tmp_path / "run"
    assert main(["run", str(tiny_job(*SHORT, "job.duration=1.0")), "--out", str(out),
                 "-q"]) == 0
    # what the killed worker left: a record of a frame 8 whose bytes never got the name
    worker = out / ".mukade" / "files-host-4242.jsonl"
    worker.write_text(json.dumps({"path": "frames/frame_00008.png", "bytes": 1234,
                                  "sha256": "ab" * 32}) + "\n")
    capsys.readouterr()
    assert main(["run", str(tiny_job(*SHORT)), "--out", str(out), "-q"]) == 0
    assert "warning" not in capsys.readouterr().err
    assert sorted(p.name for p in (out / "frames").iterdir()) == \
        [f"frame_{i:05d}.png" for i in range(5)]
    assert not worker.exists()
    # the compacted record holds one version of each file the run made
    paths = [json.loads(line)["path"] for line in
             (out / ".mukade" / "files.jsonl").read_text().splitlines()]
    assert len(paths) == len(set(paths)) and "frames/frame_00008.png" not in paths


def test_a_users_file_where_a_later_run_writes_is_never_written_over(tiny_job, tmp_path,
                                                                     capsys):
    """In a run's own folder too: the user's meshes/frame_00002.glb (no run wrote it) stops
    a run that would export meshes there, and the plots' folder keeps the user's plot."""
    out = tmp_path / "run"
    job = tiny_job(*SHORT, "plots.enabled=true")
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    plant(out, {"meshes/frame_00002.glb": b"my mesh", "plots/my_comparison.png": b"mine"})
    assert main(["simulate", str(job), "--out", str(out), "-q", "--export-meshes", "glb"]) == 2
    err = capsys.readouterr().err
    assert "meshes/frame_00002.glb" in err and len(err.strip().splitlines()) == 1
    assert (out / "meshes" / "frame_00002.glb").read_bytes() == b"my mesh"
    assert not (out / "meshes" / "frame_00001.glb").exists()
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    assert (out / "plots" / "my_comparison.png").read_bytes() == b"mine"
    assert (out / "meshes" / "frame_00002.glb").read_bytes() == b"my mesh"


@pytest.mark.parametrize("damage", ["cut", "garbage", "bad size"])
def test_a_damaged_record_is_read_around(tiny_job, tmp_path, damage):
    """A record cut short by a crash, or lines that are not records, are skipped; the next
    record starts on a fresh line."""
    out = tmp_path / "run"
    job = tiny_job(*SHORT)
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    record = out / ".mukade" / "files.jsonl"
    text = record.read_text()
    tail = {"cut": '{"path": "metrics.js', "garbage": "\x00\xff not json",
            "bad size": '{"path": "x", "bytes": "12x", "sha256": "00"}'}[damage]
    record.write_text(text + tail)
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    for line in record.read_text().splitlines():
        json.loads(line)


@pytest.mark.parametrize("state", ["lock", "frames.jsonl", "files.jsonl"])
def test_a_hard_linked_state_file_is_never_written_through(tiny_job, tmp_path, capsys, state,
                                                           llvm_variant):
    """A state file with a second name outside the run (a hard link) would carry the run's
    writes out of its folder: the run refuses it, and the outside file keeps its bytes."""
    out = tmp_path / "run"
    job = tiny_job(*SHORT)
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    outside = tmp_path / "outside.txt"
    outside.write_bytes(b"the user's")
    target = out / ".mukade" / state
    target.unlink(missing_ok=True)
    target.hardlink_to(outside)
    capsys.readouterr()
    # other pixels: every frame is rendered again, and recorded
    assert main(["run", str(job), "--out", str(out), "-q", "--set", "render.spp=4"]) == 1
    err = capsys.readouterr().err.strip()
    assert f"{state} has 2 names (a hard link to a file elsewhere)" in err, err
    assert len(err.splitlines()) == 1
    assert outside.read_bytes() == b"the user's"


def test_a_copy_of_a_runs_files_without_its_state_folder_proves_nothing(tiny_job, tmp_path,
                                                                       capsys):
    """The user's archive of a run (its files, not its .mukade/): its manifest is not taken as
    mukade's record there, so a run with --allow-nonempty-out writes over none of it."""
    run, archive = tmp_path / "run", tmp_path / "archive"
    job = tiny_job(*SHORT)
    assert main(["simulate", str(job), "--out", str(run), "-q"]) == 0
    archive.mkdir()
    for path in run.iterdir():
        if path.is_file():
            (archive / path.name).write_bytes(path.read_bytes())
    before = tree(archive)
    assert main(["simulate", str(job), "--out", str(archive), "--allow-nonempty-out",
                 "-q"]) == 2
    assert "manifest.json" in capsys.readouterr().err
    assert tree(archive) == before
