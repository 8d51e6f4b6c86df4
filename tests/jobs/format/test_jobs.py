"""Job files: the validator on good and bad files, --set, and the command line."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import DATA

from mukade.errors import MukadeError
from mukade.jobs.format.loader import load_job, parse_key_path, resolve_job_path
from mukade.jobs.runner.cli import main

BAD = DATA / "bad_jobs"
EXPECTED = json.loads((BAD / "expected.json").read_text())
#: the tiny job with per-model settings and a thesis distance
GOOD = ("models[1].paper_distance=12.5", "models[1].gait.cycle_speed=1.0",
        "models[1].body.segments=4")


@pytest.fixture
def good_file(tiny_job):
    return tiny_job(*GOOD, name="tiny.toml")


def test_every_bad_file_has_an_expectation():
    files = {p.name for p in BAD.glob("*.toml")}
    assert files == set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_bad_job_files(name, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["run", str(BAD / name), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert EXPECTED[name] in err, err
    assert "Traceback" not in err
    assert all(line.startswith("error: ") for line in err.splitlines())
    assert not out.exists()                                    # nothing written


def test_every_problem_is_reported_at_once(tmp_path):
    path = tmp_path / "many.toml"
    path.write_text('[job]\nname = "x"\nfps = 0\nduration = -1\n[gait]\nswing = 1\n'
                    '[[models]]\nlabel = "A"\nwalk = 2\n')
    with pytest.raises(MukadeError) as info:
        load_job(path)
    assert info.value.status == 2
    text = "\n".join(info.value.lines)
    for fragment in ("job.fps: 0 is out of range", "job.duration: -1 is out of range",
                     "gait.swing: unknown key", "models[0].walk: 2 is out of range",
                     "models[0].undulation: required key is missing"):
        assert fragment in text
    assert len(info.value.lines) == 5
    assert all(line.startswith(str(path)) for line in info.value.lines)


def test_good_job_resolves_defaults_and_overrides(good_file):
    job = load_job(good_file)
    assert job.name == "tiny" and job.info.frames == 10
    a, d = job.model_specs()
    assert a.dims.segments == 6 and d.dims.segments == 4         # per-model override
    assert a.gait.cycle_speed == 2.0 and d.gait.cycle_speed == 1.0
    assert d.dims.leg_reach == a.dims.leg_reach                  # the rest inherited
    assert a.lane_x > d.lane_x                                   # A on the left in figures
    assert job.models[1].paper_distance == 12.5
    resolved = job.to_dict()
    assert resolved["models"][0]["paper_distance"] is None
    assert resolved["models"][1]["body"]["segments"] == 4


def test_set_overrides(good_file):
    job = load_job(good_file, ["job.duration=2", "models[0].walk=0.25", "models.1.label=E",
                               "gait.cycle_speed=3", "job.name=renamed"])
    assert job.info.duration == 2.0 and job.name == "renamed"
    assert job.models[0].walk == 0.25 and job.models[1].label == "E"
    assert job.models[0].gait.cycle_speed == 3.0
    assert job.models[1].gait.cycle_speed == 1.0                 # its own override wins


@pytest.mark.parametrize("override, fragment", [
    ("models[0].walk=7", "models[0].walk: 7 is out of range; expected a number in [0, 1] "
     "(set with --set)"),
    ("models[5].walk=0.5", "there is no models[5] (the job has 2)"),
    ("job.fps=fast", "job.fps: 'fast' (a string) is not an integer"),
    ("nonsense", "expected key.path=value"),
    ("job.duraton=3", "job.duraton: unknown key; did you mean 'duration'?"),
    ("job.duration=nan", "job.duration: nan is not a finite number"),
])
def test_bad_overrides(good_file, tmp_path, capsys, override, fragment):
    out = tmp_path / "out"
    assert main(["simulate", str(good_file), "--out", str(out), "--set", override]) == 2
    assert fragment in capsys.readouterr().err
    assert not out.exists()


def test_key_paths():
    assert parse_key_path("models[2].body.segments") == ["models", 2, "body", "segments"]
    assert parse_key_path("models.2.walk") == ["models", 2, "walk"]
    assert parse_key_path("a..b") is None and parse_key_path("[0]") is None


def test_bundled_jobs_are_valid(capsys):
    assert main(["list"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert {"paper/verification1", "paper/verification2", "paper/verification3",
            "paper/sweep"} <= set(names)
    assert main(["validate", *names]) == 0                 # named as `mukade list` shows them
    assert capsys.readouterr().out.count("ok: ") == len(names)


def test_paper_jobs_match_the_thesis_tables():
    v1 = load_job(resolve_job_path("paper/verification1"))
    assert [(m.label, m.walk, m.undulation) for m in v1.models] == [
        ("A", 1, 0), ("B", 0.33, 0.66), ("C", 0.66, 0.33), ("D", 0, 1)]
    v2 = load_job(resolve_job_path("paper/verification2"))
    assert [(m.walk, m.undulation) for m in v2.models] == [(0.5, 0), (0.5, 0.66), (0.5, 0.5),
                                                           (0.5, 0.65)]
    v3 = load_job(resolve_job_path("paper/verification3"))
    assert [(m.walk, m.undulation, m.paper_distance) for m in v3.models] == [
        (1, 0, 41.175), (0.111, 0.833, 58.888), (0, 1, 59.152)]


def test_list(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "paper/verification1" in out and "table 4.1" in out


def test_validate_reports_each_file(good_file, capsys):
    assert main(["validate", str(good_file), str(BAD / "out_of_range.toml")]) == 2
    captured = capsys.readouterr()
    assert "ok: " in captured.out and "models[0].walk" in captured.err


def test_console_script_exit_status(tmp_path):
    exe = Path(sys.executable).with_name("mukade")
    if not exe.exists():
        exe = shutil.which("mukade")
    if exe is None:
        pytest.skip("the mukade console script is not installed")
    res = subprocess.run([str(exe), "validate", str(BAD / "not_toml.toml")],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "not valid TOML" in res.stderr
    res = subprocess.run([str(exe), "run"], capture_output=True, text=True)
    assert res.returncode == 2 and "usage" in res.stderr


def test_the_ik_against_fk_job_runs_every_thesis_mix_with_both_legs():
    job = load_job(resolve_job_path("paper/ik_vs_fk"))
    mixes = [(m.walk, m.undulation) for m in job.models]
    assert set(mixes) == {(1, 0), (0.33, 0.66), (0.66, 0.33), (0, 1), (0.5, 0), (0.5, 0.66),
                          (0.5, 0.5), (0.5, 0.65), (0.111, 0.833)}
    for mix in set(mixes):
        lanes = [m for m in job.models if (m.walk, m.undulation) == mix]
        assert sorted(m.gait.legs for m in lanes) == ["fk", "ik"]
        assert len({m.colour for m in lanes}) == 1                  # one colour per mix
        assert all(m.label.endswith(m.gait.legs.upper()) for m in lanes)
    thesis = {(m.walk, m.undulation): m.paper_distance for m in job.models
              if m.paper_distance == m.paper_distance}
    assert thesis == {(1, 0): 41.175, (0.111, 0.833): 58.888, (0, 1): 59.152}
