"""`mukade robustness`: a job's conclusion recomputed with each setting changed on its own."""

from __future__ import annotations

import csv
import json
import math

import pytest

from mukade.analysis.metrics import run_metrics
from mukade.jobs.format.loader import load_job
from mukade.jobs.format.variations import SETTINGS, changed, fk_leg_words, trials
from mukade.jobs.runner.cli import main
from mukade.jobs.runner.run import simulate_job
from mukade.sim import fk


def setting(name):
    return next(s for s in SETTINGS if s.name == name)


def test_a_change_reaches_every_model_and_a_factor_scales_each_ones_own(tiny_job):
    job = load_job(tiny_job("gait.legs=fk", "models[1].body.segment_spacing=0.4"))
    spaced = changed(job, setting("body.segment_spacing"), 0.6)
    assert [m.body.segment_spacing for m in spaced.models] == [0.6, 0.6]
    waves = [fk.segment_lag(s) * s.dims.segments / (2 * math.pi) for s in job.model_specs()]
    lagged = changed(job, setting("gait.leg_waves"), 1.2)
    assert [m.gait.leg_waves for m in lagged.models] == pytest.approx([1.2 * w for w in waves])
    assert changed(job, setting("job.fps"), 20).info.fps == 20
    assert job.models[0].gait.leg_waves == "match_ik"
    words = fk_leg_words(job)
    assert set(words) == {"A", "D"} and words["A"].endswith("(match_ik)")


def test_ik_jobs_vary_no_fk_setting_and_legs_that_cannot_stand_are_left_out(tiny_job):
    job = load_job(tiny_job())
    plan, skipped = trials(job)
    paths = {s.path for s, _, _ in plan}
    assert "gait.legs" in paths and "fk.step" not in paths and "gait.friction" not in paths
    assert any("leg_reach = 1.3" in line for line in skipped)     # femur + tibia too short
    assert not any(s.path == "body.leg_reach" and v == 1.3 for s, v, _ in plan)


def test_the_command_writes_the_ranges_every_trial_and_the_tornado(tiny_job, tmp_path):
    job_file = tiny_job("job.duration=2", "plots.enabled=true")
    out = tmp_path / "rob"
    assert main(["robustness", str(job_file), "--out", str(out), "-q", "--workers", "1"]) == 0
    for name in ("robustness.md", "robustness.csv", "robustness.json", "tornado.png",
                 "tornado.svg", "manifest.json"):
        assert (out / name).is_file(), name
    data = json.loads((out / "robustness.json").read_text())
    metrics = run_metrics(simulate_job(load_job(job_file)))
    # the baseline is the job's own run
    assert data["baseline"]["order"][0] == metrics.conclusion.order[0]
    assert data["baseline"]["distances_m"] == [m.distance_m for m in sorted(
        metrics.models, key=lambda m: -m.distance_m)]
    rows = list(csv.DictReader((out / "robustness.csv").open()))
    assert len(rows) == data["trials"] + 1
    # a trial at another frame rate moves nothing of the IK head (closed form)
    fps = [r for r in rows if r["setting"] == "job.fps"]
    assert fps and all(float(r["winner_margin_m"]) == pytest.approx(
        data["baseline"]["lead_m"], abs=1e-9) for r in fps)
    text = (out / "robustness.md").read_text()
    for s in data["settings"]:
        assert f"| {s['setting']} |" in text.replace("\\_", "_")
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["robustness"]["trials"] == data["trials"]


def test_a_sweep_is_refused(tmp_path, capsys):
    assert main(["robustness", "paper/sweep", "--out", str(tmp_path / "x")]) == 2
    assert "a sweep" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_distance_table_calls_a_tie_a_tie(tmp_path):
    """Verification 2 with IK legs: D leads B by 5 mm of 54 m."""
    out = tmp_path / "v2"
    assert main(["simulate", "paper/verification2", "--out", str(out), "-q",
                 "--set", "plots.enabled=false"]) == 0
    text = (out / "distances.md").read_text()
    assert "Fastest: a tie: D and B (D leads by 0.00564 m" in text
    conclusion = json.loads((out / "metrics.json").read_text())["conclusion"]
    assert conclusion["winner"] is None and conclusion["tied"] == ["D", "B"]


