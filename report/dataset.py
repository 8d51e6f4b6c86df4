"""A dataset's card: what its clips hold and the distributions they were drawn from (the
job's ``[dataset]`` spans beside what the clips drew)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Clip:
    """What the card reads of one clip: each drawn setting's values (by the setting's name
    in words; a clip's models give one value each), its ground's kind and its models'
    segment counts."""

    drawn: dict[str, list[float]]
    ground: str
    segments: tuple[int, ...]


@dataclass(frozen=True)
class Asked:
    """What the dataset job asked: its title, seed, each clip's length, frame rate and image
    size, whether depth is written, the span of each drawn setting (by its name in words),
    the ground's grey and how often a clip is rough."""

    title: str
    seed: int
    duration: float
    fps: int
    size: tuple[int, int]
    depth: bool
    spans: dict[str, tuple[float, float]]
    ground_value: tuple[float, float]
    rough: float

def summary(asked: Asked, clips: list[Clip], counts: list[dict]) -> dict:
    """The card's figures: totals of the clips' ``counts`` (images, annotations, keypoints
    seen and hidden, from each clip's COCO file) and the drawn settings' spread."""
    totals = {key: int(sum(c[key] for c in counts)) for key in counts[0]} if counts else {}
    drawn = {}
    for name in asked.spans:
        values = np.array([v for clip in clips for v in clip.drawn[name]], dtype=np.float64)
        drawn[name] = {"count": int(values.size), "min": float(values.min()),
                       "median": float(np.median(values)), "max": float(values.max())}
    grounds: dict[str, int] = {}
    for clip in clips:
        grounds[clip.ground] = grounds.get(clip.ground, 0) + 1
    return {"clips": len(clips), "seed": asked.seed, "totals": totals,
            "drawn": drawn, "grounds": grounds,
            "segments": {str(n): sum(s == n for c in clips for s in c.segments)
                         for n in sorted({s for c in clips for s in c.segments})}}


def card(asked: Asked, data: dict) -> str:
    """The dataset card (markdown) of :func:`summary`'s figures."""
    t = data["totals"]
    lines = [f"# {asked.title}", "",
             f"A dataset of {data['clips']} clips, made by mukade from `[dataset]` with seed "
             f"{data['seed']}: each clip is a run of "
             f"its own under `clips/` ({asked.duration:g} s at {asked.fps} fps, "
             f"{'x'.join(map(str, asked.size))}), annotated "
             "(`annotations/`, `masks/`, `dlc/` in each"
             f"{', and `depth/`' if asked.depth else ''}). The same seed makes "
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
    for name, (lo, hi) in asked.spans.items():
        s = data["drawn"][name]
        lines.append(f"| {name} | {lo:g} to {hi:g} | {s['count']} | {s['min']:.4g} | "
                     f"{s['median']:.4g} | {s['max']:.4g} |")
    lines += ["", "Each model's colour is a random hue; the ground's colour a random grey of "
              f"brightness {asked.ground_value[0]:g} to {asked.ground_value[1]:g} (linear), "
              "tinted by "
              "up to 15 % per channel.", "", "## Grounds and body plans", "",
              "| ground | clips |", "|---|---|"]
    lines += [f"| {kind} | {n} |" for kind, n in sorted(data["grounds"].items())]
    lines += ["", f"A clip is on a rough heightfield with probability {asked.rough:g}.", "",
              "| segments | models |", "|---|---|"]
    lines += [f"| {n} | {k} |" for n, k in data["segments"].items()]
    return "\n".join(lines) + "\n"
