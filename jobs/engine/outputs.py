"""Writing a run's files: atomically, and with a record of what was written.

Every file is written under a temporary name in its folder and renamed when complete, so a file
with its final name is always whole, and an interrupted run leaves what was there before.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import socket
import stat
import sys
import threading
import time
from pathlib import Path
from typing import Any

from mukade import files
from mukade.errors import BAD_INPUT, MukadeError, cannot_read, cannot_write
from mukade.files import TEMP_SUFFIX, open_state

#: a run's state folder (lock, ledger, temporaries), and what is in it
STATE_DIR = ".mukade"
TMP_DIR = "tmp"
LOCK_FILE = "lock"


def inside(path: Path, root: Path, what: str) -> None:
    """Refuse ``path`` unless it resolves (links followed) inside ``root``."""
    real, top = Path(os.path.realpath(path)), Path(os.path.realpath(root))
    if real != top and top not in real.parents:
        raise MukadeError(f"{what} {path} leads to {real}, outside {root}; expected a folder "
                          f"inside {root} (a link out of it is refused)")


#: folders that are never a run's output folder: these trees, whole
SYSTEM_TREES = ("/proc", "/sys", "/dev", "/etc", "/usr", "/bin", "/sbin", "/boot", "/lib",
                "/lib32", "/lib64", "/libx32", "/run")
#: ... and these folders themselves (a folder inside them may be a run's)
SYSTEM_FOLDERS = ("/", "/home", "/root", "/tmp", "/var", "/opt", "/srv", "/mnt", "/media",
                  "/var/tmp")


def tmp_folder_of(root: Path) -> Path:
    """The folder of a run's temporaries, in its state folder (so only they are cleaned);
    workers that know only the run's root write through it too."""
    return Path(root) / STATE_DIR / TMP_DIR


def system_folder(path: Path) -> str | None:
    """Why ``path`` (links followed) is a system folder that no run may write into, or None."""
    real = os.path.realpath(path)
    for tree in SYSTEM_TREES:
        if real == tree or real.startswith(tree + "/"):
            return f"{real} is a system folder"
    home = os.path.realpath(Path.home())
    if real == home:
        return f"{real} is your home folder"
    if real in SYSTEM_FOLDERS:
        return f"{real} is a system folder"
    return None


def remove_stale_temporaries(tmp_folder: Path) -> int:
    """Delete the temporaries that an earlier, killed run left in its own ``.mukade/tmp``
    (only files whose names mukade makes; links are not followed). Called with the folder's
    lock held, so no live run is writing them."""
    removed = 0
    for path in tmp_folder.iterdir():
        if TEMP_SUFFIX in path.name and (path.is_symlink() or path.is_file()):
            path.unlink(missing_ok=True)
            removed += 1
    return removed


def to_json(value: Any) -> bytes:
    """A JSON file's bytes: indented, NaN and infinities as null (:func:`files.json_safe`)."""
    return (json.dumps(files.json_safe(value), indent=2, allow_nan=False) + "\n").encode()


#: the folders a run writes into; none of them may be a link that leads out of the run's folder
SUBFOLDERS = ("frames", "stills", "raw", "meshes", "plots", "best", "annotations", "masks",
              "depth", "dlc", "physics", "clips", STATE_DIR)
#: the record of what mukade wrote in a run's folder (in its state folder), one JSON line a
#: file, ``{"path", "bytes", "sha256"}``, appended before the file gets its name; each worker
#: process appends to a record of its own (``files-HOST-PID.jsonl``: one writer a file, also
#: on a cluster's shared filesystem), merged into this one when the run finishes
RECORD_FILE = "files.jsonl"
WORKER_RECORDS = r"files-[A-Za-z0-9._-]+-\d+\.jsonl"
#: the state files of a run's state folder, by name (all mukade's own)
STATE_FILES = (LOCK_FILE, RECORD_FILE, "frames.jsonl")
SHA256_HEX = re.compile(r"[0-9a-f]{64}")
#: the largest record read (a larger one is damaged)
RECORD_LIMIT = 256 << 20


def _relative(path: Any) -> str | None:
    """``path`` if it is a plain relative path inside a run's folder and outside its state
    folder, else None."""
    if not isinstance(path, str) or not path or "\0" in path or len(path) > 4096:
        return None
    rel = Path(path)
    if rel.is_absolute() or ".." in rel.parts or rel.parts[0] == STATE_DIR:
        return None
    return rel.as_posix() if rel.as_posix() == path else None


