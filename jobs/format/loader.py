"""From a job file (and ``--set`` overrides) to a validated :class:`~.job.Job`.

Every way the input can be wrong ends in one :class:`~mukade.errors.MukadeError` with exit
status 2 that lists each problem on a line of its own: the file, the key path, the bad value
and what is expected.
"""

from __future__ import annotations

import datetime
import os
import re
import stat
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mukade.errors import bad_input

from .inputs import allowing
from .job import Job, merged_stills, validate
from .schema import ACTIVE_LIMITS, join, suggest
from .spec import LIMITS

#: the bundled jobs: ``mukade.jobs``' own folders of TOML files (paper/ ...)
BUNDLED = Path(__file__).resolve().parent.parent
#: the order ``mukade list`` shows the bundled folders in: the thesis' jobs first
FOLDERS = ("paper", "science", "examples")


def bundled_jobs() -> list[tuple[str, Path]]:
    """(name, path) of every bundled job, e.g. ('paper/verification1', .../paper/...toml):
    the thesis' jobs first, then the science, then the examples, each folder by name."""
    def order(p: Path):
        folder = p.relative_to(BUNDLED).parts[0]
        return (FOLDERS.index(folder) if folder in FOLDERS else len(FOLDERS), p.as_posix())
    return [(p.relative_to(BUNDLED).with_suffix("").as_posix(), p)
            for p in sorted(BUNDLED.rglob("*.toml"), key=order)]


#: the job-file name that means "read the job from standard input"
STDIN = "-"


def resolve_job_path(text: str) -> Path:
    """A job file's path; a bundled job may also be named as ``mukade list`` shows it
    (paper/verification1, or jobs/paper/verification1.toml); ``-`` alone is standard input
    (``./-`` is the file named ``-``). A file of the name comes first, then a bundled job: a
    folder of the name (an earlier run's output, say) does not hide the bundled job."""
    path = Path(text)
    if text == STDIN:
        return path
    if str(path) == STDIN:                   # ./- : Path() would make it "-" again
        return path.absolute()
    if path.is_file():
        return path
    name = text.removesuffix(".toml").removeprefix("jobs/")
    candidate = BUNDLED / f"{name}.toml"
    return candidate if candidate.is_file() else path


_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)((?:\[\d+\])*)")


def parse_key_path(text: str) -> list[str | int] | None:
    """``models[0].walk`` or ``models.0.walk`` -> ['models', 0, 'walk']; None if malformed."""
    tokens: list[str | int] = []
    for part in text.split("."):
        if part.isdigit() and tokens:
            tokens.append(int(part))
            continue
        match = _PART.fullmatch(part)
        if not match:
            return None
        tokens.append(match.group(1))
        tokens.extend(int(i) for i in re.findall(r"\d+", match.group(2)))
    return tokens or None


def show_path(tokens: Sequence[str | int]) -> str:
    path = ""
    for t in tokens:
        path = join(path, t)
    return path


def parse_value(text: str) -> Any:
    """A ``--set`` value: any TOML value (2, 0.5, true, "x", [5, 10]), else the bare text.
    A ValueError for a value that is not one line, or that TOML cannot hold (an integer of
    thousands of digits, arrays nested thousands deep)."""
    if "\n" in text or "\r" in text:
        raise ValueError("the value holds a line break; expected one line")
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    except ValueError as exc:
        raise ValueError(f"{_digits(exc)}; expected numbers of at most a few dozen "
                         "digits") from None
    except RecursionError:
        raise ValueError("nested too deeply; expected a value a few levels deep") from None


class Overrides(dict):
    """{key path set by ``--set``: the value's text as given}; ``created``: the tables that
    ``--set`` made because the job had no such table."""

    def __init__(self):
        super().__init__()
        self.created: set[str] = set()

    def caused(self, path: str, message: str = "") -> bool:
        """Whether a problem at key ``path`` (saying ``message``) comes from a ``--set``: at or
        inside a key it set or a table it made, at the array whose element it replaced, or at
        a table holding a key it set that the message names (``job``: "duration 3600 s at 120
        fps is ... frames", after --set job.duration=3600)."""
        words = set(re.findall(r"[a-z_]+", message))
        return any(_nested(path, c) for c in self.created) or any(
            _nested(path, q) or re.fullmatch(re.escape(path) + r"\[\d+\]", q)
            or (_nested(q, path) and q.rsplit(".", 1)[-1] in words) for q in self)


