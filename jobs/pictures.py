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
from pathlib import Path

import numpy as np

from render import backend, composite, style
from render.camera import track_cameras
from render.composite import Lane, Overlay, to_srgb8
from render.images import read_image, write_image
from render.mitsuba_scene import FrameRenderer, square_spp
from render.progress import Progress
from render.video import VideoWriter
from scene.export import frame_mesh_bytes
from scene.ground import Track, ground_mesh, lines_mesh
from scene.pose import Poser
from sim.trajectory import Trajectory

from . import faults
from .executors import Interrupted, RunOptions, frame_stream
from .job import Job
from .ledger import STATE_DIR, FrameLedger, frame_key_base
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
    resumed: int = 0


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


@dataclass(frozen=True)
class RenderPlan:
    """Everything a worker needs to render frames (pickled to worker processes and actors):
    the job and its simulated trajectory, not the job file."""

    job: Job
    traj: Trajectory
    variant: str
    width: int
    height: int
    spp: int
    out_root: str = "."
    primary: dict | None = None        # sample -> path (under out_root) of its display image
    raw: bool = False                  # also keep the linear render as raw/frame_NNNNN.exr


class FrameWorker:
    """Owns one scene, built once; renders frames with a single render thread."""

    def __init__(self, plan: RenderPlan):
        self.plan = plan
        self.scene = Scene(plan.job, plan.traj, plan.width, plan.height)
        self.renderer = FrameRenderer(plan.variant, self.scene.meshes(0), self.scene.cameras[0],
                                      plan.spp, threads=1)

    def render(self, frames) -> list[tuple[int, np.ndarray, dict]]:
        """Render, label and write each sample's display image (and raw EXR); returns
        [(sample, display image, stage timings)]."""
        out = []
        plan, scene = self.plan, self.scene
        root = Path(plan.out_root)
        for f in frames:
            faults.before_frame(f)
            t0 = time.perf_counter()
            posed = scene.poser.pose(f)
            t1 = time.perf_counter()
            self.renderer.update(posed, scene.cameras[f])
            t2 = time.perf_counter()
            linear = self.renderer.render(plan.job.render.seed + f)
            t3 = time.perf_counter()
            display = to_srgb8(linear)
            if plan.job.render.labels:
                scene.overlay.draw(display, scene.cameras[f], float(plan.traj.time[f]),
                                   scene.distances(f))
            t4 = time.perf_counter()
            if plan.raw:
                write_image(root / "raw" / frame_name(f, "exr"), linear)
            if plan.primary is not None:
                faults.before_write(f, root / plan.primary[f])
                write_image(root / plan.primary[f], display)
            t5 = time.perf_counter()
            out.append((f, display, {"pose_s": t1 - t0, "update_s": t2 - t1,
                                     "render_s": t3 - t2, "composite_s": t4 - t3,
                                     "write_s": t5 - t4}))
        return out


def render_pictures(job: Job, traj: Trajectory, out: OutputDir, variant: str | None = None,
                    log=sys.stderr, options: RunOptions | None = None) -> PictureResult:
    """Render the run's frames and make its stills, figure, contact sheet and video.

    Frames finished by an earlier run of the same job (same pixels' key) are read back instead
    of rendered; ``options.force`` renders everything again."""
    options = options or RunOptions()
    width, height, spp = job.render.resolved()
    variant = variant or backend.choose_variant(job.render.variant,
                                                warn=lambda msg: print(msg, file=log))
    spp = square_spp(spp)
    timings = defaultdict(float)
    clock = time.perf_counter()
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

    # where each sample's display image lives: frames/ (kept), else a cache under .mukade/
    def primary(f: int) -> str:
        if f < n_frames and job.render.frames:
            return f"frames/{frame_name(f)}"
        if f in still_frames:
            return f"stills/{frame_name(f)}"
        return f"{STATE_DIR}/frames/{frame_name(f)}"

    def files_of(f: int) -> list[str]:
        names = [primary(f)]
        if job.render.keep_exr:
            names.append(f"raw/{frame_name(f, 'exr')}")
        return names

    ledger = FrameLedger(out.root, frame_key_base(job, variant, width, height, spp))
    if options.force:
        ledger.forget()
    ledger.load()
    done = {f for f in order if ledger.done(f, files_of(f))}
    todo = [f for f in order if f not in done]
    plan = RenderPlan(job, traj, variant, width, height, spp, out_root=str(out.root),
                      primary={f: primary(f) for f in todo}, raw=job.render.keep_exr)
    if done:
        print(f"resuming: {len(done)} of {len(order)} frames are already rendered",
              file=log)
    timings["setup_s"] = time.perf_counter() - clock

    stream = frame_stream(plan, todo, options.executor, options.workers, options.address)
    video = None
    if job.video.enabled:
        video = VideoWriter(out.path("video.mp4"), width, height, job.job.fps,
                            crf=job.video.crf, preset=job.video.preset)
    stills: dict[int, np.ndarray] = {}
    thumbs: dict[int, np.ndarray] = {}
    label = f"rendering {variant}" + (f", {options.executor}" if options.executor != "local"
                                      else "")
    progress = Progress(len(order), label, stream=log)
    finished = len(done)
    rendered = (item for chunk in stream for item in chunk)
    try:
        for f in order:
            t0 = time.perf_counter()
            if f in done:
                display = (read_image(out.path(primary(f)))[..., :3] * 255.0 + 0.5
                           ).astype(np.uint8)
            else:
                got, display, stage = next(rendered)      # labelled and written by a worker
                assert got == f, (got, f)
                for key, dt in stage.items():
                    timings[key] += dt
                ledger.record(f, {name: None for name in files_of(f)})
                finished += 1
            if f in still_frames:
                stills[f] = display
                if primary(f) != f"stills/{frame_name(f)}":
                    write_image(out.path(f"stills/{frame_name(f)}"), display)
                out.record(f"stills/{frame_name(f)}")
            if f in sheet:
                thumbs[f] = composite.downscale(display, THUMB_WIDTH)
            t2 = time.perf_counter()
            if video is not None and f < n_frames:
                video.write(display)
            t3 = time.perf_counter()
            timings["collect_s"] += t2 - t0
            timings["encode_s"] += t3 - t2
            progress.update()
    except BaseException as exc:
        progress.finish()
        if video is not None:
            video.abort()
        stream.close()                               # stops the workers
        if isinstance(exc, KeyboardInterrupt):
            raise Interrupted(finished, len(order)) from None
        raise
    timings["frames_s"] = progress.finish()
    if job.render.frames:
        out.record_group("frames/", n_frames, "display frames, frame_NNNNN.png")
    if job.render.keep_exr:
        out.record_group("raw/", len(order), "linear renders, frame_NNNNN.exr")
    result = PictureResult(variant=variant, width=width, height=height, spp=spp,
                           rendered=len(todo), timings=dict(timings), resumed=len(done))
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
    cache = out.path(f"{STATE_DIR}/frames")
    if cache.exists():
        for path in cache.iterdir():
            path.unlink()
        cache.rmdir()
    result.timings["total_s"] = time.perf_counter() - clock
    return result
