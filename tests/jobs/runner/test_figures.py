"""The figures as the commands write them: a run's plots in both formats, a sweep's heatmap and
lines, mukade plot drawing the same bytes again, FK runs plotted, and mukade paper's figures
and tables."""

from __future__ import annotations

import csv
import hashlib
import json
import tomllib

import numpy as np
import pytest
import tomli_w
from helpers import artist, build

from mukade.analysis.metrics import run_metrics
from mukade.jobs.format.loader import load_job, resolve_job_path
from mukade.jobs.runner.cli import main
from mukade.jobs.runner.sweep import job_sweep_figures
from mukade.report.figures import figures, hex_colours
from mukade.sim.trajectory import Trajectory


@pytest.fixture(scope="module")
def four(data_dir, tmp_path_factory):
    """The four mixes simulated, with plots; (run folder, trajectory, metrics)."""
    raw = tomllib.loads((data_dir / "jobs" / "tiny.toml").read_text())
    raw["job"]["duration"] = 3.0
    raw["body"]["segments"] = 9
    raw["stills"]["times"] = []
    raw["plots"]["enabled"] = True
    raw["models"] = [{"label": label, "walk": w, "undulation": u}
                     for label, w, u in build.MIXES["verification1"]]
    folder = tmp_path_factory.mktemp("four")
    job = folder / "four.toml"
    job.write_text(tomli_w.dumps(raw))
    out = folder / "out"
    assert main(["simulate", str(job), "--out", str(out)]) == 0
    traj = Trajectory.load(out / "trajectory.npz")
    metrics = json.loads((out / "metrics.json").read_text())
    return out, traj, metrics


def test_a_run_writes_every_plot_as_png_and_svg(four):
    out, _, _ = four
    names = {p.name for p in (out / "plots").iterdir()}
    for plot in ("distance", "footfall", "phase", "foot_height", "footholds", "body_wave"):
        assert {f"{plot}.png", f"{plot}.svg"} <= names
        svg = (out / "plots" / f"{plot}.svg").read_text()
        assert "<dc:date>" not in svg                          # no date: the same bytes
    manifest = json.loads((out / "manifest.json").read_text())
    assert "plots/" in {o["path"] for o in manifest["outputs"]}


def test_the_heatmaps_ridge_is_the_fastest_undulation_for_each_walk(tmp_path, data_dir):
    out = tmp_path / "out"
    assert main(["simulate", str(data_dir / "jobs" / "sweep.toml"), "--out", str(out),
                 "--set", "plots.enabled=true"]) == 0
    assert (out / "heatmap.svg").exists() and (out / "lines.png").exists()
    with open(out / "sweep.csv") as fh:
        rows = [{k: (float(v) if k != "legs" and v else v) for k, v in r.items()}
                for r in csv.DictReader(fh)]
    best = {}
    for r in rows:
        if r["walk"] not in best or r["distance_m"] > best[r["walk"]][1]:
            best[r["walk"]] = (r["undulation"], r["distance_m"])
    job = load_job(data_dir / "jobs" / "sweep.toml")
    (_, figs), = job_sweep_figures(job, rows, [{}])
    line = artist(figs["heatmap"], "ridge")
    assert list(line.get_xdata()) == sorted(best)
    assert list(line.get_ydata()) == [best[w][0] for w in sorted(best)]
    top = max(rows, key=lambda r: r["distance_m"])
    star = artist(figs["heatmap"], "best").get_offsets()[0]
    assert tuple(star) == (top["walk"], top["undulation"])


def test_coinciding_thesis_points_stay_visible_and_labelled():
    job = load_job(resolve_job_path("paper/sweep"))
    rows = [{"walk": w, "undulation": u, "distance_m": w + u}
            for w in np.linspace(0, 1, 21) for u in np.linspace(0, 1, 21)]
    (_, figs), = job_sweep_figures(job, rows, [{}])
    fig = figs["heatmap"]
    gids = {a.get_gid() for ax in fig.axes for a in ax.get_children()}
    for label in ("1A", "1B", "1C", "1D", "2A", "2B", "2C", "2D", "3A", "3B", "3C"):
        assert any(g and g.startswith("mark:") and g.endswith(f":{label}") for g in gids), label
    assert "label:1D, 3C" in gids and "label:1A, 3A" in gids       # one point, both names
    assert "label:2B, 2D" in gids or "label:2D, 2B" in gids
    sizes = [artist(fig, f"mark:{g}").get_sizes()[0]
             for g in ("verification 1:1D", "verification 3:3C")]
    assert sizes[0] > sizes[1]                                     # nested, not hidden


def test_mukade_plot_draws_the_same_files_again(four, tmp_path, capsys):
    """Determinism on this machine: the plots drawn again are the same bytes."""
    out, _, _ = four
    before = {p.name: p.read_bytes() for p in (out / "plots").iterdir()}
    for p in (out / "plots").iterdir():
        p.unlink()
    assert main(["plot", str(out)]) == 0
    assert "wrote 12 files" in capsys.readouterr().out
    after = {p.name: p.read_bytes() for p in (out / "plots").iterdir()}
    assert after == before
    assert main(["plot", str(tmp_path)]) == 2
    assert "no trajectory.npz" in capsys.readouterr().err


