"""A model's settings that are each valid but do not go together, refused by the job format in one
line each (legs, duty factor, wave direction, friction cone, swing), and the keys that set each
model's legs."""

from __future__ import annotations

import math

import pytest

from mukade.errors import MukadeError
from mukade.jobs.format.loader import load_job
from mukade.jobs.runner.cli import main
from mukade.sim.physics import PhysicsSettings


def test_ik_legs_refuse_another_duty_factor(tiny_job, capsys):
    assert main(["simulate", str(tiny_job("gait.duty_factor=0.7")), "-q"]) == 2
    assert "gait.duty_factor: duty_factor 0.7 with IK legs" in capsys.readouterr().err
    assert main(["simulate", str(tiny_job("gait.duty_factor=0.7", "gait.legs=fk")), "-q"]) == 0


def test_a_direct_wave_is_refused_for_ik_legs_and_counts_its_waves_positive(tiny_job, capsys):
    assert main(["simulate", str(tiny_job("gait.wave_direction=direct")), "-q"]) == 2
    said = capsys.readouterr().err
    assert "gait.wave_direction: wave_direction \"direct\" with IK legs" in said
    assert main(["simulate", str(tiny_job("gait.wave_direction=direct", "gait.legs=fk",
                                          "gait.leg_waves=-1")), "-q"]) == 2
    assert "gait.leg_waves: leg_waves -1 with wave_direction" in capsys.readouterr().err


def test_the_job_keys(tiny_job):
    job = load_job(tiny_job("models[1].gait.legs=fk", "models[1].gait.leg_waves=2",
                            "models[1].gait.friction=viscous"))
    a, d = job.model_specs()
    assert a.gait.legs == "ik" and d.gait.legs == "fk"
    assert d.gait.leg_waves == 2.0 and d.gait.friction == "viscous"
    with pytest.raises(MukadeError, match="gait.legs: 'FK' .* is not a valid choice"):
        load_job(tiny_job("gait.legs=FK"))
    with pytest.raises(MukadeError, match="the legs cannot stand: a swinging foot of FK legs"):
        load_job(tiny_job("gait.legs=fk", "gait.swing_height=0"))


def test_a_friction_the_pyramidal_cone_cannot_hold_is_refused(tiny_job, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(tiny_job("gait.legs=physics", "physics.friction=5")),
                 "--out", str(out), "-q"]) == 2
    said = capsys.readouterr().err
    assert "physics.friction: friction 5 with the pyramidal cone" in said
    assert 'physics.cone = "elliptic"' in said and not out.exists()
    assert main(["simulate", str(tiny_job("gait.legs=physics", "physics.friction=5",
                                          "physics.cone=elliptic", "job.duration=0.3")),
                 "--out", str(out), "-q"]) == 0


def test_body_waves_of_their_own_are_for_physics_legs_only(tiny_job):
    """gait.body_waves sets the body's wave apart from the legs': physics legs take it (their
    yaw servos' targets), IK and FK legs, whose body wave is their legs', refuse it in one
    line, and so do physics legs with the IK controller's targets."""
    job = load_job(tiny_job("gait.legs=physics", "gait.leg_waves=2", "gait.body_waves=1.6"))
    assert job.model_specs()[0].gait.body_waves == 1.6
    for legs, words in (("ik", "with IK legs, whose followers"),
                        ("fk", "with FK legs, whose feet carry the body")):
        with pytest.raises(MukadeError, match=f"gait.body_waves: body_waves 1.6 {words}"):
            load_job(tiny_job(f"gait.legs={legs}", "gait.body_waves=1.6"))
    with pytest.raises(MukadeError, match='physics.targets: "ik", .* but body_waves 1.6'):
        load_job(tiny_job("gait.legs=physics", "gait.body_waves=1.6", 'physics.targets="ik"'))


def test_ik_targets_need_a_gait_ik_legs_walk_and_the_straight_track(tiny_job):
    """physics.targets = "ik" takes the IK controller's angles, so it needs what IK legs need
    (one line naming the setting and what to do), and the straight track (the physics legs
    steer a course by the FK strides)."""
    base = ("gait.legs=physics", 'physics.targets="ik"')
    assert load_job(tiny_job(*base)).models[0].physics.targets == "ik"
    with pytest.raises(MukadeError, match='physics.targets: "ik", the IK controller.s '
                                          "angles, but duty_factor 0.6"):
        load_job(tiny_job(*base, "gait.duty_factor=0.6"))
    with pytest.raises(MukadeError, match='physics.targets: "ik" on the arc course'):
        load_job(tiny_job(*base, 'path.kind="arc"', "path.radius=20"))
    # and a scaled body needs flat ground (the height field's cells are the thesis' body's)
    with pytest.raises(MukadeError, match='physics.scaling: "similar" off flat ground'):
        load_job(tiny_job("gait.legs=physics", 'physics.scaling="similar"',
                          'ground.kind="slope"', "ground.angle_deg=5"))


@pytest.mark.parametrize("name, verification", [("physics", "verification1"),
                                                ("physics2", "verification2"),
                                                ("physics3", "verification3")])
def test_the_paper_physics_jobs_set_each_verifications_mixes_and_each_lanes_friction(
        name, verification):
    """jobs/paper/physics.toml, physics2.toml, physics3.toml: each verification's mixes
    (and the thesis' distances) with IK, FK and physics legs at three frictions, each lane's
    friction its own [models.physics]."""
    from mukade.jobs.format.loader import load_job, resolve_job_path
    job = load_job(resolve_job_path(f"paper/{name}"))
    thesis = load_job(resolve_job_path(f"paper/{verification}")).models
    specs = job.model_specs()
    assert len(specs) == 5 * len(thesis)
    got = {s.label: (s.gait.legs, s.physics.friction) for s in specs}
    for m in thesis:
        lanes = {kind: next(x for x in job.models if x.label == f"{m.label} {kind}")
                 for kind in ("IK", "FK", "0.3", "0.6", "1.0")}
        for lane in lanes.values():
            assert (lane.walk, lane.undulation) == (m.walk, m.undulation)
            if not math.isnan(m.paper_distance):
                assert lane.paper_distance == m.paper_distance
        assert got[f"{m.label} IK"][0] == "ik" and got[f"{m.label} FK"][0] == "fk"
        assert got[f"{m.label} 0.3"] == ("physics", 0.3)
        assert got[f"{m.label} 1.0"] == ("physics", 1.0)
        assert got[f"{m.label} IK"][1] == PhysicsSettings().friction  # the job's own [physics]
