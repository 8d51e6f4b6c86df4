"""Colours and light: one place for the look of every picture."""

from __future__ import annotations

import numpy as np

#: model colours (linear RGB), in the order of the job's models; a model may set its own
PALETTE = [(0.80, 0.18, 0.10), (0.85, 0.55, 0.05), (0.10, 0.55, 0.35), (0.12, 0.30, 0.75),
           (0.55, 0.15, 0.65), (0.05, 0.55, 0.65), (0.65, 0.45, 0.30), (0.45, 0.60, 0.10)]
GROUND = (0.16, 0.17, 0.15)
LINES = (0.90, 0.90, 0.90)
SKY = (0.75, 0.80, 0.86)
LEG_SHADE = 0.45            # legs are the body colour, darker

#: direction towards the sun (from upper left of the picture), its strength, and the ambient
#: light from the sky (on upward faces) and the ground (on downward faces)
SUN_DIRECTION = np.array([0.45, -0.35, 1.0]) / np.linalg.norm([0.45, -0.35, 1.0])
SUN_STRENGTH = 0.85
AMBIENT_SKY = 0.40
AMBIENT_GROUND = 0.12


def parse_colour(text: str) -> tuple[float, float, float]:
    """'#rrggbb' (sRGB) -> linear RGB."""
    value = text.lstrip("#")
    srgb = np.array([int(value[i:i + 2], 16) / 255.0 for i in (0, 2, 4)])
    lin = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return tuple(float(c) for c in lin)


def model_colour(index: int, override: str | None = None) -> tuple[float, float, float]:
    if override:
        return parse_colour(override)
    return PALETTE[index % len(PALETTE)]


def leg_colour(body: tuple[float, float, float]) -> tuple[float, float, float]:
    return tuple(LEG_SHADE * c for c in body)