def test_a_swapped_choice_that_cannot_stand_is_left_out_with_its_reason(tiny_job):
    """IK legs that stand, FK legs that could not swing clear of the ground: the legs swap is
    not run, and says why (the value is a word, not a number)."""
    job = load_job(tiny_job("body.femur_length=1.19", "body.tibia_length=0.29",
                            "gait.swing_height=0.79"))
    plan, skipped = trials(job)
    assert not any(s.path == "gait.legs" for s, _, _ in plan)
    assert any(line.startswith("gait.legs = fk: ") for line in skipped)


def test_where_the_models_differ_in_a_setting_every_value_is_tried(tiny_job):
    from mukade.jobs.format.variations import base_value
    job = load_job(tiny_job("models[1].body.segment_spacing=0.4"))
    spacing = setting("body.segment_spacing")
    assert base_value(job, spacing) is None
    plan, _ = trials(job)
    assert 0.5 in [v for s, v, _ in plan if s is spacing]        # the first model's own value
    assert base_value(job, setting("body.segments")) == 6


def test_a_shortened_stride_with_ik_legs_is_refused_in_a_sweep_too(tmp_path, capsys):
    assert main(["validate", "paper/sweep", "--set", "gait.right_stride=0.8"]) == 2
    assert "right_stride 0.8 with IK legs" in capsys.readouterr().err
    assert main(["validate", "paper/sweep", "--set", "gait.right_stride=0.8",
                 "--set", "gait.legs=fk"]) == 0


def test_physics_jobs_vary_their_physics_on_a_coarser_grid_and_others_none_of_it(tiny_job):
    """A physics trial takes seconds a model: physics legs get a few values either side of
    the job's own for the shared settings, and the physics settings besides; IK and FK jobs
    keep the fine grids and vary no physics setting."""
    kinematic = {s.path: v for s, v, _ in trials(load_job(tiny_job("gait.legs=fk")))[0]}
    plan, _ = trials(load_job(tiny_job("gait.legs=physics")))
    values: dict[str, list] = {}
    for s, v, _ in plan:
        values.setdefault(s.name, []).append(v)
    assert not any(p.startswith("physics.") for p in kinematic)
    for path in ("physics.friction", "physics.timestep", "physics.density",
                 "physics.leg_gain", "physics.body"):
        assert path in values, path
    assert values["gait.legs"] == ["ik", "fk"]
    assert values["body.segments"] == [15, 31]
    assert values["gait.undulation_max_deg"] == [70.0, 80.0, 100.0, 110.0]
    assert "fk.step" not in values and "gait.friction" not in values
    assert len(plan) < 60 < len(trials(load_job(tiny_job("gait.legs=fk")))[0])
    passive = [j for s, v, j in plan if s.path == "physics.body"]
    assert [m.physics.body for m in passive[0].models] == ["passive", "passive"]


def test_a_physics_job_runs_its_robustness(tiny_job, tmp_path):
    """Briefly (0.5 s runs): the command runs physics trials and says what legs they had."""
    out = tmp_path / "phys"
    assert main(["robustness", str(tiny_job("gait.legs=physics", "job.duration=0.5")),
                 "--out", str(out), "-q", "--workers", "1"]) == 0
    text = (out / "robustness.md").read_text()
    assert "physics legs (mu 0.6, driven body)" in text
    assert "| physics.friction | model | 0.6 | 0.3 to 2 |" in text
    data = json.loads((out / "robustness.json").read_text())
    assert {s["setting"] for s in data["settings"]} >= {"physics.friction", "physics.body"}
