"""Meshes: templates, posing, the ground and its lines, exported files. No renderer needed."""

import io

import numpy as np
import pytest
import trimesh

from mukade.scene.export import frame_mesh_bytes
from mukade.scene.gltf import Y_UP, Part
from mukade.scene.ground import LINE_SPACING, Track, lines_mesh
from mukade.scene.pose import Poser, leg_points, model_dimensions
from mukade.scene.style import srgb8_of
from mukade.scene.templates import part_set
from mukade.sim.model import Dimensions, ModelSpec
from mukade.sim.simulate import sample_times, simulate


@pytest.fixture(scope="module")
def traj():
    specs = [ModelSpec("A", 1.0, 0.0, lane_x=3.5), ModelSpec("D", 0.0, 1.0, lane_x=-3.5,
                                                              dims=Dimensions(segments=9))]
    return simulate(specs, sample_times(2.0, 15), 15)


def test_templates_are_closed_meshes_with_normals():
    parts = part_set(Dimensions())
    for name in ("segment", "bone", "ball"):
        t = getattr(parts, name)
        mesh = trimesh.Trimesh(t.vertices, t.faces, process=False)
        assert mesh.is_watertight, name
        n = t.normals()
        assert n.shape == t.vertices.shape and np.allclose(np.linalg.norm(n, axis=1), 1)
    bone = parts.bone.vertices
    assert bone[:, 0].min() == pytest.approx(0) and bone[:, 0].max() == pytest.approx(1)


def test_pose_keeps_vertex_counts_and_follows_the_trajectory(traj):
    poser = Poser(traj)
    counts = {m.name: m.vertex_count for m in poser.meshes}
    for f in (0, 7, traj.samples - 1):
        posed = poser.pose(f)
        assert {k: len(v) for k, v in posed.items()} == counts
        for m in poser.meshes:
            assert m.faces.max() < m.vertex_count and posed[m.name].dtype == np.float32
    # the second model has 9 segments, its meshes are smaller
    assert counts["1.body"] < counts["0.body"] and counts["1.legs"] < counts["0.legs"]
    # segment centres: the mean of each segment's vertices is its body position
    parts = part_set(model_dimensions(traj, 0))
    vh, vs = len(parts.head.vertices), len(parts.segment.vertices)
    body = poser.pose(5)["0.body"][vh:].reshape(-1, vs, 3).mean(axis=1)
    assert np.abs(body - traj.body_position[0, 5, :21]).max() < 1e-4


def test_models_of_one_build_are_posed_together_as_each_alone():
    specs = [ModelSpec("A", 1.0, 0.0, lane_x=7.0), ModelSpec("B", 0.5, 0.5, lane_x=0.0),
             ModelSpec("C", 0.0, 1.0, lane_x=-7.0, dims=Dimensions(segments=9))]
    times = sample_times(1.0, 15)
    together = Poser(simulate(specs, times, 15))
    assert [g.models for g in together.groups] == [[0, 1], [2]]
    for m, spec in enumerate(specs):
        alone = Poser(simulate([spec], times, 15))
        for f in (0, 9):
            posed, own = together.pose(f), alone.pose(f)
            for part in ("body", "legs"):
                assert np.array_equal(posed[f"{m}.{part}"], own[f"0.{part}"])
                assert posed[f"{m}.{part}"].flags.c_contiguous


def test_leg_forward_kinematics_reaches_the_trajectory_feet(traj):
    for m in range(traj.models):
        n = traj.segments(m)
        for f in (0, 11):
            pts = leg_points(traj.body_position[m, f, :n], traj.body_forward[m, f, :n],
                             traj.joint_angles[m, f, :n], model_dimensions(traj, m))
            assert np.abs(pts[:, :, 3] - traj.foot_position[m, f, :n]).max() < 1e-9


