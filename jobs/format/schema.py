"""A small declarative schema for job files: typed keys with ranges, read all at once.

A section of a job is a frozen dataclass whose fields carry a :class:`Spec` in their metadata
(``num``, ``text``, ``flag``, ``numbers``, ``choice``, ``axis``, ``pairs``, ``vary``,
``section``). :func:`read_section` reads a TOML table into such a dataclass, collecting every
problem (unknown key, missing key, wrong type, value out of range) with its key path, the bad
value and what was expected, instead of stopping at the first. The same specs write the key
tables of docs/jobs.md (:mod:`.docs`), so the documentation and the messages say the same.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import unicodedata
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

REQUIRED = object()
#: what a Spec's ``read_into`` returns for a value it reported as wrong
INVALID = object()

#: limits in force while a job is read (name -> largest value); see spec.LIMITS
ACTIVE_LIMITS: ContextVar[dict | None] = ContextVar("mukade_limits", default=None)


def limit(name: str, default: float) -> float:
    return (ACTIVE_LIMITS.get() or {}).get(name, default)


def active_limits() -> dict:
    """The limits in force while a job is read ({} outside :func:`.loader.load_job`)."""
    return dict(ACTIVE_LIMITS.get() or {})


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

    def __len__(self) -> int:
        return len(self.items)


def setting_text(value: Any) -> str:
    """A setting's value in a label or a caption: a number as ``:g`` writes it (0.5, 3), any
    other value (a name such as 'fk') as it is."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return f"{value:g}"
    return str(value)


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
    if isinstance(value, int) and abs(value) >= 10**30:
        return f"an integer of {len(str(abs(value)))} digits"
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


def toml_literal(value: Any) -> str:
    """A value as it is written in a job file (for the docs)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    return repr(value)


@dataclass(frozen=True)
class Spec:
    """How one key is read. ``expect`` says in words what a good value is."""

    doc: str = ""

    def expect(self) -> str:
        raise NotImplementedError

    def read(self, value: Any) -> tuple[Any, str | None]:
        """(converted value, None) or (None, what is wrong)."""
        raise NotImplementedError

    def read_into(self, value: Any, path: str, problems: Problems) -> Any:
        """The converted value, or INVALID after adding each problem (at ``path`` or below)."""
        got, why = self.read(value)
        if why:
            problems.add(path, f"{why}; expected {self.expect()}")
            return INVALID
        return got


def _number(value: float) -> str:
    """A bound in words: whole numbers in full (2147483647), others shortest (0.1, 1e-06)."""
    if float(value).is_integer() and abs(value) < 1e15:
        return str(int(value))
    return f"{value:g}"


def _interval(lo, hi, lo_open, hi_open) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {_number(lo)}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {_number(hi)}"
    return (f" in {'(' if lo_open else '['}{_number(lo)}, {_number(hi)}"
            f"{')' if hi_open else ']'}")


@dataclass(frozen=True)
class Number(Spec):
    """A number (or an integer) in a range; ``limit`` names a raisable upper bound; ``even``
    and ``square`` ask for even or square integers; ``noun`` replaces 'a number' in the words
    (e.g. 'an even number of pixels')."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    unit: str = ""
    limit: str | None = None          # the upper bound is this named, raisable limit
    even: bool = False
    square: bool = False
    noun: str = ""

    @property
    def top(self):
        return limit(self.limit, self.hi) if self.limit else self.hi

    def expect(self) -> str:
        kind = self.noun or ("an integer" if self.integer else "a number")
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
        if self.even and value % 2:
            return None, f"{show(value)} is odd"
        if self.square and int(round(value ** 0.5)) ** 2 != value:
            return None, f"{show(value)} is not a square"
        return (int(value) if self.integer else float(value)), None