def apply_overrides(raw: dict, overrides: Sequence[str]) -> tuple[list[str], Overrides]:
    """Apply ``key.path=value`` overrides to ``raw`` in place (a refused one changes nothing).

    Returns (problems, the key paths set with their texts)."""
    problems, paths = [], Overrides()
    for item in overrides:
        key, sep, value = item.partition("=")
        tokens = parse_key_path(key.strip())
        if not sep or tokens is None:
            problems.append(f"--set {item!r}: expected key.path=value, e.g. job.duration=2 or "
                            "models[0].walk=0.5")
            continue
        try:
            parsed = parse_value(value.strip())
        except ValueError as exc:
            problems.append(f"--set {show_path(tokens)}: {exc}")
            continue
        made: list[tuple[dict, str, str]] = []     # tables made on the way: parent, key, path
        why = _walk_and_put(raw, tokens, parsed, made)
        if why:
            problems.append(f"--set {item!r}: {why}")
            for parent, token, _ in reversed(made):
                parent.pop(token, None)
            continue
        paths.created.update(path for _, _, path in made)
        paths[show_path(tokens)] = value.strip()
    return problems, paths


def _walk_and_put(raw: dict, tokens: list, value: Any, made: list) -> str | None:
    """Set ``raw`` at ``tokens`` to ``value``, making the tables on the way (listed in
    ``made``); the reason if it cannot be set."""
    node: Any = raw
    for depth, token in enumerate(tokens[:-1]):
        here = show_path(tokens[:depth + 1])
        nxt = tokens[depth + 1]
        if isinstance(token, int):
            if not isinstance(node, list):
                return (f"{show_path(tokens[:depth])} is not an array; expected an index only "
                        "after an array of tables (models[N].key)")
            if token >= len(node):
                return (f"there is no {here} (the job has {len(node)}); expected an index below "
                        f"{len(node)}")
            node = node[token]
            continue
        if not isinstance(node, dict):
            return f"{show_path(tokens[:depth])} is not a table"
        if token not in node:
            if isinstance(nxt, int):
                return (f"there is no {here}{show_path([nxt])} (the job has no {here}); "
                        "expected an index into an array that the job has")
            node[token] = {}
            made.append((node, token, here))
        node = node[token]
    last = tokens[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or last >= len(node):
            return f"there is no {show_path(tokens)}"
    elif not isinstance(node, dict):
        return f"{show_path(tokens[:-1])} is not a table"
    node[last] = value
    return None


def _as_text(raw: dict, problems, paths: Overrides) -> bool:
    """Where a ``--set`` value that TOML reads as a number, a date, a time or a boolean
    (``job.name=123``) is refused for not being a string, put in its text as given. Whether
    any was."""
    again = False
    for p in problems.items:
        if p.path not in paths or "is not a string" not in p.message:
            continue
        *above, last = parse_key_path(p.path)
        node = raw
        for token in above:
            node = node[token]
        scalar = isinstance(node[last], int | float | datetime.date | datetime.time)
        if scalar and repr(parse_value(paths[p.path])) == repr(node[last]):   # not set again
            node[last] = paths[p.path]
            again = True
    return again


def _read_bounded(path: Path) -> bytes:
    """The bytes of a job file: a regular file (not a FIFO, a device or a folder) of at most
    the ``job_bytes`` limit, or as much of standard input; never more is read."""
    most = int((ACTIVE_LIMITS.get() or LIMITS)["job_bytes"])
    over = (f"{path}: over {most:,} bytes, the limit for a job file; expected a job file that "
            "size or smaller (raise with --limit job_bytes=N)")
    if str(path) == STDIN:
        data = sys.stdin.buffer.read(most + 1)
        if len(data) > most:
            raise bad_input([over])
        if not data.strip():
            raise bad_input([f"{path}: standard input is empty (or closed); expected a TOML "
                             "job on it (mukade run - < my_job.toml)"])
        return data
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)   # a FIFO must not block the open
    except FileNotFoundError:
        raise bad_input([f"{path}: no such file; expected a TOML job file "
                         "(see `mukade list` for the bundled ones)"]) from None
    except IsADirectoryError:
        raise bad_input([f"{path}: is a folder; expected a TOML job file"]) from None
    except OSError as exc:
        raise bad_input([f"{path}: cannot be read ({exc.strerror})"]) from None
    info = os.fstat(fd)
    if stat.S_ISDIR(info.st_mode):       # before fdopen, which refuses a folder on its own
        os.close(fd)
        raise bad_input([f"{path}: is a folder; expected a TOML job file"])
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(info.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device"
                    if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else
                    "a socket" if stat.S_ISSOCK(info.st_mode) else "not a regular file")
            raise bad_input([f"{path}: is {kind}; expected a regular TOML file (a job on a "
                             "pipe can be given as - on standard input)"])
        if info.st_size > most:
            raise bad_input([over])
        try:
            data = fh.read(most + 1)
        except OSError as exc:
            raise bad_input([f"{path}: cannot be read ({exc.strerror})"]) from None
    if len(data) > most:
        raise bad_input([over])
    return data


def _digits(exc: ValueError) -> str:
    """Python's words for an integer too long to convert, as a user would put them."""
    text = str(exc)
    found = re.search(r"\((\d+) digits\).*value has (\d+) digits", text)
    if found:
        return f"an integer of {found.group(2)} digits (at most {found.group(1)} can be read)"
    return text


