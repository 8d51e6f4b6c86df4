"""Keypoints of every model, for pose trackers: where each named point of a body is in the
world, in the camera and on the picture, from the same trajectory and camera the renderer
uses.

A model's keypoints, in this order (``keypoint_names``):

- ``head``: the front end of the head's shell; ``tail``: the rear end of the last segment;
- ``segmentNN``: each segment's centre;
- ``segmentNN_SIDE_L0``, ``_L1``, ``_L2``: each leg's three joints (the hip, where L0 yaws;
  the end of the coxa, where L1 pitches; the knee, where L2 bends), and ``segmentNN_SIDE_foot``
  its tip, the trajectory's ``foot_position``.

The skeleton (``skeleton``) joins the head, the segments' centres and the tail in a chain,
each segment's centre to its legs' hips, and each leg's joints to its foot. Camera
coordinates follow OpenCV's (x right, y down, z along the view), so that ``intrinsics`` and
``extrinsics`` are the matrices a tracker's calibration takes: a point at camera
coordinates (x, y, z) lands on pixel (fx x / z + cx, fy y / z + cy), pixel (0, 0) the top
left pixel's corner, as :meth:`mukade.scene.camera.Camera.project` puts it.

Parts, for masks and visibility: each model's segments (``segmentNN``, the head's shell
being segment 0's) and legs (``segmentNN_SIDE``), numbered through all models from 1 by
:class:`PartIds` (0: no model, the ground or the sky). A keypoint belongs to its segment or
its leg; a hip (``L0``) to both, as it is where the leg meets the segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mukade.sim.model import Dimensions
from mukade.sim.trajectory import Trajectory

from .camera import Camera
from .pose import (
    SceneMesh,
    leg_points,
    model_dimensions,
    orientation,
    quaternion_axes,
    segment_axes,
)
from .templates import body_ends, part_set

SIDES = ("left", "right")
JOINTS = ("L0", "L1", "L2", "foot")


def keypoint_names(segments: int) -> list[str]:
    """The keypoints of a model of ``segments`` segments, in their order."""
    names = ["head", "tail"] + [f"segment{i:02d}" for i in range(segments)]
    names += [f"segment{i:02d}_{side}_{joint}" for i in range(segments) for side in SIDES
              for joint in JOINTS]
    return names


def keypoint_count(segments: int) -> int:
    """How many keypoints a model of ``segments`` segments has (:func:`keypoint_names`)."""
    return 2 + segments * (1 + len(SIDES) * len(JOINTS))


def segments_of(keypoints: int) -> int:
    """The segments of a model of ``keypoints`` keypoints (the inverse of
    :func:`keypoint_count`)."""
    return (keypoints - 2) // (1 + len(SIDES) * len(JOINTS))


def keypoint_subset(segments: int, every: int | None = None) -> list[int]:
    """Indices into :func:`keypoint_names` of the keypoints the trackers' files hold: all of
    them (``every`` None), or a reduced set: the head and the tail, every ``every``-th
    segment's centre from the head (and the last segment's), and those segments' feet."""
    if every is None:
        return list(range(keypoint_count(segments)))
    index = {name: k for k, name in enumerate(keypoint_names(segments))}
    kept = sorted(set(range(0, segments, every)) | {segments - 1})
    return ([index["head"], index["tail"]] + [index[f"segment{i:02d}"] for i in kept]
            + [index[f"segment{i:02d}_{side}_foot"] for i in kept for side in SIDES])


def subset_edges(segments: int, every: int | None, edges: list[tuple[int, int]]
                 ) -> list[tuple[int, int]]:
    """``edges`` between keypoints (of the full set) as edges of the subset (positions in
    :func:`keypoint_subset`); the reduced set's own skeleton where ``edges`` is its
    :func:`skeleton`: the chain head, centres, tail, and each kept centre to its feet."""
    subset = keypoint_subset(segments, every)
    where = {k: j for j, k in enumerate(subset)}
    if every is None or edges != skeleton(segments):
        return [(where[a], where[b]) for a, b in edges if a in where and b in where]
    names = keypoint_names(segments)
    kept = [names[k] for k in subset]
    centres = [j for j, name in enumerate(kept) if name.startswith("segment") and "_" not in name]
    chain = [kept.index("head"), *centres, kept.index("tail")]
    out = list(zip(chain, chain[1:]))
    for j in centres:
        out += [(j, kept.index(f"{kept[j]}_{side}_foot")) for side in SIDES]
    return out


