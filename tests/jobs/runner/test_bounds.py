"""Commands that would accept what they then cannot do: they cap and warn, snap or refuse,
refuse duplicates, say what was merged, stay quiet when asked, and make a playable video or
refuse to."""

from __future__ import annotations

import csv

import pytest

from mukade.jobs.runner.cli import main

SHORT = ("job.duration=0.5", "stills.times=[0.5]", "stills.contact_sheet=0")


@pytest.mark.slow
@pytest.mark.parametrize("setting, left_out", [
    ("job.duration=0.1", "figure 4.2 (verification 1 at t = 10 s) is left out"),
    ("job.fps=1", "figure 3.4 is left out"),
])
def test_paper_on_a_run_too_short_or_too_coarse_leaves_out_what_it_cannot_draw(
        setting, left_out, tmp_path, capsys, llvm_variant):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--quality", "draft", "-q", "--set", setting]) == 0
    err = capsys.readouterr().err
    assert left_out in err and "internal error" not in err and "rendering" not in err
    index = (out / "README.md").read_text()
    for line in err.splitlines():
        assert line.startswith("warning: "), line          # quiet: warnings only
    assert "figure_2_2.png" in index and (out / "figure_2_2.png").is_file()


def test_paper_with_one_model_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--set",
                 'models=[{label="A", walk=1, undulation=0}]']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "expected at least 2 models" in err
    assert not out.exists()


def test_more_workers_than_cores_are_capped_with_a_warning(data_dir, tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["simulate", str(data_dir / "jobs" / "sweep.toml"), "--out", str(out), "-q",
                 "--workers", "1000"]) == 0
    err = capsys.readouterr().err
    assert "warning: --workers 1000: this machine has" in err and "usable core(s); using" in err


def test_a_sweep_step_that_would_pass_its_end_is_snapped_to_it(data_dir, tmp_path, capsys):
    job = (data_dir / "jobs" / "sweep.toml").read_text().replace(
        "walk = {from = 0.0, to = 1.0, step = 0.25}",
        "walk = {from = 0, to = 1, step = 0.33333333337}")
    path = tmp_path / "sweep.toml"
    path.write_text(job)
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out), "-q"]) == 0
    with open(out / "sweep.csv") as fh:
        walks = sorted({float(r["walk"]) for r in csv.DictReader(fh)})
    assert walks == [0.0, 0.333333, 0.666667, 1.0]            # as sweep.csv writes them


@pytest.mark.parametrize("axis", ["undulation = [0.0, 0.5, 0.5]", "undulation = [1, 1.0]"])
def test_a_sweep_axis_that_names_a_value_twice_is_refused(axis, data_dir, tmp_path, capsys):
    job = (data_dir / "jobs" / "sweep.toml").read_text().replace(
        "undulation = [0.0, 0.5, 1.0]", axis)
    path = tmp_path / "sweep.toml"
    path.write_text(job)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "expected each value once (it would be simulated twice)" in err


def test_stills_on_one_frame_are_merged_with_a_warning_and_captioned_with_its_time(
        tiny_job, tmp_path, capsys, monkeypatch, llvm_variant):
    import mukade.render.composite as composite
    captions = []
    real = composite.side_by_side

    def spy(images, texts, title):
        captions.extend(texts)
        return real(images, texts, title)
    monkeypatch.setattr(composite, "side_by_side", spy)
    out = tmp_path / "run"
    job = tiny_job(*SHORT, "job.duration=1.0", "stills.times=[0.5, 0.54, 0.05]")
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    err = capsys.readouterr().err
    assert "stills.times 0.5 and 0.54 s fall on the same frame (5, t = 0.5 s at 10 fps)" in err
    assert sorted(p.name for p in (out / "stills").iterdir()) == ["frame_00000.png",
                                                                   "frame_00005.png"]
    assert captions == ["t = 0 s", "t = 0.5 s"]                # the frames' own times


def test_a_lossless_video_that_players_refuse_is_refused(tiny_job, capsys):
    assert main(["validate", str(tiny_job("video.crf=0"))]) == 2
    err = capsys.readouterr().err
    assert "video.crf: 0 is" in err and "expected" in err
    assert main(["validate", str(tiny_job("video.crf=1"))]) == 0