def _entry(value: Any) -> tuple[str, int, str] | None:
    """(path, size, SHA-256) of a record line or a manifest entry, each field checked; None
    for anything damaged."""
    if not isinstance(value, dict):
        return None
    path, size, digest = _relative(value.get("path")), value.get("bytes"), value.get("sha256")
    if (path is None or type(size) is not int or size < 0 or not isinstance(digest, str)
            or not SHA256_HEX.fullmatch(digest)):
        return None
    return path, size, digest


def _lines(entries) -> bytes:
    return "".join(json.dumps({"path": p, "bytes": int(n), "sha256": h}, sort_keys=True) + "\n"
                   for p, n, h in entries).encode()


class Records:
    """What mukade wrote in a run's folder, the proof of ownership: ``.mukade/files.jsonl``
    and the workers' records beside it.

    A path that the records list is mukade's *slot*: a run may write over it, and over
    nothing else that exists. A file is *provably mukade's* only while it is as one of its
    records says (a plain file of that size and hash): only such a file is ever removed.
    Every version recorded stays a proof until a verified run compacts the records: a run
    killed between recording a file and giving it its name leaves the version before on
    the disk, and the workers' records are not in the order they were written.
    Damaged lines are skipped (a crash can cut the last one short), and an append after a
    line cut short starts on a fresh line.
    """

    def __init__(self, root: Path):
        self.root = Path(root)
        self.state = self.root / STATE_DIR
        self.path = self.state / RECORD_FILE
        self.slots: dict[str, list[tuple[int, str]]] = {}     # path: versions, oldest first
        self._lock = threading.Lock()          # the plots are written from a thread of their own

    def _sources(self) -> list[Path]:
        try:
            names = sorted(os.listdir(self.state))
        except OSError:
            return [self.path]
        return [self.path] + [self.state / n for n in names if re.fullmatch(WORKER_RECORDS, n)]

    def load(self) -> None:
        self.slots = {}
        for source in self._sources():
            for line in read_state(source, RECORD_LIMIT).decode("utf-8", "replace").splitlines():
                try:
                    entry = _entry(json.loads(line))
                except ValueError:
                    continue
                if entry is not None:
                    self._add(entry)

    def _add(self, entry: tuple[str, int, str]) -> None:
        versions = self.slots.setdefault(entry[0], [])
        if entry[1:] in versions:
            versions.remove(entry[1:])
        versions.append(entry[1:])

    def record(self, entries) -> None:
        """Append (path, size, SHA-256) entries (flushed to the disk before this returns)."""
        with self._lock:
            new = [(p, n, h) for p, n, h in entries if self.slots.get(p, [None])[-1] != (n, h)]
            if new:
                append_state(self.path, _lines(new))
                for entry in new:
                    self._add(entry)

    def recorder(self, rel: str):
        """A :data:`mukade.files.Recorder` that records ``rel`` here."""
        return lambda size, digest: self.record([(rel, size, digest)])

    def provably_ours(self, rel: str) -> bool:
        """Is the file at ``rel`` as one of mukade's records of it says (a plain file)?"""
        path = self.root / rel
        try:
            info = os.lstat(path)
            if not stat.S_ISREG(info.st_mode) or all(n != info.st_size
                                                     for n, _ in self.slots.get(rel, ())):
                return False
            return (info.st_size, files.sha256_file(path)) in self.slots[rel]
        except OSError:
            return False

    def rewrite(self, made: set[str], left: set[str], tmp_folder: Path) -> None:
        """Compact the records into one (a verified run): of each file the run ``made``, the
        version it wrote last; of each it ``left``, every version; the workers' records,
        merged into it, go."""
        self.slots = {p: v[-1:] if p in made else v for p, v in self.slots.items()
                      if p in made or p in left}
        files.write_bytes(self.path, _lines((p, *v) for p in sorted(self.slots)
                                            for v in self.slots[p]), tmp_folder)
        for source in self._sources()[1:]:
            files.remove_file(source)