def flip_pairs(segments: int) -> list[tuple[int, int]]:
    """Each left keypoint with its right partner, as pairs of indices into
    :func:`keypoint_names` (what a mirrored picture swaps)."""
    index = {name: k for k, name in enumerate(keypoint_names(segments))}
    return [(index[f"segment{i:02d}_left_{j}"], index[f"segment{i:02d}_right_{j}"])
            for i in range(segments) for j in JOINTS]


#: the object keypoint similarity (COCO's OKS) of a keypoint off by its part's radius
OKS_AT_RADIUS = 0.5
#: the tightest sigma: COCO's for a person's eyes, its smallest (its keypoint evaluation's
#: sigmas run from 0.025 to 0.107); a thin leg's joints would be tighter than a pixel
SIGMA_FLOOR = 0.025


def part_radii(dims: Dimensions) -> np.ndarray:
    """(K,) the radius of the part each keypoint marks, metres, as the meshes build it: a
    segment's centre, half the segment's smaller side seen from above; the head's and the
    tail's ends, a quarter of a segment's width (they are the shell's tips); a joint, its
    ball's radius; a foot, the tibia's tip."""
    parts = part_set(dims)
    seg_len = max(dims.segment_length, 1.15 * dims.segment_spacing)
    centre, end = 0.5 * min(dims.segment_width, seg_len), 0.25 * dims.segment_width
    leg = [*parts.joint_radius, 0.6 * parts.bone_radius[2]]          # L0, L1, L2, foot
    n = dims.segments
    return np.array([end, end] + [centre] * n + leg * (n * len(SIDES)), dtype=np.float64)


def top_area(dims: Dimensions) -> float:
    """A model's area seen from above, m^2: its segments' ellipses, the head's shell and its
    legs' bones (COCO's object scale is the square root of an object's area)."""
    parts = part_set(dims)
    seg_len = max(dims.segment_length, 1.15 * dims.segment_spacing)
    body = dims.segments * np.pi / 4 * dims.segment_width * seg_len
    head = np.pi * 0.42 * dims.segment_width * 0.75 * dims.segment_spacing
    bones = (dims.coxa_length, dims.femur_length, dims.tibia_length)
    legs = 2 * dims.segments * sum(2 * r * b for r, b in zip(parts.bone_radius, bones))
    return float(body + head + legs)


def keypoint_sigmas(dims: Dimensions) -> list[float]:
    """COCO's per-keypoint OKS sigmas of a model, from each part's size: a keypoint off by
    the radius of the part it marks (:func:`part_radii`) scores :data:`OKS_AT_RADIUS`, at
    the model's own scale, the square root of its area from above (:func:`top_area`). With
    COCO's OKS = exp(-d^2 / (2 s^2 (2 sigma)^2)) that is sigma = r / (2 s sqrt(2 ln 2)),
    but never below :data:`SIGMA_FLOOR`. The frames' masks give each annotation's own area,
    which is what COCOeval scales by."""
    k = part_radii(dims) / np.sqrt(top_area(dims))
    sigma = k / (2.0 * np.sqrt(-2.0 * np.log(OKS_AT_RADIUS)))
    return [float(x) for x in np.maximum(sigma, SIGMA_FLOOR)]


def skeleton(segments: int) -> list[tuple[int, int]]:
    """The skeleton's edges as pairs of indices into :func:`keypoint_names`: a tree."""
    names = keypoint_names(segments)
    index = {name: k for k, name in enumerate(names)}
    chain = ["head"] + [f"segment{i:02d}" for i in range(segments)] + ["tail"]
    edges = [(index[a], index[b]) for a, b in zip(chain, chain[1:])]
    for i in range(segments):
        for side in SIDES:
            leg = [f"segment{i:02d}"] + [f"segment{i:02d}_{side}_{j}" for j in JOINTS]
            edges += [(index[a], index[b]) for a, b in zip(leg, leg[1:])]
    return edges


def part_names(segments: int) -> list[str]:
    """A model's parts in their order: the segments, then the legs (segment by segment, left
    before right), as the meshes' ``parts`` number them."""
    return [f"segment{i:02d}" for i in range(segments)] + [
        f"segment{i:02d}_{side}" for i in range(segments) for side in SIDES]


def keypoint_parts(segments: int) -> np.ndarray:
    """(K, 2) the parts (indices into :func:`part_names`) each keypoint belongs to, -1 where
    it belongs to one only."""
    n = segments
    own = [(0, -1), (n - 1, -1)] + [(i, -1) for i in range(n)]
    for i in range(n):
        for s in range(len(SIDES)):
            leg = n + 2 * i + s
            own += [(leg, i)] + [(leg, -1)] * (len(JOINTS) - 1)
    return np.array(own, dtype=np.int64)


