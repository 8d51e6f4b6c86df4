"""glTF 2.0 (binary .glb) for Blender, Unity and other tools, written with pygltflib.

Conventions of every file written here:

- **y up.** glTF's axes are mukade's turned +90 degrees about x: a point at mukade's
  ``(x, y, z)`` (z up, travel along +y) is at glTF's ``(x, z, -y)``, so the ground is the
  glTF xz plane and the models travel along -z. Blender's importer turns it back (its z up is
  mukade's z up). Metres, as in the trajectory.
- **Materials**: one per model and part (``A_body``, ``A_legs``) plus ``ground`` and
  ``lines``, a metallic-roughness material whose base colour is the linear RGB colour the
  renderer uses (glTF colours are linear; nothing is written as vertex colours).
- **Vertex normals** on every mesh (area-weighted face normals, unit length).
- **Names** carry the models' labels, joined to the part by ``_``: ``A_body``, ``A_legs``,
  ``ground``, ``lines`` in a per-frame file; ``A``, ``A_segment00``, ``A_head``,
  ``A_segment00_left_L0`` ... in ``animation.glb``. They survive the major loaders unchanged:
  three.js's animation bindings strip ``.``, ``:``, ``/``, ``[`` and ``]`` from node names and
  turn whitespace into ``_``, and Unity's animation paths split at ``/``, so a label's
  whitespace is written ``_`` and those characters ``-`` (:func:`model_tokens`). Every node
  name is unique: a model whose names would meet another's gets ``-2``, ``-3`` ... after its
  label.

:func:`frame_glb` writes one posed frame. :func:`animation_glb` writes a whole run as one
animated file: the ground and lines once, and per model a hierarchy of nodes (each segment a
node; each leg's L0, L1 and L2 joints child nodes of their segment, rotated by the
trajectory's joint angles, and a ``foot`` node at the tibia's tip) animated by glTF channels
at the run's sample times. The meshes are the renderer's part templates, each stored once per
model and instanced by every node that shows it.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pygltflib as gl

from mukade.sim.gait import SIDE_SIGN
from mukade.sim.trajectory import Trajectory

from .pose import model_dimensions, orientation, quaternion_axes, segment_axes
from .templates import Template, part_set

#: mukade (z up) -> glTF (y up): a point (x, y, z) becomes (x, z, -y)
Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
SIDES = ("left", "right")
JOINTS = ("L0", "L1", "L2")
BONES = ("coxa", "femur", "tibia")
GENERATOR = "mukade"
#: joins the levels of a name: a model's token, then its part (``A_segment07_left_L1``)
SEP = "_"
#: the names of the static parts, which no model may take
STATICS = ("ground", "lines")
#: characters that three.js's bindings strip from node names (``PropertyBinding.
#: sanitizeNodeName``; it turns whitespace into ``_``) or where Unity's animation paths split
_RESERVED = re.compile(r"[.:/\[\]]")


def name_token(label: str) -> str:
    """A label as glTF names carry it: whitespace as ``_``, ``.:/[]`` as ``-``."""
    return _RESERVED.sub("-", re.sub(r"\s", SEP, label))


def model_names(token: str, segments: int) -> set[str]:
    """Every name a model's nodes take: in ``animation.glb`` and in a frame's file."""
    names = {token, part_name(token, "head"), part_name(token, "body"),
             part_name(token, "legs")}
    for i in range(segments):
        names.add(part_name(token, f"segment{i:02d}"))
        for side in SIDES:
            names.update(part_name(token, f"segment{i:02d}", side, joint)
                         for joint in (*JOINTS, "foot"))
    return names


def model_tokens(labels: Sequence[str], segments: Sequence[int]) -> list[str]:
    """Each model's token, the first level of all its names (:func:`name_token` of its
    label), such that no two models' names meet, nor a static part's: a model whose names
    would meet an earlier one's (labels ``A`` and ``A segment00``: ``A_segment00`` would be
    both a segment and a model) gets ``-2``, ``-3`` ... after its label."""
    taken = set(STATICS)
    tokens: list[str] = []
    for label, n in zip(labels, segments, strict=True):
        base = name_token(str(label))
        token, k = base, 1
        while not taken.isdisjoint(names := model_names(token, int(n))):
            k += 1
            token = f"{base}-{k}"
        taken |= names
        tokens.append(token)
    return tokens


def trajectory_tokens(traj: Trajectory) -> list[str]:
    """:func:`model_tokens` of a trajectory's models."""
    return model_tokens([str(x) for x in traj.labels],
                        [traj.segments(m) for m in range(traj.models)])