def worker_recorder(root: Path, rel: str):
    """A :data:`mukade.files.Recorder` for a frame worker: it records ``rel`` in the worker
    process's own record of the run at ``root`` (see :data:`WORKER_RECORDS`); None for a file
    of the state folder (a cache, mukade's by where it is)."""
    if _relative(rel) is None:
        return None
    path = Path(root) / STATE_DIR / f"files-{files.host_token()}-{os.getpid()}.jsonl"
    return lambda size, digest: append_state(path, _lines([(rel, size, digest)]))


def read_state(path: Path, limit: int) -> bytes:
    """The bytes of a state file (empty if there is none); never through a link, at most
    ``limit`` bytes (a larger one is damaged: it is read as empty)."""
    try:
        fd = open_state(path, os.O_RDONLY | os.O_NONBLOCK)    # a FIFO must not block
    except FileNotFoundError:
        return b""
    except OSError as exc:
        raise cannot_read(path, exc) from None
    with os.fdopen(fd, "rb") as fh:
        info = os.fstat(fh.fileno())
        if not stat.S_ISREG(info.st_mode) or info.st_size > limit:
            what = (f"larger than {limit >> 20} MB" if stat.S_ISREG(info.st_mode) else
                    "not a plain file")
            print(f"warning: {path} is {what}; it was ignored", file=sys.stderr)
            return b""
        try:
            return fh.read(limit + 1)[:limit]
        except OSError as exc:
            raise cannot_read(path, exc) from None


def append_state(path: Path, data: bytes) -> None:
    """Append ``data`` to a state file (never through a link), starting on a fresh line if
    the file ends in a line cut short, and flush it to the disk."""
    try:
        fd = open_state(path, os.O_RDWR | os.O_APPEND | os.O_CREAT)
        try:
            size = os.fstat(fd).st_size
            if size and os.pread(fd, 1, size - 1) != b"\n":
                data = b"\n" + data
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        raise cannot_write(path, exc) from None


def _present(path: Path, size: int) -> bool:
    """Is ``path`` a plain file of ``size`` bytes (a link is not followed)?"""
    try:
        info = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_size == size


def earlier_manifest(path: Path) -> list[tuple[str, int, str]] | None:
    """The files (path, size, SHA-256) an earlier run's ``manifest.json`` lists, each entry
    checked; None if there is none or it is not a mukade manifest."""
    data = read_state(path, limit=64 << 20)
    if not data:
        return None
    try:
        manifest = json.loads(data)
    except ValueError:
        return None
    if not (isinstance(manifest, dict) and isinstance(manifest.get("outputs"), list)
            and "mukade" in manifest and "job" in manifest):
        return None
    listed = []
    for entry in manifest["outputs"]:
        inner = entry.get("contents") if isinstance(entry, dict) else None
        for e in inner if isinstance(inner, list) else [entry]:
            got = _entry(e)
            if got is not None:
                listed.append(got)
    return listed


def _intact(root: Path, rel: str, size: int, digest: str) -> bool:
    """Is ``root/rel`` a plain file of ``size`` bytes and hash ``digest``, reached through
    no link (its path in the folder is its real path)?"""
    path = root / rel
    try:
        info = os.lstat(path)
        if not stat.S_ISREG(info.st_mode) or info.st_size != size:
            return False
        if os.path.realpath(path) != os.path.join(os.path.realpath(root), rel):
            return False
        return files.sha256_file(path) == digest
    except OSError:
        return False


def listed(written: list[dict]) -> list[tuple[str, int, str]]:
    """(path, size, SHA-256) of every file that a run's manifest entries list (a group's
    files each)."""
    return [(e["path"], e["bytes"], e["sha256"]) for entry in written
            for e in entry.get("contents", [entry]) if "sha256" in e]


def nested_folder(root: Path, rel: str) -> Path:
    """The folder ``rel`` of a run's folder ``root`` where a run of its own lives (a
    dataset's clip): refused (one line) if it is a link or not a folder, for a run that
    mukade makes there may write through neither."""
    folder = Path(root) / rel
    if os.path.islink(folder) or (os.path.lexists(folder) and not folder.is_dir()):
        what = (f"a link to {os.readlink(folder)}" if os.path.islink(folder) else
                "not a folder")
        raise MukadeError(f"{folder} is {what}; expected a folder that mukade makes for a "
                          "run of its own (remove it, and run the same command again to "
                          "make it)")
    return folder


