"""The pictures of a run: frames, stills, figure, contact sheet, video and exported meshes.

One scene is built per run (a fixed set of meshes); each frame is posed (scene/), rendered
(render/ with Mitsuba), composited and streamed to the PNG files and the video encoder, so a
run's memory does not grow with its length.
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from render import backend, composite, style
from render.camera import track_cameras
from render.composite import Lane, Overlay, to_srgb8
from render.images import write_image
from render.mitsuba_scene import FrameRenderer
from render.progress import Progress
from render.video import VideoWriter
from scene.export import frame_mesh_bytes
from scene.ground import Track, ground_mesh, lines_mesh
from scene.pose import Poser
from sim.trajectory import Trajectory

from .job import Job
from .outputs import OutputDir

THUMB_WIDTH = 240


def frame_name(f: int, ext: str = "png") -> str:
    return f"frame_{f:05d}.{ext}"


@dataclass
class PictureResult:
    variant: str
    width: int
    height: int
    spp: int
    rendered: int
    timings: dict = field(default_factory=dict)
    video: dict | None = None


class Scene:
    """Everything about a run's pictures that does not depend on the renderer: meshes and
    their colours, the ground, the cameras, the overlay."""

    def __init__(self, job: Job, traj: Trajectory, width: int, height: int):
        self.traj = traj
        self.poser = Poser(traj)
        colours = [style.model_colour(i, m.colour) for i, m in enumerate(job.models)]
        self.colours = colours
        reach = float(np.max(traj.dims["hip_offset"] + traj.dims["leg_reach"])) + 0.6
        body = traj.body_position
        self.track = Track.covering(traj.lane_x, job.lanes.spacing,
                                    float(np.nanmax(body[..., 1])) + 2 * reach)
        cam = job.camera
        self.cameras = track_cameras(body, reach, cam.mode, cam.tilt_deg, cam.fov_deg, width,
                                     height, margins=(0.07, 0.12, 0.03, 0.08), fps=traj.fps)
        ground_v, ground_f = ground_mesh(self.track)
        lines_v, lines_f = lines_mesh(self.track)
        self.static = [("ground", ground_f, ground_v, style.GROUND),
                       ("lines", lines_f, lines_v, style.LINES)]
        lanes = [Lane(m.label, m.walk, m.undulation, colours[i], float(traj.lane_x[i]))
                 for i, m in enumerate(job.models)]
        self.overlay = Overlay(lanes, self.track.lines, self.track.x_max, width, height)

    def colour_of(self, spec) -> tuple[float, float, float]:
        body = self.colours[spec.model]
        return body if spec.role == "body" else style.leg_colour(body)

    def meshes(self, f: int = 0):
        """(name, faces, vertices, colour) of every mesh at sample ``f``, static ones last."""
        posed = self.poser.pose(f)
        out = [(m.name, m.faces, posed[m.name], self.colour_of(m)) for m in self.poser.meshes]
        return out + [(name, faces, vertices, colour)
                      for name, faces, vertices, colour in self.static]

    def distances(self, f: int) -> np.ndarray:
        head = self.traj.body_position[:, :, 0, 1]
        return head[:, f] - head[:, 0]


def export_meshes(job: Job, traj: Trajectory, out: OutputDir, fmt: str, frames=None,
                  log=sys.stderr) -> int:
    """Write ``meshes/frame_NNNNN.<fmt>`` for each frame (default: every frame of the run)."""
    scene = Scene(job, traj, 64, 36)
    frames = range(job.job.frames) if frames is None else frames
    progress = Progress(len(frames), f"exporting {fmt}", stream=log)
    for f in frames:
        parts = [(name, vertices, faces, composite.srgb8_of(colour))
                 for name, faces, vertices, colour in scene.meshes(f)]
        out.write_bytes(f"meshes/{frame_name(f, fmt)}", frame_mesh_bytes(parts, fmt),
                        record=False)
        progress.update()
    progress.finish()
    out.record_group("meshes/", len(frames), f"per-frame meshes, frame_NNNNN.{fmt}")
    return len(frames)


def render_pictures(job: Job, traj: Trajectory, out: OutputDir, variant: str | None = None,
                    log=sys.stderr) -> PictureResult:
    """Render the run's frames and make its stills, figure, contact sheet and video."""
    width, height, spp = job.render.resolved()
    variant = variant or backend.choose_variant(job.render.variant,
                                                warn=lambda msg: print(msg, file=log))
    timings = defaultdict(float)
    clock = time.perf_counter()
    scene = Scene(job, traj, width, height)
    n_frames = job.job.frames
    still_frames = {int(round(t * job.job.fps)): t for t in job.stills.times}
    sheet = []
    if job.stills.contact_sheet:
        count = min(job.stills.contact_sheet, n_frames)
        sheet = sorted({int(round(x)) for x in np.linspace(0, n_frames - 1, count)})
    wanted = set(still_frames) | set(sheet)
    if job.render.frames or job.video.enabled:
        wanted |= set(range(n_frames))
    order = sorted(wanted)

    renderer = FrameRenderer(variant, scene.meshes(order[0] if order else 0),
                             scene.cameras[order[0] if order else 0], spp)
    timings["setup_s"] = time.perf_counter() - clock
    video = None
    if job.video.enabled:
        video = VideoWriter(out.path("video.mp4"), width, height, job.job.fps,
                            crf=job.video.crf, preset=job.video.preset)
    stills: dict[int, np.ndarray] = {}
    thumbs: dict[int, np.ndarray] = {}
    progress = Progress(len(order), f"rendering {variant}", stream=log)
    frames_written = 0
    try:
        for f in order:
            t0 = time.perf_counter()
            posed = scene.poser.pose(f)
            t1 = time.perf_counter()
            renderer.update(posed, scene.cameras[f])
            t2 = time.perf_counter()
            linear = renderer.render(job.render.seed + f)
            t3 = time.perf_counter()
            display = to_srgb8(linear)
            if job.render.labels:
                scene.overlay.draw(display, scene.cameras[f], float(traj.time[f]),
                                   scene.distances(f))
            t4 = time.perf_counter()
            if job.render.keep_exr:
                write_image(out.path(f"raw/{frame_name(f, 'exr')}"), linear)
            if job.render.frames and f < n_frames:
                write_image(out.path(f"frames/{frame_name(f)}"), display)
                frames_written += 1
            if f in still_frames:
                stills[f] = display.copy()
                write_image(out.path(f"stills/{frame_name(f)}"), display)
                out.record(f"stills/{frame_name(f)}")
            if f in sheet:
                thumbs[f] = composite.downscale(display, THUMB_WIDTH)
            t5 = time.perf_counter()
            if video is not None and f < n_frames:
                video.write(display)
            t6 = time.perf_counter()
            for key, dt in (("pose", t1 - t0), ("update", t2 - t1), ("render", t3 - t2),
                            ("composite", t4 - t3), ("write", t5 - t4), ("encode", t6 - t5)):
                timings[f"{key}_s"] += dt
            progress.update()
    except BaseException:
        if video is not None:
            video.abort()
        raise
    timings["frames_s"] = progress.finish()
    if frames_written:
        out.record_group("frames/", frames_written, "display frames, frame_NNNNN.png")
    if job.render.keep_exr:
        out.record_group("raw/", len(order), "linear renders, frame_NNNNN.exr")
    result = PictureResult(variant=variant, width=width, height=height, spp=renderer.spp,
                           rendered=len(order), timings=dict(timings))
    if video is not None:
        t0 = time.perf_counter()
        result.video = video.close()
        out.record("video.mp4")
        result.timings["encode_s"] += time.perf_counter() - t0

    if stills and job.stills.figure:
        images = [stills[f] for f in sorted(stills)]
        captions = [f"t = {still_frames[f]:g} s" for f in sorted(stills)]
        figure = composite.side_by_side(images, captions, job.job.title or job.name)
        write_image(out.path("figure.png"), figure)
        out.record("figure.png")
    if thumbs:
        sheet_img = composite.contact_sheet([thumbs[f] for f in sheet],
                                            [f"t = {traj.time[f]:.1f} s" for f in sheet])
        write_image(out.path("contact_sheet.png"), sheet_img)
        out.record("contact_sheet.png")
    result.timings["total_s"] = time.perf_counter() - clock
    return result
