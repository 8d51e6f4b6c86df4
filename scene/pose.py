"""Posing: the trajectory's poses and joint angles -> world vertices of every part, per frame.

Each model becomes two meshes with a fixed vertex count for the whole run: ``<i>.body`` (head
and segments) and ``<i>.legs`` (bones and joint balls). :meth:`Poser.pose` fills their vertex
arrays for one sample with numpy; faces never change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mukade.sim.controllers import CONTROLLERS
from mukade.sim.gait import SIDE_SIGN
from mukade.sim.model import Dimensions
from mukade.sim.trajectory import DIMENSION_KEYS, Trajectory

from .templates import PartSet, part_set

UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class SceneMesh:
    """A mesh of the scene: name, model index (-1: none), role ('body', 'legs', 'ground',
    'lines'), faces (T, 3) int32, vertex count, linear RGB colour (None until the scene
    gives it one: the poser knows shapes, not colours), and its vertices (V, 3) float32 if it
    never moves (None: posed per frame)."""

    name: str
    model: int
    role: str
    faces: np.ndarray
    vertex_count: int
    colour: tuple[float, float, float] | None = None
    vertices: np.ndarray | None = None
    #: (T,) each face's part within its model (:func:`mukade.scene.keypoints.part_names`:
    #: the segments, then the legs); None for a mesh of no model
    parts: np.ndarray | None = None


def model_dimensions(traj: Trajectory, m: int) -> Dimensions:
    values = {k: traj.dims[k][m].item() for k in DIMENSION_KEYS}
    values["segments"] = int(values["segments"])
    return Dimensions(**values)


def _stack_faces(template_faces: np.ndarray, copies: int, vertex_count: int,
                 start: int = 0) -> np.ndarray:
    offsets = start + vertex_count * np.arange(copies)
    return (template_faces[None] + offsets[:, None, None]).reshape(-1, 3)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of (..., 3) vectors, the same products in the same order, without its
    axis handling (a third of the time on a frame's small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _right_of(forward: np.ndarray) -> np.ndarray:
    """(..., 3) the segments' right axes (x of the segment frame) from their forward axes."""
    right = np.zeros(forward.shape)
    right[..., 0], right[..., 1] = forward[..., 1], -forward[..., 0]
    return right


def segment_axes(forward: np.ndarray, pitched: bool) -> tuple[np.ndarray, ...]:
    """(..., 3) each the segments' level forward axes (their heading: the legs' yaw is about
    the vertical), right axes and up axes, from their ``forward`` axes; a run off the flat
    track may pitch them (``pitched``), the thesis' cannot (its axes are level as they are:
    the right axis is the forward one turned, up is +z)."""
    if not pitched:
        return forward, _right_of(forward), np.broadcast_to(UP, forward.shape)
    level = forward.copy()
    level[..., 2] = 0.0
    level /= np.maximum(np.linalg.norm(level, axis=-1, keepdims=True), 1e-12)
    right = _right_of(level)
    return level, right, _cross(right, forward)


def leg_points(body: np.ndarray, forward: np.ndarray, angles: np.ndarray,
               dims: Dimensions, axes: tuple[np.ndarray, np.ndarray] | None = None
               ) -> np.ndarray:
    """(..., n, 2, 4, 3) hip, end of L0, knee and foot tip of every leg, by forward kinematics
    of the joint angles. body, forward : (..., n, 3); angles : (..., n, 2, 3); ``axes``: the
    segments' (right, up) axes where they roll or pitch (physics legs), else the level
    frame's (right of ``forward``, and +z)."""
    right, up = (_right_of(forward), UP) if axes is None else axes
    out = SIDE_SIGN[:, None] * right[..., None, :]                        # (..., n, 2, 3)
    yaw, q1, q2 = angles[..., 0], angles[..., 1], angles[..., 2]
    d = np.cos(yaw)[..., None] * out + np.sin(yaw)[..., None] * forward[..., None, :]
    lift = up if axes is None else up[..., None, :]
    hip = body[..., None, :] + dims.hip_offset * out
    coxa = hip + dims.coxa_length * d
    knee = coxa + dims.femur_length * (np.cos(q1)[..., None] * d + np.sin(q1)[..., None] * lift)
    q12 = q1 + q2
    foot = knee + dims.tibia_length * (np.cos(q12)[..., None] * d
                                       + np.sin(q12)[..., None] * lift)
    return np.stack([hip, coxa, knee, foot], axis=-2)


