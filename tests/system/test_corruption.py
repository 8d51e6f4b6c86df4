"""A full disk, a stray symlink, a vanished folder or an odd input never corrupts a run: each
case as a user's batch system, a crowded disk or a careless script meets it, through the
command line."""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import MUKADE, TESTS, mukade

from mukade.jobs.runner.cli import main

#: the tiny job at 320x180 for 3 s (30 frames): about 8 KB a frame
SMALL_DISK_JOB = ("render.width=320", "render.height=180", "job.duration=3",
                  "stills.times=[1.5, 3.0]")



def listed(out: Path) -> dict[str, str]:
    """{path: sha256} of every file the manifest lists (groups expanded)."""
    manifest = json.loads((out / "manifest.json").read_text())
    files = {}
    for entry in manifest["outputs"]:
        for e in entry.get("contents", [entry]):
            files[e["path"]] = e["sha256"]
    return files


def on_disk(out: Path) -> dict[str, str]:
    """{path: sha256} of every file in a run folder but its state folder and the manifest."""
    files = {}
    for path in out.rglob("*"):
        rel = path.relative_to(out).as_posix()
        if path.is_file() and not rel.startswith(".mukade") and rel != "manifest.json":
            files[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return files


@pytest.fixture
def small_disk(tmpfs):
    """A 250 KB tmpfs (as root; skipped where mounting is not allowed), and a way to grow
    it."""
    where = tmpfs("disk", "250k")

    def grow():
        subprocess.run(["mount", "-o", "remount,size=50m", str(where)], check=True)
    yield where, grow


def test_a_full_disk_leaves_only_whole_files_and_a_resume_finishes_the_same(
        small_disk, tiny_job, tmp_path, llvm_variant):
    """Determinism on this machine: the resumed frames are the bytes of an uninterrupted run."""
    disk, grow = small_disk
    job = tiny_job(*SMALL_DISK_JOB)
    reference = tmp_path / "reference"
    assert mukade("run", job, "--out", reference, "-q").returncode == 0
    out = disk / "run"
    full = mukade("run", job, "--out", out)
    assert full.returncode == 1, full.stderr
    last = full.stderr.strip().splitlines()[-1]
    assert last.startswith(f"mukade: cannot write {out}/") or "failed twice: cannot write" in last
    assert "No space left on device" in last or "is the disk full?" in last
    assert "run the same command again to resume" in last and "Traceback" not in full.stderr
    # every file under its final name is whole: equal to the reference run's
    frames = sorted((out / "frames").glob("frame_*.png")) if (out / "frames").is_dir() else []
    for path in frames:
        assert path.read_bytes() == (reference / "frames" / path.name).read_bytes(), path
    assert not (out / "manifest.json").exists()
    # the ledger records only frames that are there, whole, with their real hashes
    ledger = out / ".mukade" / "frames.jsonl"
    for line in ledger.read_text().splitlines() if ledger.exists() else []:
        for name, (size, digest) in json.loads(line)["files"].items():
            data = (out / name).read_bytes()
            assert len(data) == size and hashlib.sha256(data).hexdigest() == digest
    assert not list((out / ".mukade" / "tmp").iterdir())
    grow()                                               # space again: resume
    again = mukade("run", job, "--out", out)
    assert again.returncode == 0, again.stderr
    assert on_disk(out) == on_disk(reference) == listed(out)
    assert listed(out) == listed(reference)


def test_only_mukades_own_temporaries_are_ever_removed(tiny_job, tmp_path, llvm_variant):
    out = tmp_path / "out"
    job = tiny_job("job.duration=0.5", "stills.times=[]")
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    planted = [out / ".cert-bundle.tmp-42", out / "frames" / ".frame_00001.png.tmp-7",
               out / "child" / ".mukade" / "tmp" / "video.mp4.99-0.mukade-tmp.mp4",
               out / "notes.txt"]
    for path in planted:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("not mukade's")
    own = out / ".mukade" / "tmp" / "frame_00003.png.1234-5.mukade-tmp.png"
    own.write_text("left by a killed run")
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    assert all(p.read_text() == "not mukade's" for p in planted)
    assert not own.exists()
    # a system folder, and a folder of other files, are refused before anything is touched
    etc = mukade("simulate", job, "--out", "/etc")
    assert etc.returncode == 2 and "/etc is a system folder" in etc.stderr
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "thesis.pdf").write_text("mine")
    res = mukade("simulate", job, "--out", foreign)
    assert res.returncode == 2 and "holds other files (thesis.pdf)" in res.stderr
    assert sorted(p.name for p in foreign.iterdir()) == ["thesis.pdf"]
    assert mukade("simulate", job, "--out", foreign, "--allow-nonempty-out").returncode == 0
    assert (foreign / "thesis.pdf").read_text() == "mine"
    res = mukade("simulate", job, "--out", foreign / "thesis.pdf")
    assert res.returncode == 2 and "is a file, not a folder" in res.stderr


