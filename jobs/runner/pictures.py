"""The pictures of a run: frames, stills, figure, contact sheet, video and exported meshes.

One scene is built per worker (a fixed set of meshes); each frame is posed (``mukade.scene``),
rendered (``mukade.render``, Mitsuba), labelled and written by a worker, and streamed here to
the video encoder, so a run's memory does not grow with its length. Frames that an earlier
run finished with the same pixels' key are read back instead (the engine's ledger).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mukade.errors import INTERRUPTED, TERMINATED, MukadeError, Terminated
from mukade.files import HeldFolders, write_bytes
from mukade.jobs.engine.executors import RunOptions, run_chunks
from mukade.jobs.engine.ledger import FrameLedger
from mukade.jobs.engine.outputs import OutputDir, tmp_folder_of
from mukade.jobs.engine.overlap import Behind
from mukade.jobs.engine.progress import Progress
from mukade.jobs.engine.provenance import package_versions, source_key
from mukade.jobs.engine.records import STATE_DIR, worker_recorder
from mukade.jobs.format.job import Job
from mukade.jobs.format.plan import PicturePlan, picture_plan
from mukade.names import (
    ANIMATION,
    CONTACT_SHEET,
    FIGURE,
    MASK_PREVIEW,
    VIDEO,
    frame_name,
    frame_path,
    mesh_path,
    raw_path,
    still_path,
    truth_files,
)
from mukade.render import backend, composite
from mukade.render.annotate import Annotator, truth_legend, truth_writes
from mukade.render.image import ImageSpec
from mukade.render.images import read_image, remove_partial, write_image
from mukade.render.pipeline import FramePipeline, exr_metadata
from mukade.render.video import VideoWriter
from mukade.report import trackers
from mukade.scene.export import frame_mesh_bytes, frame_parts, scene_animation
from mukade.scene.frames import Scene
from mukade.scene.gltf import trajectory_tokens
from mukade.sim.trajectory import Trajectory

from . import sleap_files

THUMB_WIDTH = 240
#: frames per chunk of work handed to a worker
FRAMES_PER_CHUNK = 12
#: the packages whose source decides a frame's pixels, and the libraries that do
PIXEL_PACKAGES = ("mukade.sim", "mukade.scene", "mukade.render", "mukade.jobs.format")
PIXEL_LIBRARIES = ("mitsuba", "drjit", "numpy", "OpenImageIO", "trimesh")


#: the folders of the files the workers make frame by frame, as the manifest groups them:
#: (folder, the files' names start, what they are); a frame's other files are stills
FRAME_GROUPS = (("frames/", "frames/", "display frames, frame_NNNNN.png"),
                ("raw/", "raw/", "linear renders, frame_NNNNN.exr"),
                ("annotations/", "annotations/frame_", "ground truth of each frame, "
                 "frame_NNNNN.json (the trackers' files are listed on their own)"),
                ("masks/", "masks/", "part and instance IDs of each frame (16-bit PNG)"),
                ("depth/", "depth/", "depth of each frame (metres along the view, EXR)"))


def job_pipeline(job: Job, traj: Trajectory, variant: str, image: ImageSpec | None = None,
                 *, threads: int | None = 1, first: int = 0) -> FramePipeline:
    """The frame pipeline of a job's pictures (:func:`plan_pipeline` of its plan)."""
    return plan_pipeline(picture_plan(job), traj, variant, image, threads=threads, first=first)


def plan_pipeline(plan: PicturePlan, traj: Trajectory, variant: str,
                  image: ImageSpec | None = None, *, threads: int | None = 1,
                  first: int = 0) -> FramePipeline:
    """The frame pipeline of a run's pictures: its scene, its image (or ``image``), its labels
    and seed (see :class:`mukade.render.pipeline.FramePipeline`)."""
    image = image or plan.image
    return FramePipeline(Scene(traj, plan.sized(image.width, image.height)), variant, image,
                         labels=plan.labels, seed=plan.seed, threads=threads, first=first)


def frame_key_base(plan: PicturePlan, variant: str, image: ImageSpec) -> str:
    """The ledger's key base of a run's frames: a hash of all that decides their pixels (the
    job's pixel settings and its scene's, the renderer's, the libraries' versions and the
    source of :data:`PIXEL_PACKAGES`)."""
    versions = package_versions(PIXEL_LIBRARIES)
    versions.pop("python")
    material = {"settings": plan.pixels, "variant": variant,
                "scene": dataclasses.asdict(plan.sized(image.width, image.height)),
                "image": [image.width, image.height, image.spp], "sampling": image.sampling,
                "versions": versions,
                "code": source_key(PIXEL_PACKAGES)}
    return hashlib.sha256(json.dumps(material, sort_keys=True).encode()).hexdigest()


