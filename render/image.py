"""What a frame's image is: its size, its samples per pixel and how they are spread. Each rule
about them is decided here, once: the stratified sampler's square counts, the adaptive
renderer's 2^32 samples a frame, and that ``scalar_rgb`` renders uniform.

Nothing here imports Mitsuba: the job format checks a job's image with these rules before
anything renders."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from mukade.errors import MukadeError

#: how a frame's samples are spread: ``adaptive`` (one sample a pixel, then ``spp`` where the
#: first pass shows an edge) or ``uniform`` (``spp`` in every pixel)
SAMPLING = ("adaptive", "uniform")
#: the adaptive renderer numbers a frame's samples with 32-bit integers
ADAPTIVE_SAMPLES = 2**32


def is_square(spp: int) -> bool:
    """Mitsuba's stratified sampler takes square sample counts (1, 4, 9, ...)."""
    return spp >= 1 and math.isqrt(spp) ** 2 == spp


def most_adaptive_spp(width: int, height: int) -> int:
    """The most samples a refined pixel may take at ``width`` x ``height``."""
    return (ADAPTIVE_SAMPLES - 1) // (width * height)


def image_problems(width: int, height: int, spp: int, sampling: str) -> list[tuple[str, str]]:
    """What is wrong with an image, as (the setting, the message): empty when it renders."""
    problems = []
    if sampling not in SAMPLING:
        problems.append(("sampling", f"{sampling!r}; expected one of {', '.join(SAMPLING)}"))
    if width < 1 or height < 1:
        problems.append(("size", f"{width}x{height}; expected at least 1x1 pixels"))
    elif not is_square(spp):
        problems.append(("spp", f"{spp}; expected a square integer (1, 4, 9, 16, ...)"))
    elif sampling == "adaptive" and width * height * spp >= ADAPTIVE_SAMPLES:
        problems.append(("spp", f"{spp} samples in a refined pixel at {width}x{height} is over "
                         f"2^32 samples a frame; expected at most "
                         f"{most_adaptive_spp(width, height)} for adaptive sampling, or "
                         'sampling = "uniform"'))
    return problems


@dataclass(frozen=True)
class ImageSpec:
    """A frame's image: ``width`` x ``height`` pixels, ``spp`` samples in every pixel
    (uniform) or in a refined pixel (adaptive), spread as ``sampling`` says. Only an image
    that renders can be made (:func:`image_problems`)."""

    width: int
    height: int
    spp: int
    sampling: str = "adaptive"

    def __post_init__(self):
        problems = image_problems(self.width, self.height, self.spp, self.sampling)
        if problems:
            raise MukadeError("; ".join(f"image {name}: {message}" for name, message in problems))

    def on(self, variant: str) -> ImageSpec:
        """The image as ``variant`` renders it: ``scalar_rgb`` has no adaptive renderer (it
        needs drjit's vectorised kernels), so it renders uniform."""
        if variant.startswith("scalar") and self.sampling != "uniform":
            return replace(self, sampling="uniform")
        return self

    def but(self, spp: int | None = None, sampling: str | None = None) -> ImageSpec:
        """The same image with other samples (None: as they are)."""
        return replace(self, spp=spp or self.spp, sampling=sampling or self.sampling)

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height