def test_fk_runs_are_plotted_too(tiny_job, tmp_path):
    out = tmp_path / "out"
    assert main(["simulate", str(tiny_job("models[1].gait.legs=fk", "plots.enabled=true")),
                 "--out", str(out)]) == 0
    traj = Trajectory.load(out / "trajectory.npz")
    metrics = run_metrics(traj)
    assert [r.legs for r in metrics.models] == ["ik", "fk"]
    # beside IK legs, FK legs are drawn dashed, so that a legend in one colour tells them apart
    ax = figures(traj, hex_colours(traj.models))["distance"].axes[0]
    styles = {line.get_gid(): line.get_linestyle() for line in ax.get_lines()}
    assert styles == {"distance:A": "-", "distance:D": "--"}
    assert len(list((out / "plots").glob("*.svg"))) == 6


@pytest.mark.slow
def test_mukade_paper_writes_every_figure_and_table(tmp_path, llvm_variant, capsys):
    folder = tmp_path / "paper"
    assert main(["paper", "--out", str(folder), "--quality", "draft"]) == 0
    index = (folder / "README.md").read_text()
    for number in ("2_2", "2_3", "2_4", "3_3", "3_4", "4_1", "4_2", "4_3", "4_4"):
        assert (folder / f"figure_{number}.png").stat().st_size > 1000
        assert f"`figure_{number}.png`" in index
    for number in ("4_1", "4_2", "4_3"):
        table = (folder / f"table_{number}.md").read_text()
        assert table.startswith(f"# Table {number.replace('_', '.')}")
        assert f"`table_{number}.md`" in index
    assert "| thesis (m) | 41.175 | 58.888 | 59.152 |" in (folder / "table_4_3.md").read_text()
    # the page: every figure shown, every table in it, and the runs' own pages linked
    page = (folder / "index.html").read_text()
    for number in ("2_2", "3_4", "4_1", "4_4"):
        assert f'src="figure_{number}.png"' in page
    assert "<td>41.175</td>" in page
    for run in ("verification1", "verification2", "verification3"):
        assert (folder / "runs" / run / "index.html").is_file()
        assert f'href="runs/{run}/index.html"' in page


@pytest.mark.slow
def test_a_shortened_paper_run_leaves_out_the_late_figures(tmp_path, llvm_variant, capsys):
    folder = tmp_path / "paper"
    folder.mkdir()
    (folder / ".mukade").mkdir()
    (folder / "figure_4_2.png").write_bytes(b"from an earlier, full paper run")
    (folder / "figure_4_4.png").write_bytes(b"the user's own, not in the earlier index")
    (folder / "README.md").write_text("# The thesis' figures and tables, reproduced by mukade\n"
                                      "| `figure_4_2.png` | figure 4.2 |\n")
    # the earlier run's own record of what it wrote (the user's figure_4_4.png is not in it)
    with open(folder / ".mukade" / "files.jsonl", "w") as record:
        for name in ("figure_4_2.png", "README.md"):
            data = (folder / name).read_bytes()
            record.write(json.dumps({"path": name, "bytes": len(data),
                                     "sha256": hashlib.sha256(data).hexdigest()}) + "\n")
    assert main(["paper", "--out", str(folder), "--quality", "draft",
                 "--set", "job.duration=6"]) == 0
    err = capsys.readouterr().err
    assert err.count("10 s is after the end of the run shortened by --set job.duration=6") == 3
    assert "figure 4.2 (verification 1 at t = 10 s) is left out" in err
    assert (folder / "figure_4_1.png").is_file() and (folder / "figure_4_3.png").is_file()
    assert not (folder / "figure_4_2.png").exists()
    assert (folder / "figure_4_4.png").read_bytes().startswith(b"the user's own")
    (folder / "figure_4_4.png").unlink()
    index = (folder / "README.md").read_text()
    assert "t = 5 s" in index and "t = 10 s" not in index
    assert "the distance each covers in 6 s" in index
    # each figure is the still at the thesis' time, whatever stills the run makes
    assert main(["paper", "--out", str(folder), "--quality", "draft",
                 "--set", "stills.times=[10]"]) == 0
    assert (folder / "figure_4_2.png").is_file() and (folder / "figure_4_4.png").is_file()
    assert not (folder / "figure_4_1.png").exists() and not (folder / "figure_4_3.png").exists()
    assert "figure 4.2: verification 1, the models at t = 10 s" in \
        (folder / "README.md").read_text()


def test_a_paper_override_that_fits_no_job_writes_nothing(tmp_path, capsys):
    folder = tmp_path / "paper"
    for bad in ("job.durationx=1", "models[3].walk=0.5"):     # verification 3 has 3 models
        assert main(["paper", "--out", str(folder), "--set", bad]) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and bad.split("=")[0] in err
        assert not folder.exists()
    # the second bad value is found in the last job, before the first job is rendered
    assert "verification3.toml" in err