@dataclass
class PictureResult:
    variant: str
    width: int
    height: int
    spp: int
    rendered: int
    sampling: str = "uniform"
    timings: dict = field(default_factory=dict)
    #: camera samples traced and pixels refined, summed over the frames rendered
    samples: int = 0
    refined_pixels: int = 0
    video: dict | None = None
    resumed: int = 0


def export_meshes(plan: PicturePlan, traj: Trajectory, out: OutputDir, fmt: str, frames=None,
                  log=None) -> int:
    """Write ``meshes/frame_NNNNN.<fmt>`` for each frame (default: every frame of the run)."""
    scene = Scene(traj, plan.sized(64, 36))
    frames = range(plan.frames) if frames is None else frames
    progress = Progress(len(frames), f"exporting {fmt}", stream=log or sys.stderr)
    contents, tokens = {}, trajectory_tokens(traj)
    for f in frames:
        name = mesh_path(f, fmt)
        contents[name] = out.write_bytes(
            name, frame_mesh_bytes(frame_parts(scene, f, tokens), fmt), record=False)
        progress.update()
    progress.finish()
    out.record_group("meshes/", f"per-frame meshes, frame_NNNNN.{fmt}", contents)
    return len(frames)


def export_animation(plan: PicturePlan, traj: Trajectory, out: OutputDir) -> int:
    """Write ``animation.glb``: the whole run as one animated glTF; returns its size."""
    data = scene_animation(Scene(traj, plan.sized(64, 36)))
    out.write_bytes(ANIMATION, data)
    return len(data)


@dataclass(frozen=True)
class RenderPlan:
    """Everything a frame worker needs (pickled to worker processes and actors): the plan of
    the run's pictures and its simulated trajectory, not the job."""

    pictures: PicturePlan
    traj: Trajectory
    variant: str
    image: ImageSpec                   # as the variant renders it
    out_root: str = "."
    primary: dict | None = None        # sample -> path (under out_root) of its display image
    folders: dict | None = None        # the run's folders (relative) -> their inodes
    overlap: int = 0                   # frames composited and written behind the one traced


class FrameWorker:
    """A worker type for the executors: one pipeline (one scene, one render thread) per
    process; renders, labels and writes the frames it is given."""

    def __init__(self, plan: RenderPlan):
        self.plan = plan
        self.pipeline = plan_pipeline(plan.pictures, plan.traj, plan.variant, plan.image,
                                      threads=1)
        self.folders = HeldFolders(Path(plan.out_root), plan.folders)
        ann = plan.pictures.annotations
        self.annotator = (Annotator(self.pipeline.renderer, self.pipeline.scene, ann.depth)
                          if ann is not None else None)

    @staticmethod
    def on_stop() -> None:
        remove_partial()                 # the file being written, if any

    def run(self, frames) -> list[tuple[int, np.ndarray, dict, dict]]:
        """[(sample, display image, stage timings, {file: (size, SHA-256)})] of each of
        ``frames``, written and verified. The files go into folders the run made (a folder
        that vanished is an error, never made again) through the run's own temporaries. A
        frame is traced while the one before is composited and written (``plan.overlap``)."""
        out, annotated = [], self.plan.pictures.frames if self.annotator else 0
        with Behind(self.plan.overlap) as behind:
            for f in frames:
                frame, linear, stages = self.pipeline.rendered(f)
                truth = self._truth(f, stages) if f < annotated else None
                out += behind.submit(self._finish, f, frame, linear, stages, truth)
            return out + behind.drain()

    def _truth(self, f: int, stages: dict):
        t0 = time.perf_counter()
        truth = self.annotator.frame(f)            # its rays: on the thread that renders
        stages["annotate_s"] = time.perf_counter() - t0
        return truth

    def _finish(self, f: int, frame, linear, stages: dict, truth):
        """Frame ``f`` composited, and its files written and verified."""
        plan, t0 = self.plan, time.perf_counter()
        display = self.pipeline.display_of(frame, linear)
        t1 = time.perf_counter()
        files = ([(raw_path(f), linear, {"attributes": exr_metadata(self.pipeline.scene, f)})]
                 if plan.pictures.keep_exr else [])
        files += [(plan.primary[f], display, {})] if plan.primary is not None else []
        if truth is not None:
            files += truth_writes(truth, f, plan.pictures.annotations.depth)
        written = {name: self._write(name, content, **options)
                   for name, content, options in files}
        stages.update(composite_s=t1 - t0, write_s=time.perf_counter() - t1)
        return f, display, stages, written

    def _write(self, name: str, content, **options) -> tuple[int, str]:
        """The run's file ``name`` written (an image's pixels, or bytes) and verified, through
        the run's temporaries into the folder the run made."""
        root = Path(self.plan.out_root)
        where = {"tmp_folder": tmp_folder_of(root), "place": self.folders.place,
                 "on_verified": worker_recorder(root, name)}
        if isinstance(content, bytes):
            return write_bytes(root / name, content, **where)
        return write_image(root / name, content, make_folder=False, **where, **options)