def test_ground_lines_every_ten_metres():
    track = Track.covering(np.array([10.5, -10.5]), 7.0, y_max=57.0)
    assert track.lines == tuple(LINE_SPACING * k for k in range(7))       # 0 .. 60 m
    assert track.x_min == -14.0 and track.x_max == 14.0
    v, f = lines_mesh(track)
    assert len(v) == 4 * len(track.lines) and len(f) == 2 * len(track.lines)
    centres = v.reshape(-1, 4, 3).mean(axis=1)
    assert np.allclose(centres[:, 1], track.lines)
    normals = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert np.all(normals[:, 2] > 0)                                        # facing up


@pytest.mark.parametrize("fmt", ["glb", "ply"])
def test_mesh_export(traj, fmt):
    poser = Poser(traj)
    posed = poser.pose(3)
    parts = [Part(m.name, posed[m.name], m.faces, (0.6, 0.03, 0.007)) for m in poser.meshes]
    data = frame_mesh_bytes(parts, fmt)
    loaded = trimesh.load(io.BytesIO(data), file_type=fmt, force="mesh", process=False)
    assert len(loaded.vertices) == sum(m.vertex_count for m in poser.meshes)
    assert len(loaded.faces) == sum(len(m.faces) for m in poser.meshes)
    if fmt == "ply":                 # z up as in mukade, the colour as sRGB bytes
        assert np.allclose(loaded.vertices, np.concatenate([posed[m.name]
                                                            for m in poser.meshes]), atol=1e-6)
        assert tuple(loaded.visual.vertex_colors[0, :3]) == tuple(srgb8_of((0.6, 0.03, 0.007)))
    else:                            # y up: mukade's (x, y, z) is glTF's (x, z, -y)
        every = np.concatenate([posed[m.name] for m in poser.meshes]) @ Y_UP.T
        assert np.allclose(loaded.bounds, [every.min(axis=0), every.max(axis=0)], atol=1e-5)


@pytest.mark.parametrize("count, width", [(4, 960), (20, 1920), (24, 1920)])
def test_the_header_labels_never_overlap_however_many_lanes_stand_side_by_side(count, width):
    """Each lane's label with its swatch, and its distance, stay clear of its neighbours'
    (a measure of 0.6 of the size per character stands in for the font); four lanes at 960
    px keep the full sizes. (Below 8 px a label shrinks no further.)"""
    from mukade.scene.camera import Camera
    from mukade.scene.overlay import Fill, Lane, OverlayLayout, Text

    def measure(text, size, bold):
        return int(0.6 * size * len(text)), size
    lanes = [Lane(f"{chr(65 + i // 5)} {('IK', 'FK', '0.3', '0.6', '1.0')[i % 5]}", 0.5, 0.5,
                  (1.0, 0.0, 0.0), 7.0 * (i - (count - 1) / 2)) for i in range(count)]
    height = width * 800 // 1920
    layout = OverlayLayout(lanes, (0.0, 10.0), 80.0, width, height)
    half = 7.0 * count / 2 + 4
    distance = half / np.tan(np.radians(20))
    camera = Camera((0.0, -distance * 0.3, distance), (0.0, 20.0, 0.0), 40.0, width, height)
    items = layout.items(camera, 1.0, np.full(count, 123.4), measure)
    labels = [i for i in items if isinstance(i, Text) and i.text in {x.label for x in lanes}]
    swatches = [i for i in items if isinstance(i, Fill) and i.y0 < layout.header and i.x1 <
                width and i.y1 < layout.header]
    numbers = [i for i in items if isinstance(i, Text) and i.text == "123.4 m"]
    assert len(labels) == len(numbers) == count and len(swatches) == count
    spans = sorted((s.x0, t.x + measure(t.text, t.size, True)[0] / 2)
                   for s, t in zip(swatches, labels, strict=True))
    assert all(a[1] <= b[0] for a, b in zip(spans, spans[1:]))
    boxes = sorted((n.x - measure(n.text, n.size, True)[0] / 2,
                    n.x + measure(n.text, n.size, True)[0] / 2) for n in numbers)
    assert all(a[1] <= b[0] for a, b in zip(boxes, boxes[1:]))
    if count == 4:
        assert {t.size for t in labels} == {layout.size(22)}
        assert {n.size for n in numbers} == {layout.size(14)}