def part_name(token: str, *levels: str) -> str:
    """``part_name("A", "segment07", "left", "L1")`` -> ``A_segment07_left_L1``."""
    return SEP.join((token, *levels))


def to_y_up(points: np.ndarray) -> np.ndarray:
    """(..., 3) mukade points or directions -> glTF's y-up axes."""
    return np.asarray(points, np.float64) @ Y_UP.T


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) unit area-weighted vertex normals (a vertex on no face points up, glTF +y)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])   # twice the area
    normals = np.zeros_like(v)
    for k in range(3):
        np.add.at(normals, f[:, k], face_n)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    up = np.zeros_like(v)
    up[:, 1] = 1.0
    return np.where(length > 1e-12, normals / np.maximum(length, 1e-300), up)


def quaternions(matrices: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices -> (n, 4) unit quaternions (x, y, z, w), signs chosen so
    that consecutive ones are on the same side (glTF interpolates without taking the short
    way itself)."""
    m = np.asarray(matrices, np.float64)
    n = len(m)
    q = np.empty((n, 4))
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    # Shepperd: take the largest of w, x, y, z as the pivot, for accuracy
    pivots = np.stack([trace, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1).argmax(axis=1)
    for pivot in range(4):
        sel = pivots == pivot
        if not sel.any():
            continue
        r = m[sel]
        if pivot == 0:
            s = 2.0 * np.sqrt(1.0 + trace[sel])
            q[sel] = np.stack([(r[:, 2, 1] - r[:, 1, 2]) / s, (r[:, 0, 2] - r[:, 2, 0]) / s,
                               (r[:, 1, 0] - r[:, 0, 1]) / s, 0.25 * s], axis=1)
        else:
            i = pivot - 1
            j, k = (i + 1) % 3, (i + 2) % 3
            s = 2.0 * np.sqrt(1.0 + r[:, i, i] - r[:, j, j] - r[:, k, k])
            out = np.empty((len(r), 4))
            out[:, i] = 0.25 * s
            out[:, j] = (r[:, j, i] + r[:, i, j]) / s
            out[:, k] = (r[:, k, i] + r[:, i, k]) / s
            out[:, 3] = (r[:, k, j] - r[:, j, k]) / s
            q[sel] = out
    return continuous(q / np.linalg.norm(q, axis=1, keepdims=True))


def continuous(q: np.ndarray) -> np.ndarray:
    """Flip the sign of quaternions (n, 4) so that each is within 90 degrees of the last."""
    q = np.array(q, np.float64)
    flips = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return q * sign[:, None]


def axis_quaternions(axis: int, angles: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions of rotations by ``angles`` about the x, y or z axis (0, 1, 2)."""
    angles = np.asarray(angles, np.float64)
    q = np.zeros((len(angles), 4))
    q[:, axis] = np.sin(0.5 * angles)
    q[:, 3] = np.cos(0.5 * angles)
    return continuous(q)


class GlbBuilder:
    """Accumulates one glTF asset and its binary buffer."""

    def __init__(self, generator: str = GENERATOR):
        self.gltf = gl.GLTF2(asset=gl.Asset(version="2.0", generator=generator))
        self.blob = bytearray()
        self._materials: dict[str, int] = {}

    def _view(self, data: bytes, target: int | None) -> int:
        self.blob.extend(b"\0" * (-len(self.blob) % 4))
        self.gltf.bufferViews.append(gl.BufferView(buffer=0, byteOffset=len(self.blob),
                                                   byteLength=len(data), target=target))
        self.blob.extend(data)
        return len(self.gltf.bufferViews) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int | None = None,
                 bounds: bool = False) -> int:
        """An accessor over ``array`` (float32, or uint16/uint32 indices); ``bounds`` writes
        min and max (POSITION and animation inputs need them)."""
        array = np.ascontiguousarray(array)
        component = {np.dtype(np.float32): gl.FLOAT, np.dtype(np.uint32): gl.UNSIGNED_INT,
                     np.dtype(np.uint16): gl.UNSIGNED_SHORT}[array.dtype]
        view = self._view(array.tobytes(), target)
        count = len(array)
        acc = gl.Accessor(bufferView=view, componentType=component, count=count, type=kind)
        if bounds:
            flat = array.reshape(count, -1)
            acc.min = [float(x) for x in flat.min(axis=0)]
            acc.max = [float(x) for x in flat.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def material(self, name: str, rgb: Sequence[float]) -> int:
        """A matte material with linear base colour ``rgb`` (one per name)."""
        if name not in self._materials:
            pbr = gl.PbrMetallicRoughness(baseColorFactor=[float(c) for c in rgb] + [1.0],
                                          metallicFactor=0.0, roughnessFactor=1.0)
            self.gltf.materials.append(gl.Material(name=name, pbrMetallicRoughness=pbr))
            self._materials[name] = len(self.gltf.materials) - 1
        return self._materials[name]

    def mesh(self, name: str, vertices: np.ndarray, faces: np.ndarray, material: int) -> int:
        """A triangle mesh of glTF-frame ``vertices`` (V, 3) with its vertex normals."""
        v = np.asarray(vertices, np.float64)
        faces = np.asarray(faces)
        index_type = np.uint16 if len(v) <= 65535 else np.uint32
        attributes = gl.Attributes(
            POSITION=self.accessor(v.astype(np.float32), gl.VEC3, gl.ARRAY_BUFFER, bounds=True),
            NORMAL=self.accessor(vertex_normals(v, faces).astype(np.float32), gl.VEC3,
                                 gl.ARRAY_BUFFER))
        indices = self.accessor(faces.astype(index_type).ravel(), gl.SCALAR,
                                gl.ELEMENT_ARRAY_BUFFER)
        self.gltf.meshes.append(gl.Mesh(name=name, primitives=[
            gl.Primitive(attributes=attributes, indices=indices, material=material)]))
        return len(self.gltf.meshes) - 1

    def node(self, name: str, mesh: int | None = None, translation=None, rotation=None,
             children: Sequence[int] = ()) -> int:
        node = gl.Node(name=name, mesh=mesh, children=list(children))
        if translation is not None:
            node.translation = [float(x) for x in translation]
        if rotation is not None:
            node.rotation = [float(x) for x in rotation]
        self.gltf.nodes.append(node)
        return len(self.gltf.nodes) - 1

    def to_bytes(self, roots: Sequence[int], extras: dict | None = None) -> bytes:
        self.gltf.scenes = [gl.Scene(name="mukade", nodes=list(roots), extras=extras or {})]
        self.gltf.scene = 0
        self.blob.extend(b"\0" * (-len(self.blob) % 4))
        self.gltf.buffers = [gl.Buffer(byteLength=len(self.blob))]
        self.gltf.set_binary_blob(bytes(self.blob))
        return b"".join(self.gltf.save_to_bytes())


@dataclass(frozen=True)
class Part:
    """A mesh of a posed frame: name (``A_body``), mukade-frame vertices (V, 3), faces (T, 3)
    and linear RGB colour."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    colour: tuple[float, float, float]


def frame_glb(parts: Sequence[Part]) -> bytes:
    """One posed frame: a node, mesh and material per part, y up."""
    b = GlbBuilder()
    roots = [b.node(p.name, mesh=b.mesh(p.name, to_y_up(p.vertices), p.faces,
                                        b.material(p.name, p.colour)))
             for p in parts]
    return b.to_bytes(roots)


def _bone_mesh(parts, k: int, length: float) -> Template:
    """Bone ``k`` of a leg in its joint's frame: the tapered rod along +x (``length``) and the
    joint's ball at the origin, as the renderer poses them."""
    radius = parts.bone_radius[k]
    rod = parts.bone.vertices * np.array([length, radius, radius])
    ball = parts.ball.vertices * parts.joint_radius[k]
    faces = np.concatenate([parts.bone.faces, parts.ball.faces + len(rod)])
    return Template(np.concatenate([rod, ball]), faces)


def animation_glb(traj: Trajectory, colours: Sequence[tuple[float, float, float]],
                  leg_colours: Sequence[tuple[float, float, float]],
                  statics: Sequence[Part] = ()) -> bytes:
    """The whole run as one animated glTF: ``statics`` (the ground and lines) once, and each
    model's segments and legs as nodes animated at ``traj.time``."""
    b = GlbBuilder()
    times = b.accessor(np.asarray(traj.time, np.float32), gl.SCALAR, bounds=True)
    channels: list[tuple[int, str, np.ndarray]] = []
    roots = [b.node(p.name, mesh=b.mesh(p.name, to_y_up(p.vertices), p.faces,
                                        b.material(p.name, p.colour)))
             for p in statics]
    tokens = trajectory_tokens(traj)
    for m in range(traj.models):
        roots.append(_model_node(b, traj, m, tokens[m], colours[m], leg_colours[m], channels))
    _animate(b, times, channels)
    # what a viewer needs to play the whole run (Blender keeps its own frame range on import;
    # it copies these onto its scene as custom properties, which README's recipe reads)
    extras = {"mukade": {"fps": float(traj.fps), "duration_s": float(traj.time[-1] - traj.time[0]),
                         "samples": int(traj.samples)}}
    return b.to_bytes(roots, extras)


def _model_node(b: GlbBuilder, traj: Trajectory, m: int, token: str, colour, leg_colour,
                channels: list) -> int:
    """Model ``m``'s node: its segments (each with its legs), their motion added to
    ``channels``."""
    dims = model_dimensions(traj, m)
    n = dims.segments
    parts = part_set(dims)
    body_mat = b.material(part_name(token, "body"), colour)
    legs_mat = b.material(part_name(token, "legs"), leg_colour)
    segment_mesh = b.mesh(part_name(token, "segment"), parts.segment.vertices,
                          parts.segment.faces, body_mat)
    head_mesh = b.mesh(part_name(token, "head"), parts.head.vertices, parts.head.faces,
                       body_mat)
    lengths = (dims.coxa_length, dims.femur_length, dims.tibia_length)
    bone_meshes = []
    for k, bone in enumerate(BONES):
        t = _bone_mesh(parts, k, lengths[k])
        bone_meshes.append(b.mesh(part_name(token, bone), t.vertices, t.faces, legs_mat))

    body = traj.body_position[m, :, :n]                       # (F, n, 3)
    forward = traj.body_forward[m, :, :n]
    pitched = traj.world is not None
    # a segment's node keeps the frame its legs' angles are in: level axes (IK and FK legs yaw
    # about the vertical), or the segment's own as physics integrates it; off the flat track
    # its body's mesh hangs from a child node that pitches it out of that frame
    q = orientation(traj, m)
    if q is None:
        level, right, _ = segment_axes(forward, pitched)
        up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), right.shape)
        pitch = np.arcsin(np.clip(forward[..., 2], -1.0, 1.0))    # (F, n), nose up
    else:
        right, level, up = quaternion_axes(q)
        pitch = np.arcsin(np.clip(np.sum(forward * up, axis=-1), -1.0, 1.0))
    frames = np.stack([right, level, up], axis=-1)            # columns: the segment axes
    angles = traj.joint_angles[m, :, :n]                      # (F, n, 2, 3)
    segments = []
    for i in range(n):
        shell = [b.node(part_name(token, "head"), mesh=head_mesh)] if i == 0 else []
        children = [] if pitched else shell
        for side in range(len(SIDES)):
            children.append(_leg_node(b, token, i, side, bone_meshes, lengths,
                                      dims.hip_offset, angles[:, i, side], channels))
        if pitched:
            body_node = b.node(part_name(token, f"segment{i:02d}", "body"), mesh=segment_mesh,
                               children=shell)
            half = 0.5 * pitch[:, i]
            channels.append((body_node, "rotation", np.stack(
                [np.sin(half), np.zeros_like(half), np.zeros_like(half), np.cos(half)], -1)))
            children.append(body_node)
        node = b.node(part_name(token, f"segment{i:02d}"),
                      mesh=None if pitched else segment_mesh, children=children)
        channels.append((node, "translation", to_y_up(body[:, i])))
        channels.append((node, "rotation", quaternions(Y_UP @ frames[:, i])))
        segments.append(node)
    return b.node(token, children=segments)