def picture_outputs(plan: PicturePlan) -> list[str]:
    """Every file that :func:`render_pictures` writes for a run (in the run's folder)."""
    names = [still_path(f) for f in sorted(plan.stills)]
    if plan.keep_frames:
        names += [frame_path(f) for f in range(plan.frames)]
    if plan.keep_exr:
        names += [raw_path(f) for f in plan.order]
    if plan.video is not None:
        names.append(VIDEO)
    if plan.annotations is not None:
        names += [name for f in range(plan.frames)
                  for name in truth_files(f, plan.annotations.depth).values()]
        names += trackers.tracker_names(plan.annotations, plan.frames) + [MASK_PREVIEW]
    if plan.stills and plan.figure:
        names.append(FIGURE)
    if plan.sheet:
        names.append(CONTACT_SHEET)
    return names


def _write_trackers(out: OutputDir, traj: Trajectory, plan: PicturePlan,
                    sizes: dict[str, int]) -> None:
    """Write a run's ground truth in the trackers' formats (:mod:`mukade.report.trackers`),
    from the frames' own records; DeepLabCut's images are hard links to the frames where the
    disk allows, else copies (``sizes``: each frame's bytes)."""
    records = [json.loads(out.path(truth_files(f, False)["record"]).read_bytes())
               for f in range(plan.frames)]
    made = trackers.tracker_files(records, truth_legend(traj), plan.annotations, plan.title,
                                  out.root)
    ours = [name for name in made.files if name.startswith("annotations/")]
    for name in ours:
        out.write_bytes(name, made.files[name])
    if made.sleap is not None:
        size = plan.image
        folder = out.root if sleap_files.embeds(plan.annotations.sleap_frames, plan.frames,
                                                size.width, size.height) else None

        def save(path):
            try:
                sleap_files.save(made.sleap, path, folder)
            except ValueError as exc:
                raise trackers.sleap_problem(exc, made.sleap) from None
        out.write_saved(trackers.SLEAP, save, ".slp")
    for name in made.files:
        if name not in ours:
            out.write_bytes(name, made.files[name])
    for name, frame in made.images.items():
        out.write_same(name, frame, sizes[frame])


def render_pictures(plan: PicturePlan, traj: Trajectory, out: OutputDir,
                    variant: str | None = None, log=None,
                    options: RunOptions | None = None) -> PictureResult:
    """Render the run's frames and make its stills, figure, contact sheet and video.

    Frames finished by an earlier run of the same job (same pixels' key) are read back instead
    of rendered; ``options.force`` renders everything again. ``log``: where progress goes
    (default: standard error as it is at the call)."""
    run = _Pictures(plan, traj, out, sys.stderr if log is None else log,
                    options or RunOptions(), variant)
    stream = run.start()
    run.collect(stream)
    return run.finish()


