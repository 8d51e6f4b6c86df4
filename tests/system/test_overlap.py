"""A frame worker composites and writes frames behind the one it traces (issue 24): the
files are the same bytes as one stage after another, and a bad setting stops a run early."""

from __future__ import annotations

import pytest

from mukade.jobs.runner.cli import main


def run(job, out, llvm_variant, *extra):
    return main(["run", str(job), "--out", str(out), "--variant", llvm_variant, "-q",
                 "--workers", "1", *extra])


@pytest.mark.slow
def test_overlapped_stages_write_the_same_bytes(tiny_job, tmp_path, llvm_variant,
                                                monkeypatch):
    job = tiny_job("job.duration=1.0", "render.keep_exr=true")
    for depth in ("0", "3"):
        monkeypatch.setenv("MUKADE_OVERLAP", depth)
        assert run(job, tmp_path / depth, llvm_variant) == 0
    names = sorted(p.relative_to(tmp_path / "0").as_posix()
                   for folder in ("frames", "raw", "stills") for p in
                   (tmp_path / "0" / folder).glob("*") if p.is_file())
    assert len([n for n in names if n.startswith("frames/")]) == 10
    assert any(n.startswith("raw/") for n in names)
    for name in names + ["video.mp4", "figure.png", "contact_sheet.png"]:
        assert (tmp_path / "3" / name).read_bytes() == (tmp_path / "0" / name).read_bytes(), \
            name


def test_a_bad_overlap_stops_the_run_before_it_writes(tiny_job, tmp_path, llvm_variant,
                                                      monkeypatch, capsys):
    monkeypatch.setenv("MUKADE_OVERLAP", "two")
    assert run(tiny_job(), tmp_path / "out", llvm_variant) == 2
    err = capsys.readouterr().err
    assert "MUKADE_OVERLAP='two': expected a whole number from 0 to 64" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