def parse_toml(text: str, where: str) -> dict:
    """Parse TOML text; a bad-input MukadeError (one line) for any way it can fail."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise bad_input([f"{where}: not valid TOML: {exc}"]) from None
    except ValueError as exc:          # an integer of thousands of digits
        raise bad_input([f"{where}: not a usable TOML file: {_digits(exc)}; expected numbers "
                         "of at most a few dozen digits"]) from None
    except RecursionError:
        raise bad_input([f"{where}: arrays or tables nested too deeply; expected a job file "
                         "(a few levels deep)"]) from None


def read_toml(path: Path) -> dict:
    """Parse a job file (``-``: standard input); a bad-input MukadeError (one line) if it
    cannot be read, decoded or parsed."""
    data = _read_bounded(path)
    if data.startswith(b"\xef\xbb\xbf"):      # a UTF-8 byte-order mark, as some editors write
        data = data[3:]
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise bad_input([f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                            f"{exc.start}); expected a UTF-8 TOML file"]) from None
    return parse_toml(text, str(path))


def parse_limits(items: Sequence[str]) -> dict[str, int]:
    """``--limit NAME=N`` values; a bad-input MukadeError if a name or a value is wrong."""
    limits, bad = {}, []
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if name not in LIMITS:
            bad.append(f"--limit {item!r}: unknown limit{suggest(name, LIMITS)}; expected one of "
                       f"{', '.join(sorted(LIMITS))}")
            continue
        try:
            number = int(value)
        except ValueError:
            number = 0
        if not sep or number < 1:
            bad.append(f"--limit {item!r}: expected {name}=N with N a whole number >= 1")
            continue
        limits[name] = number
    if bad:
        raise bad_input(bad)
    return limits


def _nested(inner: str, outer: str) -> bool:
    """Whether key path ``inner`` is ``outer`` or lies within it."""
    return inner == outer or inner.startswith((outer + ".", outer + "["))


def _touches(paths: Sequence[str], key: str) -> bool:
    """Whether one of the override ``paths`` sets ``key``, a table that holds it, or a key
    within it."""
    return any(_nested(key, q) or _nested(q, key) for q in paths)


def _drop_late_stills(raw: dict, paths: Sequence[str], warn, source: str) -> None:
    """A run shortened by ``--set`` (job.duration) keeps the job file's stills that are within
    it and drops the others, each with a warning; stills set by ``--set`` are left to the
    validator, as are stills after the end of the job file's own duration."""
    if not _touches(paths, "job.duration") or _touches(paths, "stills.times"):
        return
    duration = raw.get("job", {}).get("duration") if isinstance(raw.get("job"), dict) else None
    stills = raw.get("stills")
    times = stills.get("times") if isinstance(stills, dict) else None
    if (not isinstance(duration, int | float) or isinstance(duration, bool)
            or not isinstance(times, list)):
        return
    kept = []
    for i, t in enumerate(times):
        if isinstance(t, int | float) and not isinstance(t, bool) and t > duration:
            warn(f"{source}: stills.times[{i}]: {t:g} s is after the end of the run shortened "
                 f"by --set job.duration={duration:g}; that still is left out")
        else:
            kept.append(t)
    stills["times"] = kept


def load_job(path: str | Path, overrides: Sequence[str] = (),
             limits: dict[str, int] | None = None, stills: bool = True, warn=None,
             allow_inputs: Sequence[str | Path] = ()) -> Job:
    """Read, override and validate a job file; a bad-input MukadeError lists every problem.

    limits : raised limits ({name: value}, see spec.LIMITS).
    allow_inputs : files (or folders of them) outside the job file's folder that the job may
    read (``--allow-input``; :mod:`.inputs`).
    stills : False for a command that makes no pictures: the job's ``[stills]`` is ignored.
    warn : called with each warning (a line that names the file; default: printed to
    standard error)."""
    path = Path(path)
    warn = warn or (lambda line: print(f"warning: {line}", file=sys.stderr))
    token = ACTIVE_LIMITS.set({**LIMITS, **(limits or {})})
    warnings: list[str] = []               # said only for a job that is valid
    try:
        raw = read_toml(path)
        bad, paths = apply_overrides(raw, overrides)
        if not stills:
            raw.pop("stills", None)
        else:
            _drop_late_stills(raw, paths, warnings.append, str(path))
        try:
            with allowing(allow_inputs):
                job, problems = validate(raw, source=str(path))
                if _as_text(raw, problems, paths):
                    job, problems = validate(raw, source=str(path))
        except RecursionError:
            raise bad_input([f"{path}: a value nested too deeply; expected a job file (a few "
                             "levels deep)"]) from None
    finally:
        ACTIVE_LIMITS.reset(token)
    lines = [f"{path}: {line}" for line in bad]
    for p in problems.items:
        note = " (set with --set)" if paths.caused(p.path, p.message) else ""
        lines.append(f"{path}: {p}{note}")
    if lines:
        raise bad_input(lines)
    if stills:
        warnings += [f"{path}: {line}" for line in merged_stills(job)]
    for line in warnings:
        warn(line)
    return job
