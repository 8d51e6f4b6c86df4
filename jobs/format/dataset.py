"""A dataset job's clips: each a whole job of its own, drawn from the job's ``[dataset]`` spans
by a seeded generator, so that a clip is the same whenever and wherever it is drawn (clip
``i`` draws from the seed sequence ``[seed, i]`` alone: a dataset grown by more clips keeps
its first ones).

A clip is the dataset job's own settings (its ``[job]`` duration and fps, ``[render]``,
``[gait]`` and the rest) with its models, look, camera and ground drawn, its annotations on
and its overlay off. What was drawn stays visible in each clip's job (its manifest) and in
the dataset's card.
"""

from __future__ import annotations

import numpy as np

from mukade.errors import MukadeError

from .inputs import allowing
from .job import Job, validate
from .schema import ACTIVE_LIMITS
from .spec import clip_job_name, clip_name

__all__ = ["clip_job", "clip_name", "clip_settings"]

#: a clip's heightfield, when it is rough: (lowest, highest) amplitude and wavelength, metres
ROUGH_AMPLITUDE = (0.05, 0.15)
ROUGH_WAVELENGTH = (2.0, 6.0)


def _clean(value):
    """A resolved job's values as a job file holds them: no nulls and no empty arrays (an
    unset key is absent)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items() if v is not None and v != []}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def _hex(linear) -> str:
    """A linear RGB colour as '#rrggbb' (sRGB)."""
    lin = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    return "#" + "".join(f"{int(round(c * 255)):02x}" for c in srgb)


def _hue(rng, saturation=(0.55, 1.0), value=(0.35, 0.95)) -> str:
    """A colour of a random hue, as a body's (linear RGB from HSV, then '#rrggbb')."""
    h, s, v = rng.uniform(0, 1), rng.uniform(*saturation), rng.uniform(*value)
    k = (np.array([5.0, 3.0, 1.0]) + 6.0 * h) % 6.0
    rgb = v - v * s * np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return _hex(rgb ** 2.2)


def clip_settings(job: Job, i: int) -> dict:
    """What clip ``i`` of a dataset job draws: {models, look, camera, ground} (job-file
    tables)."""
    d = job.dataset
    rng = np.random.default_rng([d.seed, i])

    def span(values, integer=False):
        lo, hi = values
        return int(rng.integers(int(lo), int(hi) + 1)) if integer else float(rng.uniform(lo, hi))
    count = span(d.models, integer=True)
    models = []
    for k in range(count):
        walk, undulation = span(d.walk), span(d.undulation)
        models.append({"label": f"m{k}", "walk": round(walk, 4),
                       "undulation": round(undulation, 4), "colour": _hue(rng),
                       "segments": span(d.segments, integer=True)})
    value = span(d.ground_value)
    tint = 1.0 + rng.uniform(-0.15, 0.15, size=3)
    look = {"sun_elevation_deg": round(span(d.sun_elevation_deg), 3),
            "sun_azimuth_deg": round(span(d.sun_azimuth_deg), 3),
            "sky": round(span(d.sky), 4), "ground_colour": _hex(value * tint)}
    camera = {"tilt_deg": round(span(d.tilt_deg), 3), "fov_deg": round(span(d.fov_deg), 3),
              "distance": round(span(d.distance), 4)}
    ground = {"kind": "flat"}
    if rng.uniform(0, 1) < d.rough:
        ground = {"kind": "heightfield",
                  "amplitude": round(float(rng.uniform(*ROUGH_AMPLITUDE)), 4),
                  "wavelength": round(float(rng.uniform(*ROUGH_WAVELENGTH)), 3),
                  "seed": int(rng.integers(0, 2**31 - 1))}
    return {"models": models, "look": look, "camera": camera, "ground": ground}




def clip_job(job: Job, i: int) -> Job:
    """Clip ``i`` of a dataset job, as a job of its own (validated)."""
    raw = _clean(job.to_dict())
    raw.pop("dataset", None)
    raw.pop("inputs", None)                  # (a clip draws its own ground)
    drawn = clip_settings(job, i)
    raw["job"]["name"] = clip_job_name(job.name, i)
    raw["job"]["title"] = f"{job.info.title or job.name}, clip {i}"
    body = raw.pop("body")
    raw["models"] = [{"label": m["label"], "walk": m["walk"], "undulation": m["undulation"],
                      "colour": m["colour"], "body": {**body, "segments": m["segments"]}}
                     for m in drawn["models"]]
    raw["look"].update(drawn["look"])
    raw["camera"].update(drawn["camera"])
    ground = {k: v for k, v in raw["ground"].items() if k in ("riser",)}
    raw["ground"] = {**ground, **drawn["ground"]}
    raw["annotations"]["enabled"] = True
    raw["render"]["labels"] = False
    raw["render"]["frames"] = True
    token = ACTIVE_LIMITS.set(dict(job.limits) or None)    # as the dataset job was read
    try:
        with allowing(job.allowed):
            clip, problems = validate(raw, source=job.source)
    finally:
        ACTIVE_LIMITS.reset(token)
    if clip is None:
        raise MukadeError(f"clip {i} of dataset {job.name} is not a valid job: "
                          f"{'; '.join(str(p) for p in problems.items)}")
    return clip


#: the drawn settings a dataset's card summarises: (name, its span in ``[dataset]``, how to
#: read what a clip's job drew)
DRAWN = (
    ("models in a clip", "models", lambda c: [len(c.models)]),
    ("segments of a model", "segments", lambda c: [m.body.segments for m in c.models]),
    ("walk weight", "walk", lambda c: [m.walk for m in c.models]),
    ("undulation weight", "undulation", lambda c: [m.undulation for m in c.models]),
    ("sun elevation (degrees)", "sun_elevation_deg", lambda c: [c.look.sun_elevation_deg]),
    ("sun azimuth (degrees)", "sun_azimuth_deg", lambda c: [c.look.sun_azimuth_deg]),
    ("sky light", "sky", lambda c: [c.look.sky]),
    ("camera tilt (degrees)", "tilt_deg", lambda c: [c.camera.tilt_deg]),
    ("camera field of view (degrees)", "fov_deg", lambda c: [c.camera.fov_deg]),
    ("camera distance (times)", "distance", lambda c: [c.camera.distance]),
)


def spans(job: Job) -> dict[str, tuple[float, float]]:
    """The span a dataset job asks of each drawn setting, by the setting's name in words."""
    return {name: getattr(job.dataset, key) for name, key, _ in DRAWN}


def drawn(clip: Job) -> dict[str, list[float]]:
    """What a clip's job drew of each setting (one value a model, or one for the clip)."""
    return {name: read(clip) for name, _, read in DRAWN}
