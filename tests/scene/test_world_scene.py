"""The pictures and the glTF of a run off the thesis' track: the ground draped on the terrain,
a marker across each lane's course every 10 m, the distance along the course, the segments
pitched, and the animation's feet where the trajectory has them."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import build
from helpers.gltf_reader import Glb
from test_export import validate

from mukade.scene.frames import Scene, SceneSettings
from mukade.scene.gltf import to_y_up
from mukade.sim.world import world_of


@pytest.fixture(scope="module")
def slope_run(tmp_path_factory):
    """The tests' tiny run for 2 s up a 6 degree slope round an arc of 25 m, exported."""
    traj = build.trajectory("tiny", duration=2.0, world=build.SLOPE_ARC)
    return build.export(traj, tmp_path_factory.mktemp("world") / "run"), traj


def test_the_scene_drapes_the_ground_and_marks_the_course(slope_run):
    _, traj = slope_run
    scene = Scene(traj, SceneSettings(width=320, height=180, camera_mode="fixed"))
    laid = world_of(traj)
    meshes = {m.name: m for m in scene.meshes}
    ground, lines = meshes["ground"].vertices, meshes["lines"].vertices
    height = laid.terrain.height(ground[:, 0], ground[:, 1])
    assert np.allclose(ground[:, 2], height) and np.ptp(ground[:, 2]) > 1.0
    # the markers lie just over the ground, across each lane's course at 0, 10, 20 ... m
    above = lines[:, 2] - laid.terrain.height(lines[:, 0], lines[:, 1])
    assert np.allclose(above, above[0]) and 0 < above[0] < 0.05
    assert scene.lines[:3] == (0.0, 10.0, 20.0)
    # each label hangs from its marker's end on the first lane's course
    anchors = scene.overlay.anchors
    s = laid.course.progress(anchors[:, :2], float(traj.lane_x.max()))
    assert np.allclose(s, scene.lines, atol=1e-6)
    # the lanes' distances are their progress along the course
    frame = scene.frame(scene.samples - 1)
    for m in range(traj.models):
        s = laid.course.progress(traj.body_position[m, :, 0, :2], float(traj.lane_x[m]))
        assert frame.distances[m] == pytest.approx(s[-1] - s[0])


def test_the_glb_files_are_valid_and_the_animation_pitches_the_segments(slope_run):
    out, traj = slope_run
    for report in validate(out / "meshes" / "frame_00007.glb", out / "animation.glb"):
        assert report["errors"] == 0 and report["warnings"] == 0, report["messages"][:5]
    glb = Glb((out / "animation.glb").read_bytes())
    worst = 0.0
    for f in (0, 9, len(traj.time) - 1):
        pose = glb.pose(float(traj.time[f]))
        for m, label in enumerate(traj.labels):
            for i in range(traj.segments(m)):
                for side, name in enumerate(("left", "right")):
                    got = glb.world(glb.names[f"{label}_segment{i:02d}_{name}_foot"], pose)
                    worst = max(worst, float(np.linalg.norm(
                        got[:3, 3] - to_y_up(traj.foot_position[m, f, i, side]))))
                # the body's mesh node is pitched: its forward axis (the template's +y, in
                # mukade's segment axes) is the trajectory's
                body = glb.world(glb.names[f"{label}_segment{i:02d}_body"], pose)
                forward = body[:3, :3] @ np.array([0.0, 1.0, 0.0])
                assert np.allclose(forward, to_y_up(traj.body_forward[m, f, i]), atol=1e-5)
    assert worst < 1e-3