def _leg_node(b: GlbBuilder, token: str, i: int, side: int, bone_meshes, lengths,
              hip_offset: float, angles: np.ndarray, channels: list) -> int:
    """The leg on ``side`` of segment ``i``: its bones L0, L1, L2 and the foot, as a chain of
    nodes; its joint ``angles`` (F, 3) added to ``channels``."""
    leg = (f"segment{i:02d}", SIDES[side])
    foot = b.node(part_name(token, *leg, "foot"), translation=(lengths[2], 0.0, 0.0))
    l2 = b.node(part_name(token, *leg, "L2"), mesh=bone_meshes[2],
                translation=(lengths[1], 0.0, 0.0), children=[foot])
    l1 = b.node(part_name(token, *leg, "L1"), mesh=bone_meshes[1],
                translation=(lengths[0], 0.0, 0.0), children=[l2])
    sign = float(SIDE_SIGN[side])
    l0 = b.node(part_name(token, *leg, "L0"), mesh=bone_meshes[0],
                translation=(sign * hip_offset, 0.0, 0.0), children=[l1])
    yaw = angles[:, 0]
    # L0 turns the leg from its outward axis towards forward: about +z by L0 on the right, by
    # pi - L0 on the left; L1 and L2 lift about the joint's -y
    heading = yaw if sign > 0 else np.pi - yaw
    channels.append((l0, "rotation", axis_quaternions(2, heading)))
    channels.append((l1, "rotation", axis_quaternions(1, -angles[:, 1])))
    channels.append((l2, "rotation", axis_quaternions(1, -angles[:, 2])))
    return l0


def _animate(b: GlbBuilder, times: int, channels: list) -> None:
    """One animation of every channel (node, path, values at ``times``), linear; the first
    sample's pose as the nodes' rest pose too (for a viewer without animation)."""
    samplers, targets = [], []
    for node, path, values in channels:
        output = b.accessor(np.asarray(values, np.float32), gl.VEC4 if path == "rotation"
                            else gl.VEC3)
        samplers.append(gl.AnimationSampler(input=times, output=output,
                                            interpolation=gl.ANIM_LINEAR))
        targets.append(gl.AnimationChannel(sampler=len(samplers) - 1,
                                           target=gl.AnimationChannelTarget(node=node,
                                                                            path=path)))
    b.gltf.animations = [gl.Animation(name="run", samplers=samplers, channels=targets)]
    for node, path, values in channels:
        setattr(b.gltf.nodes[node], path, [float(x) for x in values[0]])
