"""`mukade simulate` end to end on a short job, in a temporary folder (the pictures of
`mukade run` are tested in test_pictures_run.py)."""

import csv
import hashlib
import json

import numpy as np
import pytest

from mukade.files import TEMP_SUFFIX
from mukade.jobs.runner.cli import main
from mukade.sim.trajectory import Trajectory

#: the tiny job as a 1.5 s run at 20 fps of two models, one with a thesis distance
SHORT = ("job.name=short", "job.title=Short run", "job.duration=1.5", "job.fps=20",
         "body.segments=8", "models[1].label=B", "models[1].walk=0.33",
         "models[1].undulation=0.66", "models[1].paper_distance=5.0", "stills.times=[]")


@pytest.fixture(scope="module")
def run_dir(module_job, tmp_path_factory):
    job = module_job(*SHORT, name="short.toml")
    out = tmp_path_factory.mktemp("run") / "out"
    assert main(["simulate", str(job), "--out", str(out)]) == 0
    return out


def test_files_and_manifest(run_dir):
    names = {"trajectory.npz", "metrics.json", "distances.csv", "distances.md", "biology.md",
             "index.html", "manifest.json"}
    assert names <= {p.name for p in run_dir.iterdir()}
    assert not [p for p in run_dir.rglob("*") if TEMP_SUFFIX in p.name]       # no temp files left
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert manifest["job"]["job"]["name"] == "short"
    assert manifest["job"]["models"][1]["paper_distance"] == 5.0
    assert manifest["versions"]["numpy"] == np.__version__
    assert manifest["started"] <= manifest["finished"]
    listed = {o["path"]: o for o in manifest["outputs"]}
    assert set(listed) == names - {"manifest.json"}
    for name, entry in listed.items():
        data = (run_dir / name).read_bytes()
        assert entry["bytes"] == len(data)
        assert entry["sha256"] == hashlib.sha256(data).hexdigest()


def test_trajectory_file(run_dir):
    tr = Trajectory.load(run_dir / "trajectory.npz")
    M, F, N = 2, 31, 8                     # frames 0..30: 1.5 s at 20 fps plus the end state
    assert tr.time.shape == (F,) and tr.time[-1] == pytest.approx(1.5)
    assert np.allclose(np.diff(tr.time), 1 / 20)
    assert list(tr.labels) == ["A", "B"]
    assert tr.body_position.shape == (M, F, N, 3)
    assert tr.body_forward.shape == (M, F, N, 3)
    assert np.allclose(np.linalg.norm(tr.body_forward, axis=-1), 1)
    assert tr.foot_position.shape == (M, F, N, 2, 3)
    assert tr.foot_stance.shape == (M, F, N, 2) and tr.foot_stance.dtype == bool
    assert tr.joint_angles.shape == (M, F, N, 2, 3)
    assert tr.segment_spacing.shape == (M,) and tr.leg_reach.shape == (M,)
    assert list(tr.walk) == [1.0, 0.33] and list(tr.undulation) == [0.0, 0.66]
    # lanes along x, A on +x; everyone starts at y = 0
    assert tr.body_position[0, 0, 0, 0] > tr.body_position[1, 0, 0, 0]
    assert np.allclose(tr.body_position[:, 0, 0, 1], 0)


def test_metrics_and_tables(run_dir):
    metrics = json.loads((run_dir / "metrics.json").read_text())
    rows = {r["label"]: r for r in metrics["models"]}
    tr = Trajectory.load(run_dir / "trajectory.npz")
    assert rows["A"]["distance_m"] == pytest.approx(tr.body_position[0, -1, 0, 1])
    assert rows["B"]["distance_m"] > rows["A"]["distance_m"] and metrics["fastest"] == "B"
    for r in rows.values():
        assert r["max_stance_slip_m"] < 1e-6 and r["ik_residual_max_m"] <= 1e-6
        assert 0.97 < r["spacing_ratio_min"] <= r["spacing_ratio_max"] <= 1.0 + 1e-9
        assert r["mean_speed_m_s"] == pytest.approx(r["distance_m"] / 1.5)
    with open(run_dir / "distances.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [t["label"] for t in table] == ["A", "B"]
    assert float(table[1]["distance_m"]) == pytest.approx(rows["B"]["distance_m"], abs=1e-3)
    assert table[1]["paper_distance_m"] == "5.000" and table[0]["paper_distance_m"] == ""
    md = (run_dir / "distances.md").read_text()
    assert "| walk | 1 | 0.33 |" in md and "| thesis (m) |  | 5.000 |" in md


def test_rerun_replaces_files_in_place(run_dir, tiny_job, capsys):
    """Determinism on this machine: a second run writes the same trajectory bytes."""
    job = tiny_job(*SHORT)
    before = (run_dir / "trajectory.npz").read_bytes()
    assert main(["simulate", str(job), "--out", str(run_dir)]) == 0
    assert (run_dir / "trajectory.npz").read_bytes() == before      # deterministic
    assert "fastest: B" in capsys.readouterr().out


def test_default_output_folder(tmp_path, tiny_job, monkeypatch):
    monkeypatch.chdir(tmp_path)
    job = tiny_job(*SHORT)
    assert main(["simulate", str(job), "--set", "job.duration=0.5"]) == 0
    assert (tmp_path / "output" / "short" / "manifest.json").exists()


def test_ik_and_fk_lanes_of_a_mix_are_tabled_side_by_side(tiny_job, tmp_path):
    job = tiny_job(*SHORT, "models[1].walk=1.0", "models[1].undulation=0.0",
                   "models[1].gait.legs=fk", "models[1].label=A FK", "models[0].label=A IK")
    out = tmp_path / "out"
    assert main(["simulate", str(job), "--out", str(out)]) == 0
    md = (out / "distances.md").read_text()
    assert "| legs | IK | FK |" in md and "**IK and FK legs, mix by mix**" in md
    metrics = json.loads((out / "metrics.json").read_text())
    ik, fk = metrics["models"]
    assert (ik["legs"], fk["legs"]) == ("ik", "fk")
    row = next(line for line in md.splitlines() if line.startswith("| 1 | 0 |"))
    assert f"{ik['distance_m']:.2f}" in row and f"{fk['distance_m']:.2f}" in row
    with open(out / "distances.csv") as fh:
        assert [r["legs"] for r in csv.DictReader(fh)] == ["ik", "fk"]