@dataclass(frozen=True)
class NumberOrWord(Spec):
    """A number (as :class:`Number` reads it) or one of a few words (``words``)."""

    number: Number = Number()
    words: tuple[str, ...] = ()

    def expect(self) -> str:
        return self.number.expect() + " or " + " or ".join(f"'{w}'" for w in self.words)

    def read(self, value):
        if isinstance(value, str):
            if value in self.words:
                return value, None
            return None, f"{show(value)} is not a valid word{suggest(value, self.words)}"
        return self.number.read(value)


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
        bad = uncarried(value)
        if bad is not None:
            return None, (f"{show(value)} holds {bad}, which not every output can carry "
                          "(markdown, SVG, glTF, the terminal); expected text on one line "
                          "without control characters")
        if self.pattern is not None and not re.fullmatch(self.pattern, value):
            return None, f"{show(value)} is not allowed"
        return value, None


def uncarried(text: str) -> str | None:
    """The first character of ``text`` that some output cannot carry as text, named (a
    control character or line break: a forged row in a markdown table, a file that is not
    XML; a surrogate or noncharacter: not UTF-8 or not XML), or None."""
    for ch in text:
        kind = unicodedata.category(ch)
        code = ord(ch)
        if kind in ("Cc", "Cs", "Zl", "Zp") or 0xFDD0 <= code <= 0xFDEF or code & 0xFFFE == 0xFFFE:
            name = unicodedata.name(ch, "a control character")
            return f"U+{code:04X} ({name.lower()})"
    return None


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


@dataclass(frozen=True)
class Axis(Spec):
    """The values of one sweep axis: an array of numbers, or a table {from, to, step} with
    ``to`` included; at most as many values as the limit ``limit_name`` allows combinations
    (``most`` where no limits are active)."""

    item: Number = Number()
    most: int = 20_000
    limit_name: str = "sweep"

    def expect(self) -> str:
        return (f"an array of numbers, each {self.item.expect()}, or a table "
                "{from = ..., to = ..., step = ...} (to included)")

    def read_into(self, value, path, problems):
        if isinstance(value, dict):
            return self._range(value, path, problems)
        if isinstance(value, list) and value:
            return self._values(value, path, problems)
        what = ("an empty array" if isinstance(value, list) else f"{show(value)} is not an "
                "axis")
        problems.add(path, f"{what}; expected an array of at least one number or a table "
                     "{from = ..., to = ..., step = ...}")
        return INVALID

    def _range(self, value: dict, path: str, problems: Problems):
        """An axis given as {from, to, step}: its values, from ``from`` by ``step`` to ``to``
        (within the limit of values)."""
        unknown_keys(value, ("from", "to", "step"), path, problems)
        got = {}
        for key in ("from", "to", "step"):
            spec = Number(lo=0, lo_open=True) if key == "step" else self.item
            if key not in value:
                problems.add(join(path, key), f"required key is missing; expected "
                             f"{spec.expect()}")
                continue
            v, why = spec.read(value[key])
            if why:
                problems.add(join(path, key), f"{why}; expected {spec.expect()}")
            else:
                got[key] = v
        if len(got) < 3:
            return INVALID
        if got["to"] < got["from"]:
            problems.add(join(path, "to"), f"{got['to']:g} is below from = "
                         f"{got['from']:g}; expected to >= from")
            return INVALID
        steps = (got["to"] - got["from"]) / got["step"]
        most = int(limit(self.limit_name, self.most))
        # (a step so small that the number of steps overflows is over any limit)
        count = int(math.floor(steps + 1e-9)) + 1 if steps < 2.0 ** 53 else math.inf
        if count > most:
            many = "over 2^53" if count == math.inf else f"{count}"
            problems.add(path, f"{many} values is over the limit; expected at "
                         f"most {most} (raise with --limit {self.limit_name}=N)")
            return INVALID
        # a step that does not divide the range exactly must not step past `to` by
        # rounding: a value within the counting slack of `to` is `to`
        values = [round(got["from"] + k * got["step"], 10) for k in range(count)]
        values = [got["to"] if abs(v - got["to"]) <= 1e-9 * max(1.0, abs(got["to"])) else v
                  for v in values]
        for k, v in enumerate(values):
            if v > got["to"]:
                problems.add(path, f"step {got['step']:.12g} from {got['from']:g} makes "
                             f"value {k}, {v:.12g}, pass to = {got['to']:g}; expected a "
                             "step that lands within the range")
                return INVALID
        return tuple(values)

    def _values(self, value: list, path: str, problems: Problems):
        """An axis given as its values: each checked, none twice."""
        out = []
        for i, v in enumerate(value):
            got, why = self.item.read(v)
            if why:
                problems.add(join(path, i), f"{why}; expected {self.item.expect()}")
                return INVALID
            if got in out:
                problems.add(join(path, i), f"{got:g} is already {join(path, out.index(got))}"
                             "; expected each value once (it would be simulated twice)")
                return INVALID
            out.append(got)
        return tuple(out)


