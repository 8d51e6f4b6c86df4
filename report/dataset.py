"""A dataset's card: what its clips hold and the distributions they were drawn from (the
job's ``[dataset]`` spans beside what the clips drew)."""

from __future__ import annotations

import numpy as np

#: the drawn settings the card summarises: (name, its span in ``[dataset]``, how to read what
#: a clip's job drew)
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


def summary(job, clips: list, counts: list[dict]) -> dict:
    """The card's figures: totals of the clips' ``counts`` (images, annotations, keypoints
    seen and hidden, from each clip's COCO file) and the drawn settings' spread."""
    totals = {key: int(sum(c[key] for c in counts)) for key in counts[0]} if counts else {}
    drawn = {}
    for name, _, read in DRAWN:
        values = np.array([v for clip in clips for v in read(clip)], dtype=np.float64)
        drawn[name] = {"count": int(values.size), "min": float(values.min()),
                       "median": float(np.median(values)), "max": float(values.max())}
    grounds: dict[str, int] = {}
    for clip in clips:
        grounds[clip.ground.kind] = grounds.get(clip.ground.kind, 0) + 1
    return {"clips": len(clips), "seed": job.dataset.seed, "totals": totals,
            "drawn": drawn, "grounds": grounds,
            "segments": {str(n): sum(m.body.segments == n for c in clips for m in c.models)
                         for n in sorted({m.body.segments for c in clips for m in c.models})}}


def card(job, data: dict) -> str:
    """The dataset card (markdown) of :func:`summary`'s figures."""
    d = job.dataset
    t = data["totals"]
    lines = [f"# {job.info.title or job.name}", "",
             f"A dataset of {data['clips']} clips, made by mukade from `[dataset]` with seed "
             f"{data['seed']}: each clip is a run of "
             f"its own under `clips/` ({job.info.duration:g} s at {job.info.fps} fps, "
             f"{'x'.join(map(str, job.render.image().size))}), annotated "
             "(`annotations/`, `masks/`, `dlc/` in each"
             f"{', and `depth/`' if job.annotations.depth else ''}). The same seed makes "
             "the same clips, bit for bit on one machine.", "", "## Counts", "",
             "| what | count |", "|---|---|",
             f"| clips | {data['clips']} |", f"| images (frames) | {t.get('images', 0)} |",
             f"| annotations (a model on a frame) | {t.get('annotations', 0)} |",
             f"| keypoints seen (v = 2) | {t.get('seen', 0)} |",
             f"| keypoints hidden (v = 1: behind another part or the ground, or a tip that "
             f"its pixel's samples miss) | {t.get('hidden', 0)} |",
             f"| keypoints off the picture (v = 0) | {t.get('outside', 0)} |", "",
             "## What was drawn", "",
             "| setting | span asked | drawn | min | median | max |", "|---|---|---|---|---|---|"]
    for name, key, _ in DRAWN:
        s, (lo, hi) = data["drawn"][name], getattr(d, key)
        lines.append(f"| {name} | {lo:g} to {hi:g} | {s['count']} | {s['min']:.4g} | "
                     f"{s['median']:.4g} | {s['max']:.4g} |")
    lines += ["", "Each model's colour is a random hue; the ground's colour a random grey of "
              f"brightness {d.ground_value[0]:g} to {d.ground_value[1]:g} (linear), tinted by "
              "up to 15 % per channel.", "", "## Grounds and body plans", "",
              "| ground | clips |", "|---|---|"]
    lines += [f"| {kind} | {n} |" for kind, n in sorted(data["grounds"].items())]
    lines += ["", f"A clip is on a rough heightfield with probability {d.rough:g}.", "",
              "| segments | models |", "|---|---|"]
    lines += [f"| {n} | {k} |" for n, k in data["segments"].items()]
    return "\n".join(lines) + "\n"