def quaternion_axes(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., 3) each: the right (x), forward (y) and up (z) axes of unit quaternions (..., 4),
    w, x, y, z (the columns of their rotation matrices)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    right = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], -1)
    forward = np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], -1)
    up = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], -1)
    return right, forward, up


def orientation(traj: Trajectory, m: int, f: int | None = None) -> np.ndarray | None:
    """(F, n, 4) model ``m``'s segments' orientations where they are their own (a controller
    that rolls them, physics: the frame its legs' angles are in), else None: their legs hang
    from the level frame of their heading, which the poses take from ``body_forward`` (the
    trajectory's quaternion of it is the same frame, to 1e-15); with ``f``, (n, 4) at sample
    ``f`` alone (a frame's work does not grow with the run's length)."""
    q = traj.body_orientation
    if q is None or (traj.legs is not None and not CONTROLLERS[str(traj.legs[m])].rolls):
        return None
    q = q[m, slice(None) if f is None else f, :traj.segments(m)]
    return q if np.isfinite(q).all() else None


class _GroupPoser:
    """Poses the models of one build (the same dimensions, so the same templates) together:
    every array has the models as its first axis, so a frame costs one set of numpy calls per
    build rather than per model."""

    def __init__(self, traj: Trajectory, models: list[int]):
        self.models = models
        self.own = self._oriented(traj, models)
        self.dims = model_dimensions(traj, models[0])
        self.n = self.dims.segments
        self.parts: PartSet = part_set(self.dims)
        p = self.parts
        vs, vh = len(p.segment.vertices), len(p.head.vertices)
        vb, vj = len(p.bone.vertices), len(p.ball.vertices)
        n = self.n
        self.body_faces = np.concatenate([
            p.head.faces, _stack_faces(p.segment.faces, n, vs, start=vh)]).astype(np.int32)
        self.body_count = vh + n * vs
        bones = n * 2 * 3
        self.legs_faces = np.concatenate([
            _stack_faces(p.bone.faces, bones, vb),
            _stack_faces(p.ball.faces, bones, vj, start=bones * vb)]).astype(np.int32)
        self.legs_count = bones * (vb + vj)
        # each face's part: the head is segment 0's; a leg's bones and balls are its own
        # (bone or ball k of the leg of segment i, side s is number (2 i + s) 3 + joint)
        fb, fj = len(p.bone.faces), len(p.ball.faces)
        self.body_parts = np.concatenate([np.zeros(len(p.head.faces), np.int32),
                                          np.repeat(np.arange(n, dtype=np.int32),
                                                    len(p.segment.faces))])
        leg_of_bone = np.arange(bones, dtype=np.int32) // 3
        self.legs_parts = n + np.concatenate([np.repeat(leg_of_bone, fb),
                                              np.repeat(leg_of_bone, fj)])
        self.bone_radius = np.array(p.bone_radius)[:, None]               # per bone
        self.joint_radius = np.array(p.joint_radius)[:, None, None]
        self.up = np.broadcast_to(UP, (len(models), n, 3))

    @staticmethod
    def _oriented(traj: Trajectory, models: list[int]) -> np.ndarray | None:
        """(G,) which of the group's models have their segments' orientations (physics
        legs), or None where none has."""
        if traj.body_orientation is None:
            return None
        own = np.array([orientation(traj, m) is not None for m in models])
        return own if own.any() else None

    def pose(self, traj: Trajectory, f: int) -> tuple[np.ndarray, np.ndarray]:
        """(G, body vertices, 3) and (G, legs vertices, 3) float32 of the group's models."""
        n, p, g = self.n, self.parts, len(self.models)
        body = traj.body_position[self.models, f, :n]                       # (G, n, 3)
        forward = traj.body_forward[self.models, f, :n]
        level, right, up = segment_axes(forward, traj.world is not None)
        legs_axes, own = None, self.own
        if own is not None:               # physics legs: each segment's frame as MuJoCo has it
            qr, qf, qu = quaternion_axes(np.where(own[:, None, None], traj.body_orientation[
                self.models, f, :n], np.array([1.0, 0.0, 0.0, 0.0])))
            o = own[:, None, None]
            right, forward, level = (np.where(o, qr, right), np.where(o, qf, forward),
                                     np.where(o, qf, level))
            legs_axes = (right, np.where(o, qu, UP))
            up = np.where(o, qu, up)
        frames = np.stack([right, forward, up], axis=-2)                    # (G, n, 3, 3)
        segs = body[..., None, :] + p.segment.vertices @ frames
        head = body[:, 0, None, :] + p.head.vertices @ frames[:, 0]
        body_v = np.concatenate([head, segs.reshape(g, -1, 3)], axis=1)

        pts = leg_points(body, level, traj.joint_angles[self.models, f, :n], self.dims,
                         legs_axes)
        start, end = pts[..., :3, :], pts[..., 1:, :]                       # (G, n, 2, 3, 3)
        axis = end - start
        length = np.linalg.norm(axis, axis=-1, keepdims=True)
        # every bone of a leg lies in the vertical plane of its L0 direction: the plane's
        # horizontal normal is a side axis shared by the three bones
        reach = pts[..., 3, :] - pts[..., 0, :]
        side = np.zeros(reach.shape)                                       # UP x reach
        side[..., 0], side[..., 1] = 0.0 - reach[..., 1], reach[..., 0]
        if legs_axes is not None:         # a rolled segment's legs: its own up x reach
            side = np.where(own[:, None, None, None], _cross(legs_axes[1][..., None, :], reach),
                            side)
        side /= np.maximum(np.linalg.norm(side, axis=-1, keepdims=True), 1e-12)
        side = np.broadcast_to(side[..., None, :], axis.shape)
        x = axis / np.maximum(length, 1e-12)
        z = _cross(x, side)
        # each bone's frame, rows scaled: template x runs along the bone, y and z are radii
        frames = np.stack([length * x, self.bone_radius * side, self.bone_radius * z],
                          axis=-2)                                          # (G, n, 2, 3, 3, 3)
        bones = start[..., None, :] + p.bone.vertices @ frames
        joints = start[..., None, :] + self.joint_radius * p.ball.vertices
        legs_v = np.concatenate([bones.reshape(g, -1, 3), joints.reshape(g, -1, 3)], axis=1)
        return body_v.astype(np.float32), legs_v.astype(np.float32)


class Poser:
    """Poses every model of a trajectory; ``meshes`` lists the meshes it fills, model by
    model."""

    def __init__(self, traj: Trajectory):
        self.traj = traj
        builds: dict[Dimensions, list[int]] = {}
        for m in range(traj.models):
            builds.setdefault(model_dimensions(traj, m), []).append(m)
        self.groups = [_GroupPoser(traj, models) for models in builds.values()]
        group_of = {m: group for group in self.groups for m in group.models}
        self.meshes = []
        for m in range(traj.models):
            group = group_of[m]
            self.meshes.append(SceneMesh(f"{m}.body", m, "body", group.body_faces,
                                         group.body_count, parts=group.body_parts))
            self.meshes.append(SceneMesh(f"{m}.legs", m, "legs", group.legs_faces,
                                         group.legs_count, parts=group.legs_parts))

    def pose(self, f: int) -> dict[str, np.ndarray]:
        """{mesh name: (V, 3) float32 world vertices} at sample ``f``."""
        out = {}
        for group in self.groups:
            body, legs = group.pose(self.traj, f)
            for i, m in enumerate(group.models):
                out[f"{m}.body"], out[f"{m}.legs"] = body[i], legs[i]
        return {spec.name: out[spec.name] for spec in self.meshes}
