"""The lower layers' tests build their models, trajectories and scenes straight from sim and
scene (tests/helpers/build.py); here each build is held to what the job format and the
runner make of the bundled job it stands for, so that those tests mean the jobs."""

from __future__ import annotations

import pytest
from helpers import DATA, build

from mukade.jobs.format.loader import load_job, resolve_job_path
from mukade.jobs.format.plan import picture_plan
from mukade.jobs.runner.run import simulate_job


def _job(name: str, overrides=()):
    path = DATA / "jobs" / "tiny.toml" if name == "tiny" else resolve_job_path(f"paper/{name}")
    return load_job(path, list(overrides))


@pytest.mark.parametrize("name", list(build.MIXES))
def test_the_built_models_are_the_jobs(name):
    assert build.models(name) == _job(name).model_specs()


@pytest.mark.parametrize("name", ["tiny", "verification1", "ik_vs_fk"])
def test_the_built_trajectory_is_the_jobs_bit_for_bit(name):
    """Determinism on this machine: the same arrays as the runner's simulation."""
    job = _job(name, ["job.duration=1", "stills.times=[]"])
    assert build.trajectory(name, duration=1.0).to_bytes() == simulate_job(job).to_bytes()


@pytest.mark.parametrize("overrides, settings", [
    ((), {}), (("camera.mode=fixed",), {"camera_mode": "fixed"})])
def test_the_built_scene_is_the_jobs(overrides, settings):
    job = _job("verification1", ["job.duration=1", "stills.times=[]", *overrides])
    traj = build.trajectory("verification1", duration=1.0)
    assert build.scene(traj, 160, 90, **settings).settings == \
        picture_plan(job).sized(160, 90)


def test_the_built_legs_and_grounds_are_the_jobs():
    job = _job("tiny", ["gait.legs=fk"])
    assert build.models("tiny", legs="fk") == job.model_specs()
    job = _job("tiny", ['ground.kind="slope"', "ground.angle_deg=5"])
    assert build.models("tiny", world=build.ground(kind="slope", angle_deg=5.0)) == \
        job.model_specs()
    job = _job("tiny", ["ground.kind=slope", "ground.angle_deg=6", "path.kind=arc",
                        "path.radius=25"])
    assert build.models("tiny", world=build.SLOPE_ARC) == job.model_specs()


def test_the_built_exports_are_a_runs(tmp_path):
    """Determinism on this machine: the trajectory and the glTF files of a run."""
    from mukade.jobs.runner.cli import main
    job = DATA / "jobs" / "tiny.toml"
    out = tmp_path / "run"
    assert main(["simulate", str(job), "--out", str(out), "--export-animation",
                 "--export-meshes", "glb", "-q"]) == 0
    built = build.export(build.trajectory("tiny"), tmp_path / "built")
    names = ["trajectory.npz", "animation.glb",
             *(p.relative_to(out).as_posix() for p in sorted((out / "meshes").iterdir()))]
    assert len(names) == 2 + 10
    for name in names:
        assert (built / name).read_bytes() == (out / name).read_bytes(), name