@dataclass(frozen=True)
class PartIds:
    """The ID of every part of every model in masks: model ``m``'s parts are ``first[m]``
    onwards, in :func:`part_names` order; 0 is no model."""

    segments: tuple[int, ...]

    @property
    def first(self) -> np.ndarray:
        return 1 + np.concatenate([[0], np.cumsum([3 * n for n in self.segments])[:-1]])

    @property
    def count(self) -> int:
        """Every ID there is, 0 included."""
        return 1 + 3 * sum(self.segments)

    def of_faces(self, mesh: SceneMesh) -> np.ndarray:
        """(T,) the part ID of each face of a scene mesh (0 for the ground and its lines)."""
        if mesh.parts is None or mesh.model < 0:
            return np.zeros(len(mesh.faces), np.uint16)
        return (self.first[mesh.model] + mesh.parts).astype(np.uint16)

    def models(self) -> np.ndarray:
        """(count,) the instance ID (model + 1; 0 none) of each part ID."""
        out = np.zeros(self.count, np.uint16)
        for m, (start, n) in enumerate(zip(self.first, self.segments)):
            out[start:start + 3 * n] = m + 1
        return out

    def of_keypoints(self, m: int) -> np.ndarray:
        """(K, 2) the part IDs each of model ``m``'s keypoints belongs to (0: none)."""
        own = keypoint_parts(self.segments[m])
        return np.where(own >= 0, self.first[m] + own, 0).astype(np.uint16)

    def legend(self, labels) -> list[dict]:
        """Every part ID with its model, the model's label and the part's name and kind."""
        rows = [{"id": 0, "model": None, "label": None, "part": "none", "kind": "background"}]
        for m, (start, n) in enumerate(zip(self.first, self.segments)):
            for k, name in enumerate(part_names(n)):
                rows.append({"id": int(start + k), "model": m, "label": str(labels[m]),
                             "part": name, "kind": "body" if k < n else "leg"})
        return rows


def keypoints_world(traj: Trajectory, m: int, f: int) -> np.ndarray:
    """(K, 3) model ``m``'s keypoints at sample ``f``, world coordinates (metres)."""
    n = traj.segments(m)
    dims = model_dimensions(traj, m)
    body = traj.body_position[m, f, :n]
    forward = traj.body_forward[m, f, :n]
    q = orientation(traj, m, f)
    if q is None:
        level, _, _ = segment_axes(forward, traj.world is not None)
        legs = leg_points(body, level, traj.joint_angles[m, f, :n], dims)  # (n, 2, 4, 3)
    else:                                     # the segments' own frames, as physics has them
        right, ahead, up = quaternion_axes(q)
        legs = leg_points(body, ahead, traj.joint_angles[m, f, :n], dims, (right, up))
    ahead, behind = body_ends(dims)
    ends = np.stack([body[0] + ahead * forward[0], body[-1] - behind * forward[-1]])
    return np.concatenate([ends, body, legs.reshape(-1, 3)])


def intrinsics(camera: Camera) -> np.ndarray:
    """(3, 3) the camera matrix K: focal length in pixels, the principal point at the
    image's centre."""
    f = camera.focal
    return np.array([[f, 0.0, 0.5 * camera.width], [0.0, f, 0.5 * camera.height],
                     [0.0, 0.0, 1.0]])


def extrinsics(camera: Camera) -> np.ndarray:
    """(4, 4) world -> camera coordinates in OpenCV's axes (x right, y down, z along the
    view): mukade's camera frame (left, up, dir) with its first two axes turned round."""
    flip = np.diag([-1.0, -1.0, 1.0, 1.0])
    return flip @ camera.world_to_camera()


def project(camera: Camera, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points (K, 3) -> their camera coordinates (K, 3, OpenCV's axes) and pixels (K, 2)."""
    points = np.asarray(points, dtype=np.float64)
    local = (np.concatenate([points, np.ones((len(points), 1))], axis=1)
             @ extrinsics(camera).T)[:, :3]
    z = np.where(np.abs(local[:, 2]) > 1e-12, local[:, 2], 1e-12)
    pixels = (local[:, :2] / z[:, None]) @ intrinsics(camera)[:2, :2].T \
        + intrinsics(camera)[:2, 2]
    return local, pixels