@dataclass(frozen=True)
class Pairs(Spec):
    """An array of pairs of numbers, e.g. [[walk, undulation], ...]."""

    item: Number = Number()
    names: str = "[[a, b], ...]"

    def expect(self) -> str:
        return f"an array of pairs {self.names}, each {self.item.expect()}"

    def read_into(self, value, path, problems):
        if not isinstance(value, list) or not value or not all(
                isinstance(p, list) and len(p) == 2 for p in value):
            problems.add(path, f"{show(value)} is not a list of pairs; expected {self.names}")
            return INVALID
        parsed, ok = [], True
        for i, pair in enumerate(value):
            vals = [self.item.read(v) for v in pair]
            bad = [why for _, why in vals if why]
            if bad:
                problems.add(join(path, i), f"{bad[0]}; expected {self.item.expect()}")
                ok = False
            else:
                parsed.append(tuple(v for v, _ in vals))
        return tuple(parsed) if ok else INVALID


@dataclass(frozen=True)
class Vary(Spec):
    """Tables of other sections' keys, each with an array of values to try:
    ``[sweep.vary.gait] cycle_speed = [1.0, 2.0]``. Read as (("gait.cycle_speed", (1.0, 2.0)),
    ...), every value checked by its own key's spec."""

    tables: tuple[tuple[str, type], ...] = ()

    def expect(self) -> str:
        names = [name for name, _ in self.tables]
        listed = " and ".join(names) if len(names) < 3 else (", ".join(names[:-1])
                                                             + f" and {names[-1]}")
        return f"tables {listed}, each key an array of values to try"

    def read_into(self, value, path, problems):
        if not isinstance(value, dict):
            problems.add(path, f"{show(value)} is not a table; expected {self.expect()}")
            return INVALID
        before = len(problems)
        unknown_keys(value, [name for name, _ in self.tables], path, problems)
        out = []
        for table, cls in self.tables:
            where = join(path, table)
            spec = value.get(table, {})
            if not isinstance(spec, dict):
                problems.add(where, f"{show(spec)} is not a table; expected keys of [{table}] "
                             "with arrays of values")
                continue
            known = keys_of(cls)
            for key, values in spec.items():
                at = join(where, key)
                if key not in known:
                    problems.add(at, f"unknown key{suggest(key, known)}; expected one of the "
                                 f"[{table}] keys")
                    continue
                if not isinstance(values, list) or not values:
                    what = ("an empty array" if isinstance(values, list)
                            else f"{show(values)} is not an array")
                    problems.add(at, f"{what}; expected the values to try, e.g. [1.0, 2.0]")
                    continue
                kind: Spec = known[key].metadata["spec"]
                good = [kind.read_into(v, at, problems) for v in values]
                out.append((f"{table}.{key}", tuple(g for g in good if g is not INVALID)))
        return INVALID if len(problems) > before else tuple(out)


@dataclass(frozen=True)
class Section(Spec):
    """A table of another section's keys that overrides the job's own (``[models.gait]``);
    read by :func:`read_section` with the job's section as its base."""

    name: str = ""

    def expect(self) -> str:
        return f"a table of [{self.name}] keys"