@pytest.mark.parametrize("state", ["lock", "frames.jsonl"])
def test_a_symlinked_state_file_is_an_error_not_a_write_target(state, tiny_job, tmp_path,
                                                              llvm_variant):
    out = tmp_path / "out"
    job = tiny_job("job.duration=0.5", "stills.times=[]")
    assert main(["run", str(job), "--out", str(out), "-q", "--set", "render.spp=4"]) == 0
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    link = out / ".mukade" / state
    link.unlink()
    link.symlink_to(victim)
    res = mukade("run", job, "--out", out)
    assert res.returncode == 1
    assert f"{link} is a symbolic link; expected a plain file" in res.stderr
    assert victim.read_text() == "precious\n"


def test_a_vanished_folder_stops_the_run_clearly(tiny_job, tmp_path, llvm_variant):
    out = tmp_path / "out"
    job = tiny_job("job.duration=30", "stills.times=[]", "render.spp=4")
    run = subprocess.Popen([MUKADE, "run", str(job), "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "frames").glob("*.png"))) < 5 \
            if (out / "frames").is_dir() else time.time() < deadline:
        time.sleep(0.05)
    # moved away in one step, then removed: an `rm -r` of a folder that is still being
    # written to can itself fail with "directory not empty"
    gone = tmp_path / "gone"
    out.rename(gone)
    _, err = run.communicate(timeout=120)
    shutil.rmtree(gone)
    assert run.returncode == 1, err
    assert f"the run's folder {out} vanished during the run" in err.strip().splitlines()[-1]
    assert "Traceback" not in err
    assert not (out / ".mukade" / "frames.jsonl").exists()
    again = mukade("run", job, "--out", out, "--set", "job.duration=1")
    assert again.returncode == 0, again.stderr


#: a worker process as it starts, told which process started it (argv[1]: ``parent``, the
#: real one, or ``other``, as if its parent had died while it was still importing)
WORKER_START = """
import os, sys
from mukade.jobs.engine.executors import die_with_parent
die_with_parent(os.getppid() if sys.argv[1] == "parent" else os.getpid())
print("started")
"""


@pytest.mark.parametrize("told, status, says", [("parent", 0, "started"), ("other", 1, "")])
def test_a_worker_whose_run_died_while_it_started_ends_at_once(told, status, says):
    """A run killed (SIGKILL: no chance to stop its workers) while a worker process is still
    importing leaves that worker's parent gone before the worker can ask the system to end
    it with its parent: the worker knows its parent's pid from the run and ends as it
    starts, rather than render its frames, an orphan, into a folder another run may hold by
    then (test_a_folder_never_holds_two_runs met that one in four times before)."""
    run = subprocess.run([sys.executable, "-c", WORKER_START, told], capture_output=True,
                         text=True, timeout=60)
    assert (run.returncode, run.stdout.strip(), run.stderr) == (status, says, ""), run.stderr


#: run_local over two chunks with the helpers' worker type and a setup of megabytes (as a
#: frame's is: the whole trajectory)
DYING_WORKERS = """
import os, sys
if sys.argv[1] == "dies":
    os.environ["MUKADE_TEST_WORKER_DIES"] = str(os.getpid())
from helpers.workers import Echo
from mukade.errors import MukadeError
from mukade.jobs.engine.executors import run_local
try:
    print(list(run_local(Echo, b"x" * 4_000_000, [[1], [2]], workers=2)))
except MukadeError as exc:
    print("error:", exc)
"""


@pytest.mark.parametrize("dies", [False, True])
def test_a_worker_that_dies_while_it_starts_is_an_error_not_a_hang(dies, tmp_path):
    """A worker process that ends before it has read its setup (its imports crash, the OOM
    killer, a kill -9) makes the run fail within seconds, naming the item; Python's own
    start of a process, given the setup, waited for ever for the dead process to read it."""
    env = dict(os.environ, PYTHONPATH=str(TESTS) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               TMPDIR=str(tmp_path))
    run = subprocess.run([sys.executable, "-c", DYING_WORKERS, "dies" if dies else "lives"],
                         capture_output=True, text=True, timeout=60, env=env)
    assert run.returncode == 0, run.stderr
    if dies:
        assert run.stdout.startswith("error: 1 failed twice: its worker process died"), run.stdout
    else:
        assert run.stdout.strip() == "[[(1, 4000000)], [(2, 4000000)]]"
    assert list(tmp_path.iterdir()) == []                 # no setup file is left


def test_a_folder_never_holds_two_runs(tiny_job, tmp_path, llvm_variant):
    out = tmp_path / "out"
    long = tiny_job("job.duration=2", "stills.times=[1.0, 2.0]")
    assert main(["run", str(long), "--out", str(out), "-q"]) == 0
    assert len(list((out / "frames").glob("*.png"))) == 20
    # a rerun with other settings, stopped part-way, leaves no manifest of the old settings
    killed = tiny_job("job.duration=20", "stills.times=[0.5]", "render.spp=4",
                      name="killed.toml")
    other = tiny_job("job.duration=1", "stills.times=[0.5]", "render.spp=4", name="other.toml")
    run = subprocess.Popen([MUKADE, "run", str(killed), "--out", str(out)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ledger = out / ".mukade" / "frames.jsonl"
    before = ledger.read_text()
    deadline = time.time() + 120
    while time.time() < deadline and ledger.read_text() == before:
        time.sleep(0.02)
    run.send_signal(signal.SIGKILL)
    run.wait()
    assert not (out / "manifest.json").exists()
    # finished, the folder holds exactly the new run's files, and the manifest lists them
    assert main(["run", str(other), "--out", str(out), "-q"]) == 0
    assert on_disk(out) == listed(out)
    assert sorted(p.name for p in (out / "frames").glob("*.png")) == \
        [f"frame_{i:05d}.png" for i in range(10)]
    assert sorted(p.name for p in (out / "stills").iterdir()) == ["frame_00005.png"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["job"]["render"]["spp"] == 4


def test_odd_inputs_are_refused_within_seconds(tmp_path):
    fifo = tmp_path / "job.fifo"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.toml"
    huge.write_bytes(b'[job]\nname = "x"\n' + b"# " + b"x" * 3_000_000 + b"\n")
    digits = tmp_path / "digits.toml"
    digits.write_text('[job]\nname = "x"\nduration = ' + "7" * 5000 + "\n")
    deep = tmp_path / "deep.toml"
    deep.write_text('[job]\nname = "x"\nv = ' + "[" * 100_000 + "]" * 100_000 + "\n")
    cases = {fifo: "is a FIFO", Path("/dev/zero"): "is a device",
             huge: "over 1,000,000 bytes", digits: "an integer of 5000 digits",
             deep: "nested too deeply", tmp_path: "is a folder; expected a TOML job file"}
    for path, why in cases.items():
        t0 = time.perf_counter()
        res = mukade("validate", path, timeout=30)
        assert res.returncode == 2, (path, res.stderr)
        assert why in res.stderr and "Traceback" not in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert time.perf_counter() - t0 < 20
    res = mukade("validate", "paper/verification1", "--set", "job.duration=" + "9" * 5000)
    assert res.returncode == 2 and "an integer of 5000 digits" in res.stderr
    # a job too big for memory is refused with its estimate, and --limit can raise it
    big = ["--set", "job.duration=3600", "--set", "job.fps=27", "--set", "body.segments=200"]
    res = mukade("validate", "paper/ik_vs_fk", *big, "--limit", "models=30")
    assert res.returncode == 2
    assert "segment-samples (about" in res.stderr and "raise with --limit work=N" in res.stderr


def test_clearer_messages(tiny_job, tmp_path, capsys):
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + tiny_job().read_bytes())
    assert main(["validate", str(bom)]) == 0                 # a byte-order mark is fine
    assert main(["validate", str(tiny_job()), "--set", "job.title=a\nb"]) == 2
    assert "the value holds a line break; expected one line" in capsys.readouterr().err
    assert main(["validate", str(tiny_job()), "--set", "models[0][1].walk=1"]) == 2
    assert "models[0] is not an array" in capsys.readouterr().err


def test_exr_frames_are_the_same_bytes_every_time(tiny_job, tmp_path, llvm_variant):
    """Determinism on this machine: two runs' EXR frames are the same bytes."""
    job = tiny_job("job.duration=0.3", "stills.times=[]", "render.keep_exr=true")
    first, second = tmp_path / "a", tmp_path / "b"
    assert main(["run", str(job), "--out", str(first), "-q"]) == 0
    time.sleep(1.1)                                          # a date would differ now
    assert main(["run", str(job), "--out", str(second), "-q"]) == 0
    for path in (first / "raw").iterdir():
        assert path.read_bytes() == (second / "raw" / path.name).read_bytes()


def test_the_probe_cache_vouches_for_the_library_it_probed(tmp_path, monkeypatch):
    from mukade.render import backend
    lib = tmp_path / "libLLVM.so"
    lib.write_bytes(b"\x7fELF a library")
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(lib))
    key = backend._cache_key("llvm_ad_rgb")
    assert key == backend._cache_key("llvm_ad_rgb")
    lib.write_bytes(b"not a library at all")                 # replaced: another size
    assert backend._cache_key("llvm_ad_rgb") != key
    os.utime(lib, ns=(1, 1))                                 # touched: another time
    changed = backend._cache_key("llvm_ad_rgb")
    lib.unlink()
    lib.write_bytes(b"not a library at all")                 # same size, new file
    os.utime(lib, ns=(1, 1))
    assert backend._cache_key("llvm_ad_rgb") != changed      # another inode


def test_a_replaced_llvm_is_probed_again_and_the_run_falls_back(tiny_job, tmp_path,
                                                                 llvm_variant):
    real = os.environ.get("DRJIT_LIBLLVM_PATH") or __import__(
        "mukade.render.backend", fromlist=["llvm_library"]).llvm_library()
    if not real:
        pytest.skip("no LLVM library to probe with")
    real = Path(os.path.realpath(real))
    folder = tmp_path / "lib"                        # the library where it finds its own
    folder.mkdir()
    lib = folder / "libLLVM.so"
    try:
        os.link(real, lib)                           # the same file under another name
    except OSError as exc:
        pytest.skip(f"cannot link {real} here: {exc.strerror}")
    for sibling in real.parent.iterdir():            # what it loads from beside itself
        if sibling.is_dir():
            (folder / sibling.name).symlink_to(sibling)
    env = {"DRJIT_LIBLLVM_PATH": str(lib), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    job = tiny_job("job.duration=0.3", "stills.times=[]")
    ok = mukade("run", job, "--out", tmp_path / "a", "--variant", "llvm_ad_rgb", env=env)
    assert ok.returncode == 0, ok.stderr
    lib.unlink()
    lib.write_bytes(b"broken")                               # the cached library, replaced
    res = mukade("run", job, "--out", tmp_path / "b", env=env)
    assert res.returncode == 0, res.stderr
    assert "warning: rendering with scalar_rgb" in res.stderr


@pytest.mark.parametrize("sig, status, words", [(signal.SIGTERM, 143, "stopped by SIGTERM"),
                                                (signal.SIGINT, 130, "interrupted")])
def test_a_stop_signal_stops_cleanly_and_the_run_resumes(sig, status, words, tiny_job, tmp_path,
                                                         llvm_variant):
    out = tmp_path / "out"
    job = tiny_job("job.duration=20", "stills.times=[]", "render.spp=4")
    run = subprocess.Popen([MUKADE, "run", str(job), "--out", str(out)], text=True,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           start_new_session=True)
    ledger = out / ".mukade" / "frames.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (ledger.exists() and ledger.read_text().count("\n") > 3):
        time.sleep(0.05)
    os.killpg(run.pid, sig)                  # the whole group, as a terminal or a batch system
    _, err = run.communicate(timeout=60)
    assert run.returncode == status, err
    lines = [line for line in err.splitlines() if not line.startswith("rendering")]
    assert len(lines) == 1 and words in lines[0] and "resume" in lines[0], err
    again = mukade("run", job, "--out", out)
    assert again.returncode == 0 and "resuming:" in again.stderr


def test_a_stop_while_the_workers_start_prints_one_line(tiny_job, tmp_path, llvm_variant):
    job = tiny_job("job.duration=60", "stills.times=[]", "render.spp=4")   # still running
    for delay in (0.8, 1.2, 1.6, 2.0):
        run = subprocess.Popen([MUKADE, "run", str(job), "--out", str(tmp_path / f"o{delay}")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
        time.sleep(delay)
        os.killpg(run.pid, signal.SIGINT)
        _, err = run.communicate(timeout=60)
        lines = [line for line in err.splitlines() if not line.startswith("rendering")]
        assert run.returncode == 130, err
        assert "Traceback" not in err and len(lines) <= 1, err


#: a Python that starts ``mukade`` as its console script does, but whose import of the
#: command line is stopped by the signal named in argv[1], as a slow machine's Ctrl-C or a
#: batch system's SIGTERM meets it in the first second
STOPPED_IN_IMPORT = """
import os, signal, sys
class Stop:
    def find_spec(self, name, path=None, target=None):
        if name == "mukade.jobs.runner.cli":
            os.kill(os.getpid(), getattr(signal, sys.argv[1]))
        return None
sys.meta_path.insert(0, Stop())
from mukade.__main__ import main
sys.exit(main())
"""


@pytest.mark.parametrize("sig, status, words", [("SIGINT", 130, "interrupted"),
                                                ("SIGTERM", 143, "stopped by SIGTERM")])
def test_a_stop_while_the_command_line_is_imported_prints_one_line(sig, status, words):
    run = subprocess.run([sys.executable, "-c", STOPPED_IN_IMPORT, sig],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == status, run.stderr
    assert run.stderr.strip() == f"mukade: {words}", run.stderr
