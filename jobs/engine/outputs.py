"""Writing a run's files: atomically, and with a record of what was written.

Every file is written under a temporary name in its folder and renamed when complete, so a file
with its final name is always whole, and an interrupted run leaves what was there before.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Any

from mukade import files
from mukade.errors import BAD_INPUT, MukadeError, cannot_read, cannot_write
from mukade.files import TEMP_SUFFIX, open_state
from mukade.names import MANIFEST

from .records import (
    LOCK_FILE,
    STATE_DIR,
    STATE_FILES,
    TMP_DIR,
    Records,
    earlier_manifest,
    present,
    relative_path,
)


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
        foreign = [rel for name in names if (rel := relative_path(name)) is not None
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
            self.fresh.update(r for name in names if (r := relative_path(name)) is not None)

    def release(self) -> None:
        """The run is over, finished or not: the temporaries its workers left (one that was
        stopped in the middle of a write) go, while the lock still holds the folder; then
        the lock and the held folders."""
        if self._lock is not None:
            try:
                remove_stale_temporaries(self.tmp_folder)
            except OSError:                       # the folder vanished: nothing to tidy
                pass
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
        self.claim(*([MANIFEST] if listed is None else []), *planned)
        files.remove_file(self.root / MANIFEST)

    def adopt(self, recorded=()) -> list | None:
        """What an earlier run of this folder proves it wrote joins the records: its
        manifest's files (trusted only where the folder was a run's before this one: a copy
        of a run's files without its state folder proves nothing) and ``recorded`` (the frame
        ledger's). Returns the manifest's files, or None if it has none to trust."""
        listed = earlier_manifest(self.root / MANIFEST) if self.was_run_folder else None
        self.records.record(e for e in [*(listed or []), *recorded]
                            if relative_path(e[0]) == e[0] and e[0] not in self.records.slots)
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
        gone = [e["path"] for e in listed if not present(self.root / e["path"], e["bytes"])]
        if gone:
            raise MukadeError(f"{len(gone)} file(s) of the run vanished or changed during it "
                              f"({', '.join(gone[:3])}{', ...' if len(gone) > 3 else ''}); the "
                              "run stopped without a manifest. Run the same command again to "
                              "make them again")
        made = {MANIFEST}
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
        self.records.rewrite(made - {MANIFEST}, set(left), self.tmp_folder)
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
        rel = relative_path(name)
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

    def write_saved(self, name: str, save, suffix: str = "") -> tuple[int, str]:
        """Write ``name`` from the file that ``save(path)`` makes at a temporary path (ending
        in ``suffix``): for a library that writes only to a file of its own naming."""
        tmp = files.temporary_path(self.path(name), self.tmp_folder)
        tmp = tmp.with_name(tmp.name + suffix)
        try:
            save(tmp)
            data = tmp.read_bytes()
        except OSError as exc:
            raise cannot_write(self.path(name), exc) from None
        finally:
            tmp.unlink(missing_ok=True)
        return self.write_bytes(name, data)

    def write_same(self, name: str, source: str, size: int) -> None:
        """Write ``name`` as the same bytes as the run's file ``source`` (of ``size`` bytes): a
        hard link where the disk allows, else a copy; checked and recorded as any file."""
        recorder, place = self.placing(name)
        tmp = files.temporary_path(self.path(name), self.tmp_folder)
        try:
            os.link(self.path(source), tmp, follow_symlinks=False)
        except OSError:
            shutil.copyfile(self.path(source), tmp)
        self.record(name, *files.finish(tmp, self.path(name), size=size, on_verified=recorder,
                                        place=place))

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
                                     if (r := relative_path(e["path"])) is not None])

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
