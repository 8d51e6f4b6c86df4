"""Ground truth for pose trackers, traced through the renderer's own scene: for every frame,
which part each pixel shows, how deep it is, and which keypoints the camera sees.

The masks and the depth are the frame's own camera samples: each sample's first surface is
named by its part (the mesh and the face's part, :class:`mukade.scene.keypoints.PartIds`),
and a pixel is the nearest part any of its samples saw (a model's part before the ground and
the sky), at that sample's depth along the camera's view axis (OpenCV's z) in metres,
infinite where it saw the sky. So a pixel that shows any of a model in the frame is that
model's in the mask, and a leg a pixel wide is there as the frame draws it. A uniform render
(whose samples Mitsuba keeps to itself) is labelled by one ray through each pixel's centre
instead, through the sensor's own ``sample_ray``.

A keypoint is tested with a ray of its own, from the camera's centre to the point, and with
the mask: it is visible when the first surface on the way belongs to the keypoint's own part
(its segment, or its leg; a hip is both) or nothing comes before the point itself, and the
picture shows its part at the pixel where it lies; otherwise it is hidden (with what hides
it, if anything does: a tip thinner than its pixel's samples is hidden by nothing). A
keypoint off the picture, or behind the camera, is neither.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from mukade.errors import MukadeError
from mukade.names import truth_files
from mukade.scene.frames import Scene
from mukade.scene.keypoints import (
    PartIds,
    extrinsics,
    flip_pairs,
    intrinsics,
    keypoint_names,
    keypoint_sigmas,
    keypoints_world,
    project,
    skeleton,
)
from mukade.scene.pose import model_dimensions

from .renderer import FrameRenderer

#: COCO's visibility flags
OUTSIDE, OCCLUDED, VISIBLE = 0, 1, 2
#: a ray meeting a surface this much short of a keypoint (relative to its distance, plus a
#: micrometre) has not passed it: the keypoint lies on that surface
REACH = 1e-5


@dataclass
class FrameTruth:
    """One frame's ground truth: ``parts`` and ``instances`` (H, W) uint16 (a part's ID,
    a model's index + 1; 0 for neither), ``depth`` (H, W) float32 metres (None if not asked
    for), and ``record``, the frame's keypoints, stance flags, boxes and camera (plain values,
    for JSON)."""

    parts: np.ndarray
    instances: np.ndarray
    depth: np.ndarray | None
    record: dict


def _rounded(values: np.ndarray, digits: int) -> list:
    """Nested lists of ``values`` rounded to ``digits`` decimals, with None for a value that
    is not finite."""
    values = np.round(np.asarray(values, dtype=np.float64), digits)
    out = values.tolist()
    if np.all(np.isfinite(values)):
        return out
    flat = np.asarray(values).ravel()
    bad = ~np.isfinite(flat)
    return np.where(bad, None, flat).astype(object).reshape(values.shape).tolist()


class Annotator:
    """Traces a :class:`~mukade.render.renderer.FrameRenderer`'s scene (a JIT variant) for
    the ground truth of each frame it is posed at."""

    def __init__(self, renderer: FrameRenderer, scene: Scene, depth: bool = True):
        if not renderer.jit:
            raise MukadeError(f"annotations need a JIT variant (llvm_ad_rgb or cuda_ad_rgb), "
                              f"not {renderer.variant}: it traces a ray per pixel")
        self.renderer, self.scene = renderer, scene
        mi, dr = self.mi, self.dr = renderer.mi, renderer.dr
        traj = scene.traj
        self.ids = PartIds(tuple(traj.segments(m) for m in range(traj.models)))
        self.instance_of = self.ids.models()
        mesh_of = {renderer.ids[mesh.name]: mesh for mesh in scene.meshes}
        # every face of every shape, one table: a hit's part is table[start[shape] + prim],
        # the shape by the registry index drjit gives its pointer (0: no shape)
        shapes = renderer.mi_scene.shapes()
        registry = [int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0]) for s in shapes]
        start = np.zeros(max(registry) + 1, np.uint32)
        tables, size = [np.zeros(1, np.uint16)], 1
        for shape, index in zip(shapes, registry):
            faces = self.ids.of_faces(mesh_of[shape.id()])
            start[index] = size
            tables.append(faces)
            size += len(faces)
        self._start = mi.UInt32(start)
        self._table = mi.UInt32(np.concatenate(tables).astype(np.uint32))
        self._film = None            # the pixels' centres, for a uniform render's labels
        # an adaptive render keeps what each of its samples saw: the masks come from them
        renderer.keep_samples(self.part_of, depth)
        self.depth = depth
        self._model_part = self.instance_of > 0

    def part_of(self, si, valid):
        """The part ID of each interaction (0: the ground, the sky)."""
        mi, dr = self.mi, self.dr
        shape = dr.select(valid, dr.reinterpret_array(mi.UInt32, si.shape), 0)
        base = dr.gather(mi.UInt32, self._start, shape)
        return dr.gather(mi.UInt32, self._table, dr.select(valid, base + si.prim_index, 0))

    def _first(self, ray):
        """The part ID of the first surface each ray meets (0: none) and how far it is."""
        mi, dr = self.mi, self.dr
        si = self.renderer.intersect(ray, mi.RayFlags.Minimal)
        valid = si.is_valid()
        return self.part_of(si, valid), dr.select(valid, si.t, math.inf)

    def pixels(self, camera) -> tuple[np.ndarray, np.ndarray]:
        """(part IDs (H, W) uint16, depth (H, W) float32) of the scene as it is posed now,
        through each pixel's centre."""
        mi, dr = self.mi, self.dr
        w, h = self.renderer.width, self.renderer.height
        if self._film is None:
            pixel = dr.arange(mi.UInt32, w * h)
            y = pixel // w
            self._film = (mi.Point2f(mi.Float(pixel - y * w), mi.Float(y)) + 0.5) * \
                mi.ScalarVector2f(1.0 / w, 1.0 / h)
        sensor = self.renderer.mi_scene.sensors()[0]
        ray, _ = sensor.sample_ray(0.0, 0.0, self._film, mi.Point2f(0.5))
        part, t = self._first(ray)
        view = mi.ScalarVector3f(np.asarray(camera.axes[2], dtype=np.float64).tolist())
        depth = t * dr.dot(ray.d, view)
        dr.eval(part, depth)
        return (part.numpy().astype(np.uint16).reshape(h, w),
                np.array(depth.numpy(), dtype=np.float32).reshape(h, w))

    def cast(self, origin: np.ndarray, points: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(part ID (K,), distance (K,)) of the first surface on the way from ``origin`` to
        each of ``points`` (K, 3), and each point's own distance, (K,)."""
        mi, dr = self.mi, self.dr
        offset = np.asarray(points, np.float64) - np.asarray(origin, np.float64)
        reach = np.linalg.norm(offset, axis=1)
        direction = offset / np.maximum(reach, 1e-12)[:, None]
        o = mi.Point3f(*(np.broadcast_to(np.asarray(origin, np.float32), offset.shape).T))
        d = mi.Vector3f(*direction.astype(np.float32).T)
        part, t = self._first(mi.Ray3f(o, d))
        dr.eval(part, t)
        return part.numpy().astype(np.uint16), np.array(t.numpy(), np.float64), reach

    def frame(self, f: int) -> FrameTruth:
        """Sample ``f``'s ground truth; the renderer must be posed at ``f`` (and, rendering
        adaptively, have rendered it: the masks are its samples')."""
        scene, traj = self.scene, self.scene.traj
        camera = scene.cameras[f]
        hits = self.renderer.hits
        if hits is not None:
            ids, z = hits.nearest(self._model_part)
            shape = (self.renderer.height, self.renderer.width)
            parts = ids.astype(np.uint16).reshape(shape)
            depth = None if z is None else np.asarray(z, np.float32).reshape(shape)
        else:
            parts, depth = self.pixels(camera)
        if not self.depth:
            depth = None
        instances = self.instance_of[parts]
        world = [keypoints_world(traj, m, f) for m in range(traj.models)]
        every = np.concatenate(world)
        hit, t, reach = self.cast(camera.origin, every)
        local, pixels = project(camera, every)
        models, at = [], 0
        for m, points in enumerate(world):
            k = slice(at, at + len(points))
            visibility, hidden_by = self.visibility(camera, m, local[k], pixels[k], hit[k],
                                                    t[k], reach[k], parts)
            models.append(self._model_record(m, f, points, local[k], pixels[k], visibility,
                                             instances))
            models[-1]["hidden_by"] = hidden_by.tolist()
            at += len(points)
        record = {"frame": int(f), "time_s": float(traj.time[f]),
                  "width": self.renderer.width, "height": self.renderer.height,
                  "camera": camera_record(camera), "models": models}
        return FrameTruth(parts, instances, depth, record)

    def visibility(self, camera, m: int, local: np.ndarray, pixels: np.ndarray,
                   hit: np.ndarray, t: np.ndarray, reach: np.ndarray, parts: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(K,) COCO's flag of each of model ``m``'s keypoints (2 seen, 1 hidden, 0 off the
        picture or behind the camera) and (K,) what hides each (the part ID of the first
        surface on the way to it; 0 the ground; -1 nothing).

        A keypoint is seen when nothing else lies in front of it (its ray meets its own part
        first, or nothing before the point) and the picture shows its part where it lies (the
        mask at its pixel); a tip thinner than its pixel's samples can see is hidden, though
        nothing hides it (-1). ``local``, ``pixels``: the keypoints in the camera and on the
        picture (:func:`mukade.scene.keypoints.project`); ``hit``, ``t``, ``reach``:
        :meth:`cast`'s; ``parts``: the frame's part IDs."""
        inside = (local[:, 2] > 0) & np.all(pixels >= 0, axis=1) & \
            (pixels[:, 0] < camera.width) & (pixels[:, 1] < camera.height)
        own = self.ids.of_keypoints(m)
        mine = ((hit[:, None] == own) & (own > 0)).any(axis=1)
        clear = mine | (t >= reach * (1 - REACH) - 1e-6)
        at = np.floor(np.where(inside[:, None], pixels, 0)).astype(np.int64)
        seen = parts[at[:, 1], at[:, 0]]
        shown = ((seen[:, None] == own) & (own > 0)).any(axis=1)
        flags = np.where(clear & shown, VISIBLE, OCCLUDED)
        hidden_by = np.where(clear, -1, hit.astype(np.int64))
        return (np.where(inside, flags, OUTSIDE).astype(np.int64),
                np.where(inside, hidden_by, -1))

    def _model_record(self, m: int, f: int, points: np.ndarray, local: np.ndarray,
                      pixels: np.ndarray, visibility: np.ndarray, instances: np.ndarray
                      ) -> dict:
        traj = self.scene.traj
        mask = instances == m + 1
        area = int(mask.sum())
        box = None
        if area:
            rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
            box = [int(cols[0]), int(rows[0]), int(cols[-1] - cols[0] + 1),
                   int(rows[-1] - rows[0] + 1)]
        return {"model": m, "label": str(traj.labels[m]),
                "pixels": _rounded(pixels, 4), "camera": _rounded(local, 6),
                "world": _rounded(points, 6), "visibility": visibility.tolist(),
                "stance": traj.foot_stance[m, f, :traj.segments(m)].astype(bool).tolist(),
                "bbox": box, "area": area, "segmentation": rle(mask) if area else None}


def rle(mask: np.ndarray) -> dict:
    """A mask (H, W) bool as COCO's compressed run-length encoding (pycocotools')."""
    from pycocotools import mask as coco_mask
    code = coco_mask.encode(np.asfortranarray(mask.view(np.uint8)))
    return {"size": [int(x) for x in code["size"]], "counts": code["counts"].decode("ascii")}


def camera_record(camera) -> dict:
    """A camera's calibration in OpenCV's convention: K, world -> camera [R | t] (4 x 4),
    its centre in the world, field of view and image size."""
    return {"K": intrinsics(camera).tolist(), "world_to_camera": extrinsics(camera).tolist(),
            "origin": [float(x) for x in camera.origin],
            "fov_x_deg": float(camera.fov_x_deg), "width": int(camera.width),
            "height": int(camera.height)}


def truth_contents(truth: FrameTruth, depth: bool) -> dict[str, tuple[object, dict]]:
    """{what: (content, write_image's options)} of a frame's ground truth (as
    :func:`mukade.names.truth_files` names them): its ID and depth images' pixels (H, W, 1), and its
    record's JSON bytes."""
    out: dict[str, tuple[object, dict]] = {
        "parts": (truth.parts[..., None], {}), "instances": (truth.instances[..., None], {}),
        "record": ((json.dumps(truth.record, separators=(",", ":")) + "\n").encode(), {})}
    if depth:
        out["depth"] = (truth.depth[..., None], {"channels": ("Z",), "whole": True})
    return out


def truth_writes(truth: FrameTruth, f: int, depth: bool) -> list[tuple[str, object, dict]]:
    """[(file, content, write_image's options)] of frame ``f``'s ground truth."""
    names = truth_files(f, depth)
    return [(names[what], content, options)
            for what, (content, options) in truth_contents(truth, depth).items()]


def truth_legend(traj) -> dict:
    """What a run's ground truth holds: every ID of the masks, each body plan's keypoints and
    skeleton, and the conventions."""
    ids = PartIds(tuple(traj.segments(m) for m in range(traj.models)))
    plans = sorted({traj.segments(m) for m in range(traj.models)})
    # each plan's OKS sigmas from its first model's parts (scene.keypoints.keypoint_sigmas)
    first = {}
    for m in range(traj.models):
        first.setdefault(traj.segments(m), m)
    return {
        "parts": ids.legend(traj.labels),
        "instances": [{"id": 0, "label": None}] + [
            {"id": m + 1, "label": str(traj.labels[m])} for m in range(traj.models)],
        "keypoints": {str(n): keypoint_names(n) for n in plans},
        "skeleton": {str(n): [list(e) for e in skeleton(n)] for n in plans},
        "flip_pairs": {str(n): [list(p) for p in flip_pairs(n)] for n in plans},
        "sigmas": {str(n): keypoint_sigmas(model_dimensions(traj, first[n])) for n in plans},
        "visibility": {"0": "off the picture or behind the camera",
                       "1": "hidden: behind another part or the ground (hidden_by, its ID), or "
                            "not shown at its pixel (hidden_by -1)",
                       "2": "seen: nothing in front of it, and its pixel shows its part"},
        "conventions": {
            "pixels": "continuous, (0, 0) the top left corner of the top left pixel: pixel (i, "
                      "j)'s centre is (i + 0.5, j + 0.5); a tool that puts pixel centres at "
                      "integers reads x - 0.5, y - 0.5",
            "camera": "OpenCV: x right, y down, z along the view; pixel = K (x/z, y/z, 1)",
            "world": "mukade's: z up, metres; the run starts along +y",
            "depth": "metres along the view axis (camera z) at the pixel's centre, infinite "
                     "where a pixel shows the sky",
            "masks": "16-bit PNG: part IDs (parts) and model index + 1 (instances), 0 for "
                     "neither; a pixel is the nearest part any of the frame's samples in it "
                     "saw (a uniform render: its centre's ray)"}}