def finished_run(root: Path, job: Any, expected=()) -> list[tuple[str, int, str]] | None:
    """The files (path, size, SHA-256) of the run that finished in ``root`` if its manifest
    says it ran ``job`` (the resolved job, as a manifest holds it), lists each of
    ``expected`` and every file it lists is there as it says (a plain file of that size and
    hash, reached through no link), and the folder itself is no link; else None. Every field
    is checked: a damaged manifest is not a finished run."""
    if os.path.islink(root) or not os.path.isdir(root):
        return None
    try:
        manifest = json.loads(read_state(Path(root) / "manifest.json", limit=64 << 20))
    except (ValueError, MukadeError):
        return None
    outputs = manifest.get("outputs") if isinstance(manifest, dict) else None
    if not isinstance(outputs, list) or manifest.get("job") != job or not outputs:
        return None
    listed = []
    for entry in outputs:
        inner = entry.get("contents") if isinstance(entry, dict) and "contents" in entry \
            else [entry]
        if not isinstance(inner, list):
            return None
        for e in inner:
            got = _entry(e)
            if got is None:
                return None
            listed.append(got)
    if not set(expected) <= {p for p, _, _ in listed}:
        return None
    if not all(_intact(Path(root), *e) for e in listed):
        return None
    return listed


def foreign_message(root: Path, paths: list[str]) -> str:
    shown = ", ".join(paths[:4]) + (f" and {len(paths) - 4} more" if len(paths) > 4 else "")
    it = "it" if len(paths) == 1 else "them"
    return (f"the output folder {root} holds {shown}, where this run writes, and no record of "
            f"the folder says mukade wrote {it}; expected nothing of yours where mukade "
            f"writes (move {it} away, or choose another --out)")


