"""A small declarative schema for job files: typed fields with ranges, read all at once.

A section of a job is a frozen dataclass whose fields carry a :class:`Spec` in their metadata
(``num``, ``text``, ``flag``, ``numbers``, ``choice``). :func:`read_section` reads a TOML table
into such a dataclass, collecting every problem (unknown key, missing key, wrong type, value out
of range) with its key path, the bad value and what was expected, instead of stopping at the
first.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

REQUIRED = object()

#: limits in force while a job is read (name -> largest value); see jobs.job.LIMITS
ACTIVE_LIMITS: ContextVar[dict] = ContextVar("mukade_limits", default={})


def limit(name: str, default: float) -> float:
    return ACTIVE_LIMITS.get().get(name, default)


@dataclass(frozen=True)
class JobError:
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}" if self.path else self.message


class Problems:
    """Collects :class:`JobError` entries while a job is read."""

    def __init__(self):
        self.items: list[JobError] = []

    def add(self, path: str, message: str) -> None:
        self.items.append(JobError(path, message))

    def __bool__(self) -> bool:
        return bool(self.items)


def show(value: Any) -> str:
    """A bad value as the user wrote it, with its TOML type where that helps."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = value if len(value) <= 40 else value[:37] + "..."
        return f"{text!r} (a string)"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def suggest(key: str, known) -> str:
    known = list(known)
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
    if not close:
        close = [k for k in known if key and k.startswith(key)][:1] if \
            sum(k.startswith(key) for k in known) == 1 else []
    return f"; did you mean '{close[0]}'?" if close else ""


def unknown_keys(table: dict, known, path: str, problems: Problems) -> None:
    for key in table:
        if key not in known:
            allowed = ", ".join(sorted(known))
            problems.add(join(path, key), f"unknown key{suggest(key, known)} "
                         f"(expected one of: {allowed})")


@dataclass(frozen=True)
class Spec:
    """How one key is read. ``expect`` says in words what a good value is."""

    doc: str = ""

    def expect(self) -> str:
        raise NotImplementedError

    def read(self, value: Any) -> tuple[Any, str | None]:
        """(converted value, None) or (None, what is wrong)."""
        raise NotImplementedError


def _interval(lo, hi, lo_open, hi_open) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


@dataclass(frozen=True)
class Number(Spec):
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    unit: str = ""
    limit: str | None = None          # the upper bound is this named, raisable limit

    @property
    def top(self):
        return limit(self.limit, self.hi) if self.limit else self.hi

    def expect(self) -> str:
        kind = "an integer" if self.integer else "a number"
        unit = f" ({self.unit})" if self.unit else ""
        raise_hint = f"; raise with --limit {self.limit}=N" if self.limit else ""
        return (f"{kind}{_interval(self.lo, self.top, self.lo_open, self.hi_open)}{unit}"
                f"{raise_hint}")

    def read(self, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return None, f"{show(value)} is not {'an integer' if self.integer else 'a number'}"
        if self.integer and not isinstance(value, int):
            return None, f"{show(value)} is not an integer"
        if isinstance(value, float) and not math.isfinite(value):
            return None, f"{show(value)} is not a finite number"
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            return None, f"{show(value)} is out of range"
        top = self.top
        if top is not None and (value > top or (self.hi_open and value == top)):
            return None, (f"{show(value)} is over the limit" if self.limit
                          else f"{show(value)} is out of range")
        return (int(value) if self.integer else float(value)), None


@dataclass(frozen=True)
class Text(Spec):
    pattern: str | None = None
    words: str = "a string"
    max_length: int = 200

    def expect(self) -> str:
        return self.words

    def read(self, value):
        if not isinstance(value, str):
            return None, f"{show(value)} is not a string"
        if len(value) > self.max_length:
            return None, f"{show(value)} is longer than {self.max_length} characters"
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            return None, f"{show(value)} is not allowed"
        return value, None


@dataclass(frozen=True)
class Choice(Spec):
    options: tuple[str, ...] = ()

    def expect(self) -> str:
        return "one of " + ", ".join(f"'{o}'" for o in self.options)

    def read(self, value):
        if not isinstance(value, str) or value not in self.options:
            hint = suggest(value, self.options) if isinstance(value, str) else ""
            return None, f"{show(value)} is not a valid choice{hint}"
        return value, None


@dataclass(frozen=True)
class Flag(Spec):
    def expect(self) -> str:
        return "true or false"

    def read(self, value):
        if not isinstance(value, bool):
            return None, f"{show(value)} is not true or false"
        return value, None


@dataclass(frozen=True)
class Numbers(Spec):
    item: Number = Number()
    min_items: int = 0
    max_items: int = 100

    def expect(self) -> str:
        return f"an array of {self.min_items} to {self.max_items} items, each {self.item.expect()}"

    def read(self, value):
        if not isinstance(value, list):
            return None, f"{show(value)} is not an array"
        if not self.min_items <= len(value) <= self.max_items:
            return None, f"an array of {len(value)} items is the wrong length"
        out = []
        for i, v in enumerate(value):
            got, why = self.item.read(v)
            if why:
                return None, f"item {i}: {why}"
            out.append(got)
        return tuple(out), None


def spec(kind: Spec, default: Any = REQUIRED):
    """A dataclass field read by ``kind``; REQUIRED fields must appear in the job."""
    meta = {"spec": kind, "required": default is REQUIRED}
    if default is REQUIRED:
        return field(default=None, metadata=meta)
    return field(default=default, metadata=meta)


def num(default=REQUIRED, *, lo=None, hi=None, lo_open=False, hi_open=False, integer=False,
        unit="", doc="", limit=None):
    return spec(Number(doc=doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                       integer=integer, unit=unit, limit=limit), default)


def text(default=REQUIRED, *, pattern=None, words="a string", max_length=200, doc=""):
    return spec(Text(doc=doc, pattern=pattern, words=words, max_length=max_length), default)


def choice(default, options, doc=""):
    return spec(Choice(doc=doc, options=tuple(options)), default)


def flag(default, doc=""):
    return spec(Flag(doc=doc), default)


def numbers(default, *, min_items=0, max_items=100, doc="", **item):
    return spec(Numbers(doc=doc, item=Number(**item), min_items=min_items,
                        max_items=max_items), default)


def keys_of(cls) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls) if "spec" in f.metadata}


def read_section(cls, table: Any, path: str, problems: Problems, base=None,
                 allow_extra: tuple[str, ...] = ()):
    """Read ``table`` into dataclass ``cls``; missing keys take ``base``'s values (if given)
    or the defaults. Returns the instance, or None if anything in it was wrong."""
    if table is None:
        table = {}
    if not isinstance(table, dict):
        problems.add(path, f"{show(table)} is not a table; expected a table of keys "
                     f"({', '.join(keys_of(cls))})")
        return None
    known = keys_of(cls)
    unknown_keys(table, set(known) | set(allow_extra), path, problems)
    before = len(problems.items)
    values = {}
    for name, f in known.items():
        kind: Spec = f.metadata["spec"]
        where = join(path, name)
        if name not in table:
            if base is not None:
                values[name] = getattr(base, name)
            elif f.metadata["required"]:
                problems.add(where, f"required key is missing; expected {kind.expect()}")
            else:
                values[name] = f.default
            continue
        got, why = kind.read(table[name])
        if why:
            problems.add(where, f"{why}; expected {kind.expect()}")
        else:
            values[name] = got
    if len(problems.items) > before:
        return None
    return cls(**values)