class _Pictures:
    """One :func:`render_pictures`, in its phases: :meth:`start` (what to render, what an
    earlier run left, the workers set going), :meth:`collect` (each frame as it comes, in
    order: stills, thumbnails, video), :meth:`finish` (the video closed, the figure and the
    contact sheet)."""

    def __init__(self, plan: PicturePlan, traj: Trajectory, out: OutputDir, log,
                 options: RunOptions, variant: str | None):
        self.plan, self.traj, self.out, self.log, self.options = plan, traj, out, log, options
        self.variant = variant or backend.choose_variant(
            plan.variant, warn=lambda msg: print(msg, file=sys.stderr))
        self.image = plan.image.on(self.variant)
        self.timings: dict[str, float] = defaultdict(float)
        self.clock = time.perf_counter()
        self.still_frames, self.sheet, self.order = plan.stills, plan.sheet, plan.order
        #: every file of every frame, as the ledger and the manifest list it: {path: (size, sha)}
        self.made: dict[str, tuple[int, str]] = {}
        self.stills: dict[int, np.ndarray] = {}
        self.thumbs: dict[int, np.ndarray] = {}
        self.samples = self.refined = 0
        self.video: VideoWriter | None = None

    def primary(self, f: int) -> str:
        """Where sample ``f``'s display image lives: frames/ (kept), else stills/, else a
        cache in the state folder."""
        if f < self.plan.frames and self.plan.keep_frames:
            return frame_path(f)
        if f in self.still_frames:
            return still_path(f)
        return f"{STATE_DIR}/frames/{frame_name(f)}"

    def files_of(self, f: int) -> list[str]:
        plan, ann = self.plan, self.plan.annotations
        return [self.primary(f)] + ([raw_path(f)] if plan.keep_exr else []) + (
            list(truth_files(f, ann.depth).values())
            if ann is not None and f < plan.frames else [])

    def start(self):
        """The frames an earlier run finished (the ledger's), the folders and files claimed,
        the rest handed to the workers; returns the stream of their results."""
        plan, out = self.plan, self.out
        self.ledger = FrameLedger(out.root, frame_key_base(plan, self.variant, self.image))
        if self.options.force:
            self.ledger.forget()
        self.ledger.load()
        self.done = {f for f in self.order if self.ledger.done(f, self.files_of(f))}
        # the folders the workers write into, made once here and held (a worker checks that
        # it writes into these very folders)
        for folder in sorted({Path(n).parent.as_posix() for f in self.order
                              for n in self.files_of(f)}):
            out.folder(folder)
        self.todo = [f for f in self.order if f not in self.done]
        # every file this run writes is the run's before a worker writes it (a file of anyone
        # else's in the way stops the run here, before anything is written over)
        out.claim(*picture_outputs(plan))
        work = RenderPlan(plan, self.traj, self.variant, self.image, out_root=str(out.root),
                          primary={f: self.primary(f) for f in self.todo},
                          folders=out.folders.inodes(), overlap=self.options.overlap)
        if self.done:
            print(f"resuming: {len(self.done)} of {len(self.order)} frames are already "
                  "rendered", file=self.log)
        self.timings["setup_s"] = time.perf_counter() - self.clock
        stream = run_chunks(FrameWorker, work, self.todo, self.options, most=FRAMES_PER_CHUNK,
                            name=lambda f: f"frame {f}")
        if plan.video is not None:
            self.video = VideoWriter(out.path(VIDEO), *self.image.size,
                                     plan.fps, crf=plan.video.crf, preset=plan.video.preset,
                                     tmp_folder=out.tmp_folder)
        return stream

    def write(self, name: str, pixels: np.ndarray) -> None:
        """Write one of the run's own images (a still, the figure, the contact sheet)."""
        out = self.out
        out.check_alive()
        recorder, place = out.placing(name)
        self.made[name] = write_image(out.path(name), pixels, tmp_folder=out.tmp_folder,
                                      on_verified=recorder, place=place)
        out.record(name, *self.made[name])

    def collect(self, stream) -> None:
        """Every frame in order, read back or as a worker made it; a stop (Ctrl-C, SIGTERM,
        an error) stops the workers and the video and says how far the run got."""
        label = f"rendering {self.variant}" + (f", {self.options.executor}"
                                               if self.options.executor != "local" else "")
        progress = Progress(len(self.order), label, stream=self.log)
        self.finished = len(self.done)
        rendered = (item for chunk in stream for item in chunk)
        try:
            for f in self.order:
                t0 = time.perf_counter()
                display = self._read_back(f) if f in self.done else self._take(f, rendered)
                self._use(f, display)
                t2 = time.perf_counter()
                if self.video is not None and f < self.plan.frames:
                    self.video.write(display)
                self.timings["collect_s"] += t2 - t0
                self.timings["encode_s"] += time.perf_counter() - t2
                progress.update()
        except BaseException as exc:
            progress.finish()
            if self.video is not None:
                self.video.abort()
            stream.close()                               # stops the workers
            if isinstance(exc, KeyboardInterrupt):
                how, status = (("stopped by SIGTERM", TERMINATED) if isinstance(exc, Terminated)
                               else ("interrupted", INTERRUPTED))
                raise MukadeError(f"{how} after {self.finished} of {len(self.order)} frames; "
                                  "run the same command again to resume (finished frames are "
                                  "kept; --force renders them again)", status) from None
            raise
        self.timings["frames_s"] = progress.finish()

    def _read_back(self, f: int) -> np.ndarray:
        """Frame ``f`` as an earlier run finished it."""
        self.made.update(self.ledger.files(f))
        return (read_image(self.out.path(self.primary(f)))[..., :3] * 255.0 + 0.5
                ).astype(np.uint8)

    def _take(self, f: int, rendered) -> np.ndarray:
        """Frame ``f`` from the workers (written and verified by one), into the ledger."""
        try:
            got, display, stage, written = next(rendered)
        except MukadeError:
            self.out.check_alive()          # a vanished folder, rather than a failed frame
            raise
        assert got == f, (got, f)
        self.samples += stage.pop("samples", 0)
        self.refined += stage.pop("refined_pixels", 0)
        for key, dt in stage.items():
            self.timings[key] += dt
        self.out.check_alive()
        self.out.wrote(written)
        self.ledger.record(f, written)
        self.made.update(written)
        self.finished += 1
        return display

    def _use(self, f: int, display: np.ndarray) -> None:
        """Frame ``f`` as a still and a thumbnail of the contact sheet, if it is one."""
        if f in self.still_frames:
            self.stills[f] = display
            name = still_path(f)
            if self.primary(f) != name:
                self.write(name, display)
            else:
                self.out.record(name, *self.made[name])
        if f in self.sheet:
            self.thumbs[f] = composite.downscale(display, THUMB_WIDTH)

    def _mask_preview(self) -> np.ndarray:
        """The part masks of the contact sheet's frames (else of up to eight frames, evenly
        spaced), each ID in a colour of its own, captioned with their times."""
        n = self.plan.frames
        frames = [f for f in self.sheet if f < n] or sorted(
            {int(round(x)) for x in np.linspace(0, n - 1, min(8, n))})
        thumbs = []
        for f in frames:
            parts = read_image(self.out.path(truth_files(f, False)["parts"]))[..., 0]
            thumbs.append(composite.id_colours((parts * 65535.0 + 0.5).astype(np.int64),
                                               THUMB_WIDTH))
        return composite.contact_sheet(thumbs, [f"t = {self.traj.time[f]:.1f} s" for f in frames])

    def finish(self) -> PictureResult:
        plan, out, made = self.plan, self.out, self.made
        for folder, start, what in FRAME_GROUPS:
            contents = {k: v for k, v in made.items() if k.startswith(start)}
            if contents:
                out.record_group(folder, what, contents)
        image = self.image
        result = PictureResult(variant=self.variant, width=image.width, height=image.height,
                               spp=image.spp, rendered=len(self.todo), sampling=image.sampling,
                               timings=dict(self.timings), resumed=len(self.done),
                               samples=self.samples, refined_pixels=self.refined)
        if self.video is not None:
            t0 = time.perf_counter()
            out.check_alive()
            recorder, place = out.placing(VIDEO)
            result.video = self.video.close(on_verified=recorder, place=place)
            out.record(VIDEO, result.video["bytes"], result.video["sha256"])
            result.timings["encode_s"] += time.perf_counter() - t0
        stills = sorted(self.stills)
        if stills and plan.figure:
            captions = [f"t = {f / plan.fps:g} s" for f in stills]          # the frame's own
            self.write(FIGURE, composite.side_by_side(
                [self.stills[f] for f in stills], captions, plan.title))
        if self.thumbs:
            self.write(CONTACT_SHEET, composite.contact_sheet(
                [self.thumbs[f] for f in self.sheet],
                [f"t = {self.traj.time[f]:.1f} s" for f in self.sheet]))
        if plan.annotations is not None:
            t0 = time.perf_counter()
            self.write(MASK_PREVIEW, self._mask_preview())
            _write_trackers(out, self.traj, plan, sizes={k: v[0] for k, v in made.items()})
            result.timings["trackers_s"] = time.perf_counter() - t0
        out.remove_cache("frames", r"frame_\d{5}\.png")
        result.timings["total_s"] = time.perf_counter() - self.clock
        return result