class OutputDir:
    """A run's output folder; remembers every file written (with its size and hash), for the
    manifest.

    While a run holds it, the folder is locked (``.mukade/lock``, an flock that the operating
    system releases when the process ends, however it ends), so a second run on the same
    folder is refused instead of mixing its files with the first's. Temporaries are written
    into ``.mukade/tmp/``, and only those are removed after a killed run. State files are
    never followed through a link."""

    def __init__(self, root: Path, confine: Path | None = None, allow_foreign: bool = False):
        """confine : a folder ``root`` must stay inside (the output root for default paths).
        allow_foreign : write into a folder that holds other files and is not a run's."""
        self.root = Path(root)
        self.confine = confine
        self.allow_foreign = allow_foreign
        self.written: list[dict] = []
        self.records = Records(self.root)
        self.folders = files.HeldFolders(self.root)
        self.was_run_folder = False            # its state folder was there before this run
        #: every file of the folder that this run wrote (itself or through its workers,
        #: :meth:`wrote`): each must be in the manifest (:meth:`finish_run`)
        self.fresh: set[str] = set()
        self._lock = None
        self._identity = None
        self._records = threading.Lock()      # the plots are written from a thread of their own

    @property
    def state(self) -> Path:
        return self.root / STATE_DIR

    @property
    def tmp_folder(self) -> Path:
        """Where this run's temporaries go (:func:`tmp_folder_of`)."""
        return tmp_folder_of(self.root)

    def prepare(self) -> None:
        root = self.root
        if self.confine is not None:                 # links followed: a link out is refused
            inside(root, self.confine, "the output folder")
        why = system_folder(root)
        if why:
            raise MukadeError(f"the output folder {root}: {why}; expected a folder of your "
                              "own for the run (a new one, or an earlier run's)", BAD_INPUT)
        if root.exists() and not root.is_dir():
            raise MukadeError(f"the output folder {root}: is a file, not a folder; expected "
                              "a folder for the run (a new one, or an earlier run's)",
                              BAD_INPUT)
        try:
            root.mkdir(parents=True, exist_ok=True)
        except NotADirectoryError:
            above = next(p for p in root.parents if p.exists())
            raise MukadeError(f"the output folder {root}: {above} is a file, not a folder; "
                              "expected a folder for the run (a new one, or an earlier "
                              "run's)", BAD_INPUT) from None
        except OSError as exc:
            raise MukadeError(f"cannot create the output folder {root}: "
                              f"{exc.strerror or exc}") from None
        real = Path(os.path.realpath(root))
        for name in SUBFOLDERS:
            sub = root / name
            if sub.is_symlink() and name == STATE_DIR:
                raise MukadeError(f"{sub} is a symbolic link; expected the run's own state "
                                  "folder (remove the link)")
            if sub.is_symlink() or (sub.exists() and not sub.is_dir()):
                if not sub.is_dir() or real not in Path(os.path.realpath(sub)).parents:
                    raise MukadeError(f"{sub} is a link or a file leading out of the run's "
                                      "folder; expected a plain folder (remove it)")
        self.was_run_folder = self.state.is_dir() and not self.state.is_symlink()
        if not self.allow_foreign and not self.state.is_dir():
            others = sorted(p.name for p in root.iterdir())
            if others:
                shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
                raise MukadeError(f"the output folder {root} holds other files ({shown}) and "
                                  "is not a mukade run's folder; expected a new or empty "
                                  "folder, or an earlier run's (--allow-nonempty-out writes "
                                  "into it anyway)", BAD_INPUT)
        self.lock()
        self._make_tmp_folder()
        remove_stale_temporaries(self.tmp_folder)
        self.records.load()

    def claim(self, *names: str) -> None:
        """Check that the run may write ``names``: each must be absent or a slot of the
        records (:class:`Records`). A file of anyone else's there stops the run before
        anything is written over (a MukadeError, bad input, naming them)."""
        foreign = [rel for name in names if (rel := _relative(name)) is not None
                   and rel not in self.records.slots and os.path.lexists(self.root / rel)]
        if foreign:
            raise MukadeError(foreign_message(self.root, foreign), BAD_INPUT)

    def _make_tmp_folder(self) -> None:
        tmp = self.tmp_folder
        if tmp.is_symlink() or (tmp.exists() and not tmp.is_dir()):
            raise MukadeError(f"{tmp} is a link or a file; expected the run's own folder of "
                              "temporaries (remove it)")
        try:
            tmp.mkdir(exist_ok=True)
        except OSError as exc:
            raise cannot_write(tmp, exc) from None

    def lock(self) -> None:
        state = self.state
        try:
            state.mkdir(exist_ok=True)
            fd = open_state(state / LOCK_FILE, os.O_RDWR | os.O_CREAT)
        except OSError as exc:
            raise cannot_write(state / LOCK_FILE, exc) from None
        fh = os.fdopen(fd, "r+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            fh.close()
            raise MukadeError(f"{self.root} is in use by another mukade run ({holder}); "
                              "expected one run per output folder at a time (wait for it, or "
                              "use --out)") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()} on {socket.gethostname()}, since "
                 f"{time.strftime('%H:%M:%S')}")
        fh.flush()
        self._lock = fh
        info = os.stat(self.root)
        self._identity = (info.st_dev, info.st_ino)
        self.folders.fd("")
        self.folders.fd(f"{STATE_DIR}/{TMP_DIR}", create=True)

    def folder(self, name: str) -> int:
        """The held descriptor of the run's folder ``name`` (made if need be)."""
        return self.folders.fd(name, create=True)

    def placing(self, name: str):
        """How the run's own writes of ``name`` end: (a recorder that records it before it
        gets its name, a placer that puts it into its held folder), its folder made and the
        temporaries' folder checked (see :func:`mukade.files.finish`)."""
        self.folder(Path(name).parent.as_posix())
        self.folders.check(f"{STATE_DIR}/{TMP_DIR}")
        self.wrote([name])
        return self.records.recorder(name), self.folders.place

    def wrote(self, names) -> None:
        """Note files of the run's folder that this run writes (its workers' too): each is
        one the manifest must list (its state folder's files aside)."""
        with self._records:
            self.fresh.update(r for name in names if (r := _relative(name)) is not None)

    def release(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None
        self.folders.close()

    def vanished(self) -> bool:
        """Whether the run's folder (or its state) was removed or replaced under the run."""
        if self._lock is None:
            return False
        if os.fstat(self._lock.fileno()).st_nlink == 0:
            return True
        try:
            info = os.stat(self.root)
        except OSError:
            return True
        return (info.st_dev, info.st_ino) != self._identity

    def check_alive(self) -> None:
        """Stop with a clear message if the run's folder vanished under it."""
        if self.vanished():
            raise MukadeError(f"the run's folder {self.root} vanished during the run (removed "
                              "or replaced by something else); the run stopped. Run the same "
                              "command again to start over")

    def begin_run(self, planned=(), recorded=()) -> None:
        """A run starts. What an earlier run's manifest lists (each file's size and hash) and
        ``recorded`` (the frame ledger's) join the records, so an earlier run's files stay
        provably mukade's; then the run checks the files it ``planned`` to write (a file of
        anyone else's among them stops it here, before anything is written); then the
        manifest of the run before goes, so the folder never holds a manifest that does not
        describe what is in it."""
        listed = self.adopt(recorded)
        self.claim(*(["manifest.json"] if listed is None else []), *planned)
        files.remove_file(self.root / "manifest.json")

    def adopt(self, recorded=()) -> list | None:
        """What an earlier run of this folder proves it wrote joins the records: its
        manifest's files (trusted only where the folder was a run's before this one: a copy
        of a run's files without its state folder proves nothing) and ``recorded`` (the frame
        ledger's). Returns the manifest's files, or None if it has none to trust."""
        listed = earlier_manifest(self.root / "manifest.json") if self.was_run_folder else None
        self.records.record(e for e in [*(listed or []), *recorded]
                            if _relative(e[0]) == e[0] and e[0] not in self.records.slots)
        return listed

    def finish_run(self) -> list[str]:
        """The run is complete: remove what earlier runs made here and this one did not
        (frames past its end, old stills, an old video ...), so that the manifest, written
        next, lists the run's files. Only a file that is provably mukade's (as the records
        say it was written, :class:`Records`) is removed, never a folder that holds anything
        else; what is not is left, with a warning. First, every folder the run wrote into must
        still be the one it made, and every file it lists must be there, whole (else the run
        stops without a manifest: an unfinished run). Returns the paths removed."""
        self.folders.check_all()
        listed = [e for entry in self.written for e in entry.get("contents", [entry])]
        gone = [e["path"] for e in listed if not _present(self.root / e["path"], e["bytes"])]
        if gone:
            raise MukadeError(f"{len(gone)} file(s) of the run vanished or changed during it "
                              f"({', '.join(gone[:3])}{', ...' if len(gone) > 3 else ''}); the "
                              "run stopped without a manifest. Run the same command again to "
                              "make them again")
        made = {"manifest.json"}
        for entry in self.written:
            made.add(entry["path"])
            made.update(e["path"] for e in entry.get("contents", ()))
        unlisted = sorted(self.fresh - made)
        if unlisted:                # mukade's own mistake: the next run would remove them
            raise RuntimeError(f"the run wrote {len(unlisted)} file(s) that its manifest does "
                               f"not list ({', '.join(unlisted[:3])}); they would be taken "
                               "for an earlier run's")
        had_best = any(r.startswith("best/") for r in self.records.slots)
        removed, left = [], []
        for rel in sorted(set(self.records.slots) - made):
            path = self.root / rel
            if not os.path.lexists(path):
                continue
            if self.records.provably_ours(rel):
                files.remove_file(path)
                removed.append(rel)
            else:
                left.append(rel)
        # (the manifest, removed when the run began, is recorded anew as it is written next)
        self.records.rewrite(made - {"manifest.json"}, set(left), self.tmp_folder)
        if left:
            one = len(left) == 1
            self.warn(f"left {', '.join(left[:4])}{' and more' if len(left) > 4 else ''} in "
                      f"{self.root}: an earlier run wrote {'it' if one else 'them'}, but not "
                      f"as {'it is' if one else 'they are'} now (changed, or written over)")
        # the folders that removing emptied go too (a folder with anything left in it stays)
        for folder in sorted({p for r in removed for p in Path(r).parents if p != Path(".")},
                             key=lambda p: -len(p.parts)):
            try:
                (self.root / folder).rmdir()
            except OSError:
                pass
        if "best/" not in made and had_best:          # a sweep's best/ that this run wrote
            self._retire_nested(self.root / "best")
        return removed

    def _retire_nested(self, folder: Path) -> None:
        """An earlier run's nested run folder (a sweep's best/) that this run does not make:
        its own state files go (its products went with the records); anything else is
        left, with a warning."""
        state = folder / STATE_DIR
        if folder.is_symlink() or state.is_symlink() or not state.is_dir():
            return
        try:                                   # not while a run works there
            fd = open_state(state / LOCK_FILE, os.O_RDWR)
        except FileNotFoundError:
            fd = None
        except (OSError, MukadeError):
            return
        if fd is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                self.warn(f"left {folder}: a run is working there")
                return
            os.close(fd)                       # (the lock file goes next; no run can hold it)
        for name in STATE_FILES:
            files.remove_file(state / name)
        tmp = state / TMP_DIR
        if tmp.is_dir() and not tmp.is_symlink():
            remove_stale_temporaries(tmp)
        for empty in (tmp, state / "frames", state):
            try:
                empty.rmdir()
            except OSError:
                pass
        try:
            folder.rmdir()
        except OSError:
            others = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
            if others:
                self.warn(f"left {folder}: it holds files that mukade did not write "
                          f"({', '.join(others[:3])}{', ...' if len(others) > 3 else ''})")

    def warn(self, message: str) -> None:
        print(f"warning: {message}", file=sys.stderr)

    def remove_owned(self, name: str) -> bool:
        """Remove ``name`` if it is provably mukade's (:class:`Records`); True if removed."""
        rel = _relative(name)
        if rel is not None and self.records.provably_ours(rel):
            return files.remove_file(self.root / rel)
        return False

    def path(self, name: str) -> Path:
        """The path of ``name`` (relative, inside the folder: no '..', not absolute)."""
        rel = Path(name)
        if rel.is_absolute() or ".." in rel.parts:
            raise MukadeError(f"{name!r} would leave the output folder; expected a path "
                              "inside it")
        return self.root / rel

    def write_bytes(self, name: str, data: bytes, record: bool = True) -> tuple[int, str]:
        """Write ``name`` (verified, :func:`mukade.files.write_bytes`); returns (size,
        SHA-256)."""
        target = self.path(name)
        self.check_alive()
        tmp, recorder, place = None, None, None
        if self._lock is not None:
            self.claim(name)
            tmp = self.tmp_folder
            recorder, place = self.placing(name)
        else:
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise cannot_write(target, exc) from None
        size, digest = files.write_bytes(target, data, tmp, recorder, place)
        if record:
            self.record(name, size, digest)
        return size, digest

    def record_group(self, folder: str, what: str, contents: dict[str, tuple[int, str]]
                     ) -> None:
        """Note a folder of many files (frames) as one manifest entry that lists each file
        (its path in the run, size and SHA-256)."""
        self._put({"path": folder, "files": len(contents), "what": what,
                   "bytes": sum(size for size, _ in contents.values()),
                   "contents": [{"path": name, "bytes": size, "sha256": digest}
                                for name, (size, digest) in sorted(contents.items())]})

    def record(self, name: str, size: int | None = None, digest: str | None = None) -> None:
        """Note a file for the manifest (reading it back if its size and hash are not
        given)."""
        if size is None or digest is None:
            path = self.path(name)
            try:
                size, digest = path.stat().st_size, files.sha256_file(path)
            except OSError as exc:
                raise cannot_read(path, exc) from None
        self._put({"path": name, "bytes": size, "sha256": digest})

    def _put(self, entry: dict) -> None:
        """Note a manifest entry, in place of an earlier one of the same path (and each file
        in the records)."""
        with self._records:
            self.written = [w for w in self.written if w["path"] != entry["path"]]
            self.written.append(entry)
            if self._lock is not None:
                self.records.record([(r, e["bytes"], e["sha256"])
                                     for e in entry.get("contents", [entry])
                                     if (r := _relative(e["path"])) is not None])

    def remove_cache(self, name: str, pattern: str) -> None:
        """Delete the files named like ``pattern`` in the state folder's cache ``name``, and
        the folder if that empties it."""
        folder = self.state / name
        self.folders.forget(f"{STATE_DIR}/{name}")
        if folder.is_dir() and not folder.is_symlink():
            for path in folder.iterdir():
                if re.fullmatch(pattern, path.name):
                    files.remove_file(path)
            try:
                folder.rmdir()
            except OSError:
                pass

    def write_text(self, name: str, text: str) -> tuple[int, str]:
        return self.write_bytes(name, text.encode("utf-8"))

    def write_json(self, name: str, value: Any) -> tuple[int, str]:
        return self.write_bytes(name, to_json(value))
