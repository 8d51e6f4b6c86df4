"""A validated job resolved once into the plan of its pictures: what each frame shows (the
scene's settings), the image and the variant asked, which frames are rendered and kept, and
which products are made. The commands and their frame workers read the plan, never the job:
each setting of a run's pictures is decided here, once."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mukade.render.image import ImageSpec

if TYPE_CHECKING:
    from mukade.scene.frames import SceneSettings

from .job import Job, still_frame
from .spec import Annotations

#: the job's settings that do not change a frame's pixels (a height map's name: its content
#: is in the job's ``inputs``)
NOT_PIXELS = {"job": ("name", "title"), "render": ("frames", "keep_exr"), "ground": ("file",),
              "stills": None, "video": None, "plots": None, "export": None,
              "annotations": None}


@dataclass(frozen=True)
class Video:
    """The video's encoding: x264's constant rate factor and preset."""

    crf: int
    preset: str


@dataclass(frozen=True)
class PicturePlan:
    """A run's pictures.

    title : the run's title (the figure's caption); frames, fps : the run's frames, [0,
    frames), and its frame rate. image : the frames' image as the job asks it (a variant may
    render it uniform, :meth:`ImageSpec.on <mukade.render.image.ImageSpec.on>`); variant :
    the Mitsuba variant asked (``auto``: the first that works). scene : what each frame
    shows, at the image's size; labels : the overlay drawn; seed : frame ``f`` is rendered
    with ``seed + f``. keep_frames, keep_exr : every display frame kept, the linear renders
    kept. stills : {still's frame: the time asked}; sheet : the contact sheet's frames; order
    : every frame rendered, in order. figure : the stills side by side; video : its encoding,
    or None; annotations : the job's ``[annotations]``, or None without them. pixels : what
    of the resolved job decides a frame's pixels (the frames' key).
    """

    title: str
    frames: int
    fps: int
    image: ImageSpec
    variant: str
    scene: SceneSettings
    labels: bool
    seed: int
    keep_frames: bool
    keep_exr: bool
    stills: dict[int, float]
    sheet: tuple[int, ...]
    order: tuple[int, ...]
    figure: bool
    video: Video | None
    annotations: Annotations | None
    pixels: dict

    def sized(self, width: int, height: int) -> SceneSettings:
        """The scene's settings at another size (an export's, a test's)."""
        return dataclasses.replace(self.scene, width=width, height=height)


def scene_settings(job: Job, width: int, height: int) -> SceneSettings:
    """What a job's pictures show: its colours, lanes and camera settings."""
    from mukade.scene import style  # trimesh: only where a job makes pictures
    from mukade.scene.frames import SceneSettings
    cam, look = job.camera, job.look
    colour = style.parse_colour
    return SceneSettings(width=width, height=height, colours=tuple(m.colour for m in job.models),
                         lane_spacing=job.lanes.spacing, camera_mode=cam.mode,
                         tilt_deg=cam.tilt_deg, fov_deg=cam.fov_deg, distance=cam.distance,
                         light=style.light_of(look.sun_elevation_deg, look.sun_azimuth_deg,
                                              look.sun_strength, look.sky,
                                              look.sky_colour and colour(look.sky_colour)),
                         ground=colour(look.ground_colour) if look.ground_colour
                         else style.GROUND)


def pixel_settings(job: Job) -> dict:
    """The resolved job without what does not affect a frame's pixels."""
    settings = job.to_dict()
    for section, keys in NOT_PIXELS.items():
        if keys is None:
            settings.pop(section, None)
        else:
            for key in keys:
                settings.get(section, {}).pop(key, None)
    return settings


def picture_plan(job: Job) -> PicturePlan:
    """The plan of a validated job's pictures."""
    n = job.info.frames
    stills = {still_frame(t, job.info.fps): t for t in job.stills.times}
    sheet = []
    if job.stills.contact_sheet:
        count = min(job.stills.contact_sheet, n)
        sheet = sorted({int(round(x)) for x in np.linspace(0, n - 1, count)})
    wanted = set(stills) | set(sheet)
    if job.render.frames or job.video.enabled:
        wanted |= set(range(n))
    image = job.render.image()
    return PicturePlan(
        title=job.info.title or job.name, frames=n, fps=job.info.fps, image=image,
        variant=job.render.variant, scene=scene_settings(job, image.width, image.height),
        labels=job.render.labels, seed=job.render.seed, keep_frames=job.render.frames,
        keep_exr=job.render.keep_exr, stills=stills, sheet=tuple(sheet),
        order=tuple(sorted(wanted)), figure=job.stills.figure,
        video=Video(job.video.crf, job.video.preset) if job.video.enabled else None,
        annotations=job.annotations if job.annotations.enabled else None,
        pixels=pixel_settings(job))
