"""The files a job reads besides itself (a height map, ``ground.file``): where they may be,
how they are opened, and how a run knows them.

- **Where.** A file is named relative to the job file's folder (a job on standard input: the
  current folder) and must stay inside that folder, links followed: a job file is often
  someone else's, and may not read what lies elsewhere on the machine. A file elsewhere
  needs the user's own word on the command line, ``--allow-input PATH`` (the file, or a
  folder that holds it).
- **How.** It is read once, at most :func:`most_bytes` bytes, into memory; its format is what
  its first bytes say (not its name), and the reader of that format alone decodes it, from
  those very bytes. Its size in pixels is checked from its header before a pixel is decoded.
  Messages name the file and what is wrong with it, never its bytes.
- **Known by content.** Its SHA-256 (and size) enter the resolved job (``inputs``), so a
  frame's key, a trajectory and a manifest change when the file's content does, and never
  when only its name or its time stamp do.
"""

from __future__ import annotations

import hashlib
import os
import stat
import struct
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

#: the first bytes of each format an input may be, and the name OpenImageIO gives its reader
MAGIC = {"png": (b"\x89PNG\r\n\x1a\n", "png"), "exr": (b"\x76\x2f\x31\x01", "openexr")}

#: the files and folders that ``--allow-input`` allows while a job is read
ALLOWED: ContextVar[tuple[str, ...]] = ContextVar("mukade_allowed_inputs", default=())


@contextmanager
def allowing(paths=()):
    """Read jobs with ``paths`` (``--allow-input``'s) allowed as inputs."""
    token = ALLOWED.set(tuple(os.path.realpath(p) for p in paths))
    try:
        yield
    finally:
        ALLOWED.reset(token)


@dataclass(frozen=True)
class InputFile:
    """A file a job reads: the key that names it, its real path, its size and SHA-256."""

    key: str
    path: str
    bytes: int
    sha256: str

    def record(self) -> dict:
        """As the resolved job lists it (``inputs``): what decides the results is the
        content; the path says where it was found."""
        return {"key": self.key, "path": self.path, "bytes": self.bytes, "sha256": self.sha256}


def job_folder(source: str | None) -> Path:
    """The folder a job's inputs are named from and kept in: the job file's (standard input,
    or a job made in code: the current folder)."""
    if not source or source.startswith("<") or source == "-":
        return Path.cwd()
    return Path(source).parent


def _inside(real: str, top: str) -> bool:
    return real == top or real.startswith(top.rstrip("/") + "/")


def locate(key: str, name: str, source: str | None) -> tuple[Path, str]:
    """The path of the input ``name`` (``key`` in the job) and its real path; ValueError if
    it leads out of the job file's folder without ``--allow-input``'s leave."""
    folder = job_folder(source)
    path = folder / name
    real = os.path.realpath(path)
    top = os.path.realpath(folder)
    if _inside(real, top) or any(_inside(real, allowed) for allowed in ALLOWED.get()):
        return path, real
    how = "is outside" if not os.path.islink(path) and real == os.path.abspath(path) \
        else f"leads to {real}, outside"
    raise ValueError(f"{name!r} {how} the job file's folder {top}; expected a file inside "
                     f"it (a job file may not read other files of the machine; "
                     f"--allow-input {real} allows this one)")


def most_bytes(pixels: int) -> int:
    """The largest input file read for a map of at most ``pixels`` pixels: an uncompressed
    image of four 32-bit channels, and a megabyte of header and metadata."""
    return 16 * pixels + (1 << 20)


def read_input(key: str, name: str, source: str | None, limit: int) -> tuple[InputFile, bytes]:
    """The input ``name`` (``key`` in the job), found (:func:`locate`), read whole (a plain
    file of at most ``limit`` bytes) and hashed; ValueError naming what is wrong."""
    path, real = locate(key, name, source)
    return read_at(key, name, real, limit, shown=path)


