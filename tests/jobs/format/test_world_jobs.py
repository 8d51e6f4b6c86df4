"""[path] and [ground] in job files: what they take, what they refuse (one line each, exit 2,
nothing written), and what a run off the thesis' track writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mukade.jobs.format.heights import read_heights
from mukade.jobs.format.loader import load_job
from mukade.jobs.runner.cli import main
from mukade.sim.terrain import GroundSpec, Terrain
from mukade.sim.trajectory import Trajectory
from mukade.sim.world import world_of


@pytest.mark.parametrize("overrides, where, words", [
    (["path.kind=waypoints"], "path.waypoints", "none given"),
    (["path.kind=waypoints", "path.waypoints=[[0, 0], [3, 20]]"], "path.waypoints",
     "coincide"),
    (["path.kind=arc", "path.radius=5"], "path.radius", "at least 5 leg spans, 7.25 m"),
    (["path.kind=arc", "gait.legs=fk"], "gait.balance", 'balance "force" on a course'),
    (["path.kind=arc", "gait.legs=physics", "gait.right_stride=0.9"], "gait.right_stride",
     "where the steering sets each side's stride"),
    (["path.kind=arc", "gait.legs=fk", "gait.balance=force_torque", "gait.right_stride=0.9"],
     "gait.right_stride", "where the steering sets each side's stride"),
    (["ground.kind=steps", "ground.riser=7"], "ground.riser", "not less than the tread"),
    (["ground.kind=heightfield", "ground.file=nowhere.png"], "ground.file", "no such file"),
    (["ground.kind=hills"], "ground.kind", "expected one of"),
])
def test_a_world_that_cannot_be_walked_is_refused_with_one_line(tiny_job, tmp_path, capsys,
                                                               overrides, where, words):
    out = tmp_path / "out"
    assert main(["simulate", str(tiny_job(*overrides)), "--out", str(out), "-q"]) == 2
    said = capsys.readouterr().err
    assert f"{where}:" in said and words in said, said
    assert not out.exists()


def test_a_course_and_a_ground_reach_the_trajectory_and_the_tables(tiny_job, tmp_path):
    out = tmp_path / "run"
    job = tiny_job("job.duration=3", "path.kind=arc", "path.radius=20", "path.turn=right",
                   "ground.kind=heightfield", "ground.amplitude=0.1", "ground.wavelength=5",
                   "ground.seed=4", "models[1].gait.legs=fk",
                   "models[1].gait.balance=force_torque")
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    traj = Trajectory.load(out / "trajectory.npz")
    laid = world_of(traj)
    assert laid.world.path.kind == "arc" and laid.world.path.turn == "right"
    assert laid.world.ground.seed == 4
    assert "Walked on an arc of 20 m radius turning right, over seeded noise (0.1 m" in \
        (out / "distances.md").read_text()
    metrics = json.loads((out / "metrics.json").read_text())
    for row in metrics["models"]:
        assert row["distance_m"] > 5.0 and row["course_offset_m"] is not None


def test_a_height_map_file_is_read_beside_the_job(tiny_job, tmp_path):
    import OpenImageIO as oiio

    rows, cols = 64, 48
    v, u = np.mgrid[0:rows, 0:cols]
    heights = (0.5 + 0.5 * np.sin(u / 5.0) * np.cos(v / 7.0)).astype(np.float32)
    path = tmp_path / "hills.exr"
    image = oiio.ImageOutput.create(str(path))
    image.open(str(path), oiio.ImageSpec(cols, rows, 1, oiio.FLOAT))
    image.write_image(heights[..., None])
    image.close()
    job_path = tiny_job("ground.kind=heightfield", "ground.file=hills.exr", "ground.cell=0.5",
                        "ground.scale=0.4")
    job = load_job(job_path)
    terrain = job.world().terrain()
    assert terrain.grid.shape == (rows, cols)
    assert np.allclose(terrain.grid, 0.4 * heights[::-1])         # the bottom row first
    out = tmp_path / "run"
    assert main(["simulate", str(job_path), "--out", str(out), "-q"]) == 0
    traj = Trajectory.load(out / "trajectory.npz")
    assert np.array_equal(traj.ground_grid, terrain.grid)         # kept, bit for bit
    feet = traj.foot_position[0]
    ground = world_of(traj).terrain.height(feet[..., 0], feet[..., 1])
    assert np.abs(feet[..., 2] - ground)[traj.foot_stance[0]].max() < 1e-3


@pytest.mark.parametrize("name", ["circle", "waypoints", "slope", "rough", "millipede"])
def test_the_examples_validate(name):
    from mukade.jobs.format.loader import resolve_job_path

    job = load_job(resolve_job_path(f"examples/{name}"))
    assert job.models
    assert job.world().plain == (name == "millipede")         # its gaits differ, not its world


def test_a_height_map_reads_back_its_heights(tmp_path):
    import OpenImageIO as oiio

    rows, cols = 40, 30
    v, u = np.mgrid[0:rows, 0:cols]
    values = ((u * 7 + v * 13) % 50 / 49.0).astype(np.float32)
    path = tmp_path / "map.png"
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), oiio.ImageSpec(cols, rows, 1, oiio.UINT16))
    out.write_image(values[..., None])
    out.close()
    spec = GroundSpec("heightfield", file="map.png", cell=0.5, scale=2.0, origin=(-5.0, -3.0))
    job = str(tmp_path / "job.toml")                  # (the maps are named from its folder)
    t = Terrain(spec, read_heights("map.png", job, 2.0, 10**6)[0])
    # pixel (row r from the top, column c) lies at x = -5 + 0.5 c, y = -3 + 0.5 (rows - 1 - r)
    r, c = 10, 17
    expected = 2.0 * round(float(values[r, c]) * 65535) / 65535
    assert float(t.height(-5.0 + 0.5 * c, -3.0 + 0.5 * (rows - 1 - r))) == \
        pytest.approx(expected, abs=1e-9)
    with pytest.raises(ValueError, match="16-bit"):
        out8 = tmp_path / "eight.png"
        o = oiio.ImageOutput.create(str(out8))
        o.open(str(out8), oiio.ImageSpec(4, 4, 1, oiio.UINT8))
        o.write_image(np.zeros((4, 4), np.float32))
        o.close()
        read_heights("eight.png", job, 1.0, 10**6)
    with pytest.raises(ValueError, match="no heights"):
        Terrain(spec)