def spec(kind: Spec, default: Any = REQUIRED, default_doc: str = ""):
    """A dataclass field read by ``kind``; REQUIRED fields must appear in the job.
    ``default_doc`` says in words what an unset key means where its default is not a value
    (None: 'from quality', 'from a palette')."""
    meta = {"spec": kind, "required": default is REQUIRED, "default_doc": default_doc}
    if default is REQUIRED:
        return field(default=None, metadata=meta)
    return field(default=default, metadata=meta)


def num(default=REQUIRED, *, lo=None, hi=None, lo_open=False, hi_open=False, integer=False,
        unit="", doc="", limit=None, even=False, square=False, noun="", default_doc=""):
    return spec(Number(doc=doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open,
                       integer=integer, unit=unit, limit=limit, even=even, square=square,
                       noun=noun), default, default_doc)


def num_or(default, words, *, doc="", default_doc="", **number):
    return spec(NumberOrWord(doc=doc, number=Number(**number), words=tuple(words)), default,
                default_doc)


def text(default=REQUIRED, *, pattern=None, words="a string", max_length=200, doc="",
         default_doc=""):
    return spec(Text(doc=doc, pattern=pattern, words=words, max_length=max_length), default,
                default_doc)


def choice(default, options, doc=""):
    return spec(Choice(doc=doc, options=tuple(options)), default)


def flag(default, doc=""):
    return spec(Flag(doc=doc), default)


def numbers(default, *, min_items=0, max_items=100, doc="", default_doc="", **item):
    return spec(Numbers(doc=doc, item=Number(**item), min_items=min_items,
                        max_items=max_items), default, default_doc)


def axis(default, *, doc="", default_doc="", **item):
    return spec(Axis(doc=doc, item=Number(**item)), default, default_doc)


def pairs(default, *, names, doc="", default_doc="", **item):
    return spec(Pairs(doc=doc, item=Number(**item), names=names), default, default_doc)


def vary(tables, *, doc="", default_doc=""):
    return spec(Vary(doc=doc, tables=tuple(tables)), (), default_doc)


def section(name, *, doc="", default_doc=""):
    return spec(Section(doc=doc, name=name), None, default_doc)


def keys_of(cls) -> dict[str, dataclasses.Field]:
    return {f.name: f for f in dataclasses.fields(cls) if "spec" in f.metadata}


def read_section(cls, table: Any, path: str, problems: Problems, base=None,
                 bases: dict[str, Any] | None = None):
    """Read ``table`` into dataclass ``cls``; missing keys take ``base``'s values (if given)
    or the defaults. A :class:`Section` key is read over ``bases[key]`` (the job's own
    section; None if that was wrong, so the key is skipped quietly). Returns the instance, or
    None if anything in it was wrong."""
    if table is None:
        table = {}
    if not isinstance(table, dict):
        problems.add(path, f"{show(table)} is not a table; expected a table of keys "
                     f"({', '.join(keys_of(cls))})")
        return None
    known = keys_of(cls)
    unknown_keys(table, set(known), path, problems)
    before = len(problems)
    values, broken = {}, False
    for name, f in known.items():
        kind: Spec = f.metadata["spec"]
        where = join(path, name)
        if isinstance(kind, Section):
            own = (bases or {}).get(name)
            if own is None:
                broken = True
            elif name in table:
                values[name] = read_section(type(own), table[name], where, problems, base=own)
            else:
                values[name] = own
            continue
        if name not in table:
            if base is not None:
                values[name] = getattr(base, name)
            elif f.metadata["required"]:
                problems.add(where, f"required key is missing; expected {kind.expect()}")
            else:
                values[name] = f.default
            continue
        got = kind.read_into(table[name], where, problems)
        if got is not INVALID:
            values[name] = got
    if broken or len(problems) > before:
        return None
    return cls(**values)