def read_at(key: str, name: str, real: str, limit: int, shown=None
            ) -> tuple[InputFile, bytes]:
    """The input ``name`` at its real path ``real`` (found and allowed before), read whole
    and hashed (see :func:`read_input`)."""
    path = shown or real
    try:
        fd = os.open(real, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)   # a FIFO must not block
    except FileNotFoundError:
        raise ValueError(f"{name!r}: no such file (looked for {path})") from None
    except OSError as exc:
        raise ValueError(f"{name!r}: cannot be read ({exc.strerror})") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode):              # (before fdopen, which refuses a folder)
        os.close(fd)
        what = "a folder" if stat.S_ISDIR(info.st_mode) else "not a plain file"
        raise ValueError(f"{name!r}: is {what}; expected an image file")
    with os.fdopen(fd, "rb") as fh:
        if info.st_size > limit:
            raise ValueError(f"{name!r}: {info.st_size:,} bytes, more than a map within the "
                             f"map_pixels limit can take ({limit:,}); expected a smaller file "
                             "(raise with --limit map_pixels=N)")
        try:
            data = fh.read(limit + 1)
        except OSError as exc:
            raise ValueError(f"{name!r}: cannot be read ({exc.strerror})") from None
    if len(data) > limit:
        raise ValueError(f"{name!r}: grew past {limit:,} bytes while it was read; expected a "
                         "file that stays as it is")
    return InputFile(key, real, len(data), hashlib.sha256(data).hexdigest()), data


def image_format(name: str, data: bytes) -> str:
    """The format of an image's bytes ('png' or 'exr'), from its first bytes; ValueError
    (naming the file, never echoing its bytes) for anything else."""
    for fmt, (magic, _) in MAGIC.items():
        if data.startswith(magic):
            return fmt
    said = Path(name).suffix.lower() or "no"
    raise ValueError(f"{name!r}: its bytes are neither a PNG's nor an OpenEXR's (whatever "
                     f"its name, {said} suffix); expected a 16-bit PNG or an EXR image")


def header_size(fmt: str, data: bytes) -> tuple[int, int] | None:
    """(width, height) in pixels as an image's header says them, read from its bytes alone
    (a PNG's IHDR; an OpenEXR's first ``dataWindow``), before anything decodes it; None if
    the header is damaged or cut short."""
    if fmt == "png":
        if len(data) < 24 or data[12:16] != b"IHDR":
            return None
        return struct.unpack(">II", data[16:24])
    at = 8                                       # the magic number and the version
    for _ in range(1000):                        # (a header has a few dozen attributes)
        name_end = data.find(b"\0", at, at + 256)
        if name_end < 0:
            return None
        if name_end == at:                       # the header's end, no dataWindow
            return None
        type_end = data.find(b"\0", name_end + 1, name_end + 257)
        if type_end < 0 or type_end + 5 > len(data):
            return None
        (size,) = struct.unpack("<i", data[type_end + 1:type_end + 5])
        value = data[type_end + 5:type_end + 5 + size]
        if size < 0 or len(value) != size:
            return None
        if data[at:name_end] == b"dataWindow" and data[name_end + 1:type_end] == b"box2i" \
                and size == 16:
            x0, y0, x1, y1 = struct.unpack("<iiii", value)
            return (x1 - x0 + 1, y1 - y0 + 1) if x1 >= x0 and y1 >= y0 else None
        at = type_end + 5 + size
    return None


@contextmanager
def in_memory(data: bytes, fmt: str):
    """A path that reads ``data`` (an anonymous file in memory where the system has them,
    else a temporary file named for its format), for a reader that opens paths."""
    if hasattr(os, "memfd_create"):
        fd = os.memfd_create(f"mukade-input.{fmt}", os.MFD_CLOEXEC)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            yield f"/proc/self/fd/{fd}"
        finally:
            os.close(fd)
        return
    import tempfile
    with tempfile.NamedTemporaryFile(suffix=f".{fmt}") as fh:
        fh.write(data)
        fh.flush()
        yield fh.name
