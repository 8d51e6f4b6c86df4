"""Colours and light: one place for the look of every picture.

Colours are linear RGB in [0, 1] unless a name says sRGB.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

#: model colours, in the order of the job's models; a model may set its own
PALETTE = [(0.80, 0.18, 0.10), (0.85, 0.55, 0.05), (0.10, 0.55, 0.35), (0.12, 0.30, 0.75),
           (0.55, 0.15, 0.65), (0.05, 0.55, 0.65), (0.65, 0.45, 0.30), (0.45, 0.60, 0.10)]
GROUND = (0.16, 0.17, 0.15)
LINES = (0.90, 0.90, 0.90)
SKY = (0.75, 0.80, 0.86)
LEG_SHADE = 0.45            # legs are the body colour, darker


@dataclass(frozen=True)
class Light:
    """The light of a frame, noise-free by construction: a sun (one shadow ray per camera hit)
    and a hemispheric ambient term with no rays at all.

    sun_direction : (3,) unit vector towards the sun; sun_strength : its cosine-weighted
    contribution; ambient_sky, ambient_ground : ambient light on faces looking up and down;
    background : the colour of rays that hit nothing.
    """

    sun_direction: tuple[float, float, float]
    sun_strength: float
    ambient_sky: float
    ambient_ground: float
    background: tuple[float, float, float]


_SUN = np.array([0.45, -0.35, 1.0]) / np.linalg.norm([0.45, -0.35, 1.0])

#: the sun from the upper left of the picture, a bright sky and a dark ground
DEFAULT_LIGHT = Light(sun_direction=tuple(float(c) for c in _SUN), sun_strength=0.85,
                      ambient_sky=0.40, ambient_ground=0.12, background=SKY)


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


_LUT_SIZE = 16384
_LUT: np.ndarray | None = None


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """(..., 3) linear float -> (..., 3) uint8 sRGB (clipped to [0, 1]), through a table of
    16384 steps."""
    global _LUT
    if _LUT is None:
        lin = np.linspace(0.0, 1.0, _LUT_SIZE)
        srgb = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * np.power(lin, 1 / 2.4) - 0.055)
        _LUT = np.round(srgb * 255.0).astype(np.uint8)
    # in place on one temporary: the same values as clip(linear * (N - 1) + 0.5), in half the
    # time of a frame's four temporaries
    scaled = np.multiply(linear, _LUT_SIZE - 1)
    scaled += 0.5
    np.clip(scaled, 0, _LUT_SIZE - 1, out=scaled)
    return np.take(_LUT, scaled.astype(np.int32))       # twice as fast as _LUT[index]


def srgb8_of(colour) -> np.ndarray:
    """A linear RGB colour as sRGB uint8 (3,)."""
    return to_srgb8(np.asarray(colour, dtype=np.float32).reshape(1, 1, 3))[0, 0]


def light_of(sun_elevation_deg: float | None = None, sun_azimuth_deg: float | None = None,
             sun_strength: float | None = None, sky: float | None = None,
             sky_colour: tuple[float, float, float] | None = None) -> Light:
    """The default light with what is given changed (the sun's direction from its elevation
    and azimuth, counter-clockwise from +x; a direction given half keeps the other half)."""
    light = DEFAULT_LIGHT
    sun = np.asarray(light.sun_direction)
    if sun_elevation_deg is not None or sun_azimuth_deg is not None:
        elevation = np.radians(sun_elevation_deg if sun_elevation_deg is not None else
                               np.degrees(np.arcsin(sun[2])))
        azimuth = np.radians(sun_azimuth_deg if sun_azimuth_deg is not None else
                             np.degrees(np.arctan2(sun[1], sun[0])))
        sun = np.array([np.cos(elevation) * np.cos(azimuth),
                        np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    return replace(light, sun_direction=tuple(float(c) for c in sun),
                   sun_strength=light.sun_strength if sun_strength is None else sun_strength,
                   ambient_sky=light.ambient_sky if sky is None else sky,
                   background=light.background if sky_colour is None else sky_colour)
