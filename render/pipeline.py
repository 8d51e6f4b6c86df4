"""The frame pipeline: a scene in, pictures out. Each frame is posed (``mukade.scene``),
rendered (Mitsuba), labelled and composited; the scene and the renderer are built once."""

from __future__ import annotations

import time

import numpy as np

from mukade.scene.frames import Scene

from . import composite
from .image import ImageSpec
from .renderer import FrameRenderer


class FramePipeline:
    """A scene's frames one at a time: pose (scene), render (Mitsuba), label (composite).

    The renderer is built once, posed as at sample ``first``; ``threads`` is its thread count
    (1: the same bits every time; None: all cores). Frame ``f`` is rendered with the seed
    ``seed + f``; ``labels`` puts the overlay on the display images."""

    def __init__(self, scene: Scene, variant: str, image: ImageSpec, *, labels: bool,
                 seed: int, threads: int | None = 1, first: int = 0):
        self.scene = scene
        self.renderer = FrameRenderer(variant, scene, scene.frame(first), image, threads=threads)
        self.spp = self.renderer.spp
        self.labels = labels
        self.seed = seed

    def linear(self, f: int, spp: int | None = None, seed: int | None = None,
               sampling: str | None = None) -> np.ndarray:
        """Sample ``f`` rendered: (H, W, 3) float32 linear RGB, with frame ``f``'s seed (or
        ``seed``), the pipeline's samples per pixel (or ``spp``) and sampling (or
        ``sampling``)."""
        self.renderer.update(self.scene.frame(f))
        return self.renderer.render(self.seed + f if seed is None else seed, spp, sampling)

    def display(self, f: int, linear: np.ndarray) -> np.ndarray:
        """The display image of sample ``f``: sRGB uint8 with the overlay (if labels are on)."""
        return self.display_of(self.scene.frame(f), linear)

    def display_of(self, frame, linear: np.ndarray) -> np.ndarray:
        """The display image of a posed ``frame`` rendered as ``linear`` (its camera, time and
        distances only: another thread may draw it while the next frame is posed)."""
        items = (self.scene.overlay_items(frame, composite.text_box) if self.labels else None)
        return composite.display_image(linear, items)

    def rendered(self, f: int) -> tuple[object, np.ndarray, dict]:
        """(the posed frame, linear, stage timings in seconds) of sample ``f``."""
        t0 = time.perf_counter()
        frame = self.scene.frame(f)
        t1 = time.perf_counter()
        self.renderer.update(frame)
        t2 = time.perf_counter()
        linear = self.renderer.render(self.seed + f)
        t3 = time.perf_counter()
        stats = self.renderer.stats
        return frame, linear, {"pose_s": t1 - t0, "update_s": t2 - t1, "render_s": t3 - t2,
                               "samples": stats.samples, "refined_pixels": stats.refined}


def exr_metadata(scene: Scene, f: int) -> dict:
    """What a linear frame's EXR carries besides its pixels: the camera (``worldtocamera``,
    ``worldtoscreen``, the standard names that OpenEXR readers know, and the field of view)
    and where in the run the frame is."""
    camera = scene.cameras[f]
    return {"worldtocamera": camera.world_to_camera(), "worldtoscreen": camera.world_to_screen(),
            "mukade:fov_x_deg": float(camera.fov_x_deg), "mukade:frame": int(f),
            "mukade:time_s": float(scene.traj.time[f]), "mukade:fps": float(scene.traj.fps),
            "mukade:camera_origin": " ".join(f"{x:.6f}" for x in camera.origin),
            "mukade:camera_target": " ".join(f"{x:.6f}" for x in camera.target)}
