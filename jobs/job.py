"""The job: every setting of a run, validated up front into one typed, frozen object.

The key names, defaults, ranges and documentation of the job file format live here and only
here (docs/jobs.md describes them; a test checks that it mentions every key).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from render.backend import AUTO, VARIANTS
from render.video import X264_PRESETS
from sim.model import Dimensions, GaitSettings, IKSettings, ModelSpec

from .schema import (Number, Problems, choice, flag, join, keys_of, limit, num, numbers,
                     read_section, show, suggest, text, unknown_keys)

SAFE_NAME = r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}"
SAFE_NAME_WORDS = "a name of 1 to 64 letters, digits, '.', '_' or '-' that starts with a letter or digit"
LABEL = r"[A-Za-z0-9][A-Za-z0-9 ._+-]{0,15}"

#: limits that keep a job from exhausting memory or disk; each can be raised explicitly
#: (``--limit NAME=N`` on the command line)
LIMITS = {"models": 16, "segments": 200, "frames": 100_000, "width": 7680, "height": 4320,
          "sweep": 20_000}


def current(name: str) -> int:
    return int(limit(name, LIMITS[name]))


@dataclass(frozen=True)
class JobInfo:
    name: str = text(pattern=SAFE_NAME, words=SAFE_NAME_WORDS,
                     doc="names the output folder, output/<name>/")
    title: str = text("", max_length=120, doc="a caption for tables and figures")
    duration: float = num(10.0, lo=0, hi=3600, lo_open=True, unit="seconds",
                          doc="length of the run")
    fps: int = num(30, lo=1, hi=240, integer=True, doc="samples (frames) per second")

    @property
    def frames(self) -> int:
        """Frames of the run: the half-open range [0, frames); the trajectory adds the end
        state at t = duration as one more sample."""
        return int(round(self.duration * self.fps))


@dataclass(frozen=True)
class Gait:
    cycle_speed: float = num(2.0, lo=0, hi=50, lo_open=True, unit="1/s",
                             doc="C in theta = C T pi (eq. 3.1); the period is 2 / C seconds")
    undulation_max_deg: float = num(90.0, lo=0, hi=180, hi_open=True, unit="degrees",
                                    doc="heading amplitude Phi1 at undulation weight 1")
    swing_height: float = num(0.2, lo=0, hi=5, unit="m", doc="highest lift of a swinging foot")

    def settings(self) -> GaitSettings:
        return GaitSettings(cycle_speed=self.cycle_speed,
                            undulation_max=math.radians(self.undulation_max_deg),
                            swing_height=self.swing_height)


_D = Dimensions()


@dataclass(frozen=True)
class Body:
    segments: int = num(_D.segments, lo=1, hi=LIMITS["segments"], limit="segments", integer=True,
                        doc="leg-bearing segments N, the head segment first")
    segment_spacing: float = num(_D.segment_spacing, lo=0, hi=10, lo_open=True, unit="m",
                                 doc="distance between neighbouring segment centres along the path")
    segment_length: float = num(_D.segment_length, lo=0, hi=10, lo_open=True, unit="m",
                                doc="length of a segment's body")
    segment_width: float = num(_D.segment_width, lo=0, hi=10, lo_open=True, unit="m",
                               doc="width of a segment's body")
    hip_offset: float = num(_D.hip_offset, lo=0, hi=10, unit="m",
                            doc="lateral distance from a segment's centre to each hip")
    leg_reach: float = num(_D.leg_reach, lo=0, hi=10, lo_open=True, unit="m",
                           doc="horizontal hip-to-foot distance, the thesis' leg length l")
    body_height: float = num(_D.body_height, lo=0, hi=10, lo_open=True, unit="m",
                             doc="height of the segment centres and hips")
    coxa_length: float = num(_D.coxa_length, lo=0, hi=10, unit="m", doc="bone of L0 (yaw)")
    femur_length: float = num(_D.femur_length, lo=0, hi=10, lo_open=True, unit="m",
                              doc="bone of L1 (pitch)")
    tibia_length: float = num(_D.tibia_length, lo=0, hi=10, lo_open=True, unit="m",
                              doc="bone of L2 (pitch), ends at the foot tip")

    def dimensions(self) -> Dimensions:
        return Dimensions(**asdict(self))


@dataclass(frozen=True)
class IK:
    iterations: int = num(64, lo=1, hi=10_000, integer=True, doc="most CCD sweeps per leg and sample")
    tolerance: float = num(1e-6, lo=0, hi=0.1, lo_open=True, unit="m",
                           doc="a leg is solved when its tip is this close to the target")


@dataclass(frozen=True)
class Lanes:
    spacing: float = num(7.0, lo=0, hi=1000, lo_open=True, unit="m",
                         doc="distance between neighbouring lanes (models side by side along x)")


QUALITY = {"draft": (480, 270, 1), "preview": (960, 540, 9), "final": (1920, 1080, 16)}
VARIANT_CHOICES = (AUTO,) + VARIANTS


@dataclass(frozen=True)
class Render:
    quality: str = choice("preview", tuple(QUALITY),
                          doc="draft 480x270 at 1 spp, preview 960x540 at 9, final 1920x1080 at 16")
    width: int | None = num(None, lo=16, hi=LIMITS["width"], limit="width", integer=True,
                            doc="image width in pixels (even); default from quality")
    height: int | None = num(None, lo=16, hi=LIMITS["height"], limit="height", integer=True,
                             doc="image height in pixels (even); default from quality")
    spp: int | None = num(None, lo=1, hi=4096, integer=True,
                          doc="samples per pixel, a square (1, 4, 9, 16 ...); default from quality")
    variant: str = choice("auto", VARIANT_CHOICES,
                          doc="Mitsuba variant; auto takes cuda_ad_rgb, llvm_ad_rgb, scalar_rgb "
                          "in that order, whichever works")
    seed: int = num(0, lo=0, hi=2**31 - 1, integer=True,
                    doc="frame f is rendered with seed + f")
    frames: bool = flag(True, doc="keep every display frame as frames/frame_NNNNN.png")
    keep_exr: bool = flag(False, doc="also keep the linear renders as raw/frame_NNNNN.exr")
    labels: bool = flag(True, doc="draw lane labels, distances, time and line distances")

    def resolved(self) -> tuple[int, int, int]:
        w, h, spp = QUALITY[self.quality]
        return (self.width or w, self.height or h, self.spp or spp)


@dataclass(frozen=True)
class CameraSettings:
    mode: str = choice("follow", ("follow", "fixed"),
                       doc="follow: the view moves with the pack; fixed: the whole stretch")
    tilt_deg: float = num(20.0, lo=0, hi=60, unit="degrees",
                          doc="0 looks straight down; more tilts the view back along the track")
    fov_deg: float = num(40.0, lo=5, hi=120, unit="degrees", doc="horizontal field of view")


@dataclass(frozen=True)
class Stills:
    times: tuple = numbers((), max_items=50, lo=0, hi=3600, unit="seconds",
                           doc="times of the stills (each within the run), e.g. [5, 10]")
    figure: bool = flag(True, doc="put the stills side by side in figure.png")
    contact_sheet: int = num(12, lo=0, hi=100, integer=True,
                             doc="evenly spaced frames in contact_sheet.png (0: none)")


@dataclass(frozen=True)
class Video:
    enabled: bool = flag(True, doc="write video.mp4 (H.264, yuv420p)")
    crf: int = num(20, lo=0, hi=51, integer=True, doc="x264 quality, lower is better")
    preset: str = choice("veryfast", X264_PRESETS, doc="x264 speed preset")


@dataclass(frozen=True)
class ModelEntry:
    label: str = text(pattern=LABEL, max_length=16,
                      words="a label of 1 to 16 letters, digits, spaces or '._+-'",
                      doc="shown on the lane and in the tables")
    walk: float = num(lo=0, hi=1, doc="walk weight (leg sweep); alpha = walk")
    undulation: float = num(lo=0, hi=1,
                            doc="undulation weight; Phi1 = undulation * undulation_max_deg")
    paper_distance: float = num(math.nan, lo=0, hi=1e6, unit="m",
                                doc="the thesis' reported distance, shown beside ours")
    colour: str | None = text(None, pattern=r"#[0-9A-Fa-f]{6}", words="a colour '#rrggbb'",
                              doc="the model's colour in pictures; default from a palette")
    gait: Gait | None = None
    body: Body | None = None


MODEL_TABLES = ("gait", "body")
SWEEP_KEYS = ("walk", "undulation", "points", "vary", "best")


@dataclass(frozen=True)
class Sweep:
    """A sweep: many models simulated (not drawn side by side), one per combination.

    grid : walk x undulation values (both axes given), or
    points : explicit (walk, undulation) pairs;
    vary : further model settings and their values, e.g. (("gait.cycle_speed", (1.0, 2.0)),);
    best : how many of the fastest mixes ``mukade run`` renders side by side (0: none).
    """

    walk: tuple[float, ...]
    undulation: tuple[float, ...]
    points: tuple[tuple[float, float], ...]
    vary: tuple[tuple[str, tuple], ...]
    best: int

    def mixes(self) -> list[tuple[float, float]]:
        if self.points:
            return list(self.points)
        return [(w, u) for w in self.walk for u in self.undulation]

    def variations(self) -> list[dict[str, Any]]:
        """Every combination of the ``vary`` settings ({path: value}); [{}] if none."""
        combos: list[dict[str, Any]] = [{}]
        for path, values in self.vary:
            combos = [dict(c, **{path: v}) for c in combos for v in values]
        return combos

    @property
    def count(self) -> int:
        return len(self.mixes()) * len(self.variations())


@dataclass(frozen=True)
class Job:
    job: JobInfo
    gait: Gait
    body: Body
    ik: IK
    lanes: Lanes
    render: Render
    camera: CameraSettings
    stills: Stills
    video: Video
    models: tuple[ModelEntry, ...]
    sweep: Sweep | None = None
    source: str | None = None

    @property
    def name(self) -> str:
        return self.job.name

    def model_specs(self, entries=None) -> list[ModelSpec]:
        """The simulator's view of the models (default: the job's [[models]]).

        Lane centres run along x, the first model at the largest x: seen from above with the
        travel direction pointing down the picture, the models read left to right A, B, C..."""
        entries = self.models if entries is None else entries
        ik = IKSettings(iterations=self.ik.iterations, tolerance=self.ik.tolerance)
        centre = (len(entries) - 1) / 2.0
        return [ModelSpec(label=m.label, walk=m.walk, undulation=m.undulation,
                          lane_x=(centre - i) * self.lanes.spacing, gait=m.gait.settings(),
                          dims=m.body.dimensions(), ik=ik)
                for i, m in enumerate(entries)]

    def sweep_models(self) -> list[ModelEntry]:
        """One model per combination of the sweep, in the order of the sweep's table."""
        out = []
        for variation in self.sweep.variations():
            gait, body = self.gait, self.body
            for path, value in variation.items():
                table, key = path.split(".")
                if table == "gait":
                    gait = replace(gait, **{key: value})
                else:
                    body = replace(body, **{key: value})
            suffix = "".join(f" {p.split('.')[1]}={v:g}" for p, v in variation.items())
            for w, u in self.sweep.mixes():
                out.append(ModelEntry(label=f"w{w:g} u{u:g}{suffix}", walk=w, undulation=u,
                                      gait=gait, body=body))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The resolved job (every default filled in, per-model settings merged)."""
        def clean(value):
            if isinstance(value, float) and math.isnan(value):
                return None
            if isinstance(value, dict):
                return {k: clean(v) for k, v in value.items()}
            if isinstance(value, (list, tuple)):
                return [clean(v) for v in value]
            return value
        out = {f.name: asdict(getattr(self, f.name)) for f in fields(self)
               if f.name not in ("models", "source", "sweep")}
        out["models"] = [asdict(m) for m in self.models]
        if self.sweep is not None:
            out["sweep"] = asdict(self.sweep)
        return clean(out)


SECTIONS = {"job": JobInfo, "gait": Gait, "body": Body, "ik": IK, "lanes": Lanes,
            "render": Render, "camera": CameraSettings, "stills": Stills, "video": Video}
TOP_LEVEL = tuple(SECTIONS) + ("models", "sweep")


def validate(raw: dict, source: str | None = None) -> tuple[Job | None, Problems]:
    """Validate a parsed job file. Returns (job, problems); job is None if there are any."""
    problems = Problems()
    unknown_keys(raw, TOP_LEVEL, "", problems)
    if "job" not in raw:
        problems.add("job", "required table is missing; expected [job] with at least a name")
    sections = {key: read_section(cls, raw.get(key), key, problems)
                if key in raw or key != "job" else None
                for key, cls in SECTIONS.items()}
    sweep = None
    if "sweep" in raw:
        sweep = _read_sweep(raw["sweep"], sections, problems)
        models = ()
        if "models" in raw:
            problems.add("models", "a sweep job makes its own models; expected no [[models]] "
                         "beside [sweep] (remove one of them)")
    else:
        models = _read_models(raw.get("models"), sections, problems)
    if problems:
        return None, problems
    job = Job(models=models, sweep=sweep, source=source, **sections)
    _cross_checks(job, problems)
    return (None if problems else job), problems


def _read_models(items, sections, problems: Problems) -> tuple[ModelEntry, ...]:
    if items is None:
        problems.add("models", "required array of tables is missing; expected at least one "
                     "[[models]] with label, walk and undulation")
        return ()
    if not isinstance(items, list) or not all(isinstance(m, dict) for m in items):
        problems.add("models", f"{show(items)} is not an array of tables; expected [[models]] "
                     "entries")
        return ()
    if not items:
        problems.add("models", "no models; expected at least one [[models]] entry")
        return ()
    if len(items) > current("models"):
        problems.add("models", f"{len(items)} models is over the limit; expected at most "
                     f"{current('models')} (raise with --limit models=N)")
    out = []
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        path = join("models", i)
        entry = read_section(ModelEntry, {k: v for k, v in item.items() if k not in MODEL_TABLES},
                             path, problems, allow_extra=MODEL_TABLES)
        merged = {}
        for key, cls in (("gait", Gait), ("body", Body)):
            base = sections.get(key)
            if key in item:
                merged[key] = (read_section(cls, item[key], join(path, key), problems, base=base)
                               if base is not None else None)
            else:
                merged[key] = base
        if entry is None or any(v is None for v in merged.values()):
            continue
        if entry.label in seen:
            problems.add(join(path, "label"), f"{show(entry.label)} is already the label of "
                         f"models[{seen[entry.label]}]; expected labels that differ")
            continue
        seen[entry.label] = i
        out.append(replace(entry, **merged))
    return tuple(out)


def _read_axis(value, path: str, problems: Problems, lo=None, hi=None) -> tuple | None:
    """An axis: an array of numbers, or a table {from, to, step} (``to`` included)."""
    item = Number(lo=lo, hi=hi)
    if isinstance(value, dict):
        unknown_keys(value, ("from", "to", "step"), path, problems)
        got = {}
        for key in ("from", "to", "step"):
            if key not in value:
                problems.add(join(path, key), f"required key is missing; expected "
                             f"{item.expect() if key != 'step' else 'a number > 0'}")
                continue
            spec = Number(lo=0, lo_open=True) if key == "step" else item
            v, why = spec.read(value[key])
            if why:
                problems.add(join(path, key), f"{why}; expected {spec.expect()}")
            else:
                got[key] = v
        if len(got) < 3:
            return None
        if got["to"] < got["from"]:
            problems.add(join(path, "to"), f"{got['to']:g} is below from = {got['from']:g}; "
                         "expected to >= from")
            return None
        count = int(math.floor((got["to"] - got["from"]) / got["step"] + 1e-9)) + 1
        if count > 1001:
            problems.add(path, f"{count} values is over the limit; expected at most 1001")
            return None
        return tuple(round(got["from"] + k * got["step"], 10) for k in range(count))
    if isinstance(value, list) and value:
        out = []
        for i, v in enumerate(value):
            got, why = item.read(v)
            if why:
                problems.add(join(path, i), f"{why}; expected {item.expect()}")
                return None
            out.append(got)
        return tuple(out)
    problems.add(path, f"{show(value)} is not an axis; expected an array of numbers or a table "
                 "{from = ..., to = ..., step = ...}")
    return None


def _read_sweep(raw, sections, problems: Problems) -> Sweep | None:
    if not isinstance(raw, dict):
        problems.add("sweep", f"{show(raw)} is not a table; expected [sweep] with walk and "
                     "undulation axes, or points")
        return None
    unknown_keys(raw, SWEEP_KEYS, "sweep", problems)
    before = len(problems.items)
    walk = undulation = ()
    points: tuple = ()
    if "points" in raw:
        if "walk" in raw or "undulation" in raw:
            problems.add("sweep.points", "points and walk/undulation axes exclude each other; "
                         "expected one of them")
        pts = raw["points"]
        if not isinstance(pts, list) or not pts or not all(
                isinstance(p, list) and len(p) == 2 for p in pts):
            problems.add("sweep.points", f"{show(pts)} is not a list of pairs; expected "
                         "[[walk, undulation], ...]")
        else:
            unit = Number(lo=0, hi=1)
            parsed = []
            for i, pair in enumerate(pts):
                vals = [unit.read(v) for v in pair]
                bad = [why for _, why in vals if why]
                if bad:
                    problems.add(f"sweep.points[{i}]", f"{bad[0]}; expected {unit.expect()}")
                else:
                    parsed.append(tuple(v for v, _ in vals))
            points = tuple(parsed)
    else:
        for key in ("walk", "undulation"):
            if key not in raw:
                problems.add(join("sweep", key), "required key is missing; expected an array "
                             "of weights or {from = 0, to = 1, step = 0.05}")
        walk = _read_axis(raw.get("walk", [0.0]), "sweep.walk", problems, 0, 1) or ()
        undulation = _read_axis(raw.get("undulation", [0.0]), "sweep.undulation", problems,
                                0, 1) or ()
    vary = []
    for table, cls in (("gait", Gait), ("body", Body)):
        spec = raw.get("vary", {}).get(table, {}) if isinstance(raw.get("vary"), dict) else {}
        for key, values in (spec.items() if isinstance(spec, dict) else ()):
            path = f"sweep.vary.{table}.{key}"
            if key not in keys_of(cls):
                problems.add(path, f"unknown key{suggest(key, keys_of(cls))}; expected one of "
                             f"the [{table}] keys")
                continue
            if not isinstance(values, list) or not values:
                problems.add(path, f"{show(values)} is not an array; expected the values to "
                             "try, e.g. [1.0, 2.0]")
                continue
            good = []
            for i, v in enumerate(values):
                got = read_section(cls, {key: v}, f"sweep.vary.{table}", problems,
                                   base=sections.get(table) or cls())
                if got is not None:
                    good.append(getattr(got, key))
            vary.append((f"{table}.{key}", tuple(good)))
    if isinstance(raw.get("vary"), dict):
        unknown_keys(raw["vary"], ("gait", "body"), "sweep.vary", problems)
    best_spec = Number(lo=0, hi=LIMITS["models"], limit="models", integer=True)
    best, why = best_spec.read(raw.get("best", 0))
    if why:
        problems.add("sweep.best", f"{why}; expected {best_spec.expect()}")
    if len(problems.items) > before:
        return None
    sweep = Sweep(walk=walk, undulation=undulation, points=points, vary=tuple(vary), best=best)
    if sweep.count > current("sweep"):
        problems.add("sweep", f"{sweep.count} combinations is over the limit; expected at most "
                     f"{current('sweep')} (raise with --limit sweep=N)")
        return None
    return sweep


def _cross_checks(job: Job, problems: Problems) -> None:
    if job.job.frames > current("frames"):
        problems.add("job", f"duration {job.job.duration:g} s at {job.job.fps} fps is "
                     f"{job.job.frames} frames, over the limit; expected at most "
                     f"{current('frames')} frames (raise with --limit frames=N)")
    if job.job.frames < 1:
        problems.add("job.duration", f"{job.job.duration:g} s at {job.job.fps} fps is less than "
                     "one frame; expected at least 1 / fps seconds")
    width, height, spp = job.render.resolved()
    for key, value in (("width", width), ("height", height)):
        if value % 2:
            problems.add(f"render.{key}", f"{value} is odd; expected an even number of pixels "
                         "(H.264 video needs even sizes)")
    if int(round(spp ** 0.5)) ** 2 != spp:
        problems.add("render.spp", f"{spp} is not a square; expected 1, 4, 9, 16, 25, ... "
                     "(the stratified sampler takes square counts)")
    for i, t in enumerate(job.stills.times):
        if t > job.job.duration:
            problems.add(f"stills.times[{i}]", f"{t:g} is after the end of the run; expected "
                         f"times in [0, {job.job.duration:g}] (job.duration)")
    reported = set()
    if job.sweep is not None:
        for entry in {(m.gait, m.body): m for m in job.sweep_models()}.values():
            why = entry.body.dimensions().reach_problem(entry.gait.swing_height)
            if why and "sweep" not in reported:
                reported.add("sweep")
                problems.add("sweep.vary" if job.sweep.vary else "body",
                             f"the legs cannot stand: {why}; expected longer femur and tibia, "
                             "a lower body or a shorter reach")
    for i, m in enumerate(job.models):
        why = m.body.dimensions().reach_problem(m.gait.swing_height)
        # a problem of the job-wide [body] is reported once, at "body"
        shared = m.body == job.body and m.gait == job.gait
        where = "body" if shared else join(join("models", i), "body")
        if why and where not in reported:
            reported.add(where)
            problems.add(where, f"the legs cannot stand: {why}; expected longer femur and "
                         "tibia, a lower body or a shorter reach")


def section_keys() -> dict[str, list[str]]:
    """Every key of the format, by table (for documentation checks)."""
    out = {name: list(keys_of(cls)) for name, cls in SECTIONS.items()}
    out["models"] = list(keys_of(ModelEntry)) + list(MODEL_TABLES)
    out["sweep"] = list(SWEEP_KEYS)
    return out

