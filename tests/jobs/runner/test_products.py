"""What a run writes beside its trajectory, as each product's own tool reads it: the physics
models' MJCF, metrics.json's order, the EXR frames' camera, the video's colour tags; and what a
command says of a damaged or missing input."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest
from helpers import build

from mukade.jobs.runner.cli import main
from mukade.sim.trajectory import SCHEMA_VERSION, Trajectory


def physics_run(tmp_path, duration: float = 1.0, fps: int = 10, more: str = ""):
    """(job file, run folder) of one model "A B" with physics legs, simulated."""
    job = tmp_path / "job.toml"
    job.write_text(f'[job]\nname = "p"\nduration = {duration}\nfps = {fps}\n[plots]\n'
                   f'enabled = false\n{more}[gait]\nlegs = "physics"\n'
                   '[[models]]\nlabel = "A B"\nwalk = 0.5\nundulation = 0.5\n')
    out = tmp_path / "out"
    assert main(["simulate", str(job), "--out", str(out), "-q"]) == 0
    return job, out


def test_a_run_writes_each_physics_models_mjcf(tmp_path):
    import mujoco

    job, out = physics_run(tmp_path, more="[physics]\nfriction = 1.0\n")
    xml = (out / "physics" / "00_A_B.xml").read_text()
    model = mujoco.MjModel.from_xml_string(xml)
    assert model.nu == 21 * 6 + 20                  # a servo per leg joint and yaw joint
    assert 'friction="1 0.005 0.0001"' in xml
    # ready to open: a light, materials, and the start keyframe that holds the pose
    assert model.nlight >= 1 and model.nmat == 2 and model.nkey == 1
    traj = Trajectory.load(out / "trajectory.npz")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    head = data.xpos[model.body("s00").id]
    assert np.allclose(head, traj.body_position[0, 0, 0], atol=0.02)   # the run's start
    start_z = head[2]
    for _ in range(int(1.0 / model.opt.timestep)):                     # a second, held
        mujoco.mj_step(model, data)
    assert abs(data.xpos[model.body("s00").id][2] - start_z) < 0.05
    # and it is the model the run simulated: the same bodies, masses and joints
    from mukade.jobs.format.loader import load_job
    from mukade.sim import mjcf
    spec = load_job(job).model_specs()[0]
    simulated = mujoco.MjModel.from_xml_string(mjcf.model_xml(spec, spec.physics))
    assert (simulated.nq, simulated.nv, simulated.nu) == (model.nq, model.nv, model.nu)
    assert np.array_equal(simulated.body_mass, model.body_mass)


def test_the_physics_model_renders_lit(tmp_path, monkeypatch):
    """Offscreen (EGL), the model at its start keyframe is neither dark nor one colour."""
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    import subprocess
    import sys
    _, out = physics_run(tmp_path, duration=0.5)
    script = (
        "import sys, mujoco, numpy as np\n"
        "m = mujoco.MjModel.from_xml_path(sys.argv[1]); d = mujoco.MjData(m)\n"
        "mujoco.mj_resetDataKeyframe(m, d, 0); mujoco.mj_forward(m, d)\n"
        "r = mujoco.Renderer(m, 160, 120); cam = mujoco.MjvCamera()\n"
        "cam.lookat[:] = d.xpos[m.body('s00').id] - [0, 4, 0]; cam.distance = 14\n"
        "cam.elevation = -35; cam.azimuth = 90\n"
        "r.update_scene(d, cam); img = r.render()\n"
        "print(img.mean(), img.std(), len(np.unique(img.reshape(-1, 3), axis=0)))\n")
    res = subprocess.run([sys.executable, "-c", script, str(out / "physics" / "00_A_B.xml")],
                         capture_output=True, text=True, timeout=120)
    if res.returncode != 0:
        pytest.skip(f"no offscreen OpenGL here ({res.stderr.strip().splitlines()[-1][:80]})")
    mean, spread, colours = map(float, res.stdout.split())
    assert mean > 60 and spread > 10 and colours > 50


def test_without_mujoco_a_physics_run_says_so_in_one_line(tiny_job, tmp_path, capsys,
                                                          monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)          # import mujoco now fails
    out = tmp_path / "out"
    assert main(["simulate", str(tiny_job("gait.legs=physics")), "--out", str(out),
                 "-q"]) == 1
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and "needs the mujoco package" in said[0] and "run `make`" in said[0]


def test_metrics_json_holds_the_records_in_order(tiny_job, tmp_path):
    """metrics.json of a run is its metrics' JSON (RunMetrics.as_json, whose order of
    fields tests/analysis/test_metrics.py holds), the job's name and the thesis' distances
    beside them, NaN as null."""
    from mukade.analysis.metrics import run_metrics
    from mukade.files import json_safe
    out = tmp_path / "out"
    assert main(["simulate", str(tiny_job()), "--out", str(out), "-q"]) == 0
    metrics = run_metrics(Trajectory.load(out / "trajectory.npz"))
    written = json.loads((out / "metrics.json").read_text())
    assert written == json.loads(json.dumps(json_safe(metrics.as_json("tiny", {}))))


def test_a_missing_trajectory_is_a_clear_error(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "x")]) == 2            # no trajectory at all
    assert "no trajectory.npz" in capsys.readouterr().err


def test_a_damaged_trajectory_gets_one_clear_line(tmp_path, capsys):
    out = build.export(build.trajectory("tiny"), tmp_path / "good")
    good = (out / "trajectory.npz").read_bytes()
    with np.load(out / "trajectory.npz") as data:
        arrays = {k: data[k] for k in data.files if k != "phase"}
    cases = {"junk": "not a numpy .npz archive", "cut": "a damaged .npz archive",
             "missing": "no array phase; expected every array of docs/trajectory.md",
             "single": "a single numpy array", "newer": "schema version",
             "objects": "array phase holds Python objects",
             "header": "a damaged .npz archive (array phase: "}
    for name, why in cases.items():
        run = tmp_path / name
        run.mkdir()
        path = run / "trajectory.npz"
        if name == "junk":
            path.write_bytes(b"hello")
        elif name == "cut":
            path.write_bytes(good[:5000])
        elif name == "missing":
            np.savez(path, **arrays)
        elif name == "single":
            with path.open("wb") as fh:
                np.save(fh, np.zeros(3))
        elif name == "objects":
            np.savez(path, **arrays, phase=np.array([{}], dtype=object))
        elif name == "header":                         # a zip whose array has a bad header
            import zipfile
            with zipfile.ZipFile(path, "w") as archive:
                archive.writestr("phase.npy", b"\x93NUMPY\x01\x00\x10\x00{garbage}      \n"
                                 + b"x" * 10)
        else:
            np.savez(path, **{**arrays, "phase": 0, "schema_version": SCHEMA_VERSION + 1})
        assert main(["plot", str(run)]) == 1
        err = capsys.readouterr().err.strip()
        assert err.count(str(path)) == 1 and why in err, err
        assert len(err.splitlines()) == 1 and "internal error" not in err, err
        assert not (run / "plots").exists()


def test_exr_frames_carry_the_camera_and_the_time(tiny_job, tmp_path, llvm_variant):
    import OpenImageIO as oiio

    from mukade.jobs.format.loader import load_job
    from mukade.jobs.format.plan import picture_plan
    from mukade.scene.frames import Scene
    out = tmp_path / "run"
    job = tiny_job("render.keep_exr=true", "video.enabled=false")
    assert main(["run", str(job), "--out", str(out), "-q"]) == 0
    spec = oiio.ImageBuf(str(out / "raw" / "frame_00004.exr")).spec()
    assert spec.getattribute("mukade:frame") == 4
    assert spec.getattribute("mukade:time_s") == pytest.approx(0.4)
    assert spec.getattribute("mukade:fov_x_deg") == pytest.approx(40.0)
    traj = Trajectory.load(out / "trajectory.npz")
    scene = Scene(traj, picture_plan(load_job(job)).sized(160, 90))
    cam = scene.cameras[4]
    w2c = np.array(spec.getattribute("worldToCamera")).reshape(4, 4).T   # row vectors -> columns
    assert np.allclose(w2c, np.linalg.inv(cam.to_world()), atol=1e-5)
    w2s = np.array(spec.getattribute("worldToScreen")).reshape(4, 4).T
    point = traj.body_position[0, 4, 2]
    h = w2s @ np.append(point, 1.0)
    (px, py), _ = cam.project(point)
    assert h[0] / h[3] == pytest.approx((px - 80) / 80, abs=1e-4)
    assert h[1] / h[3] == pytest.approx((45 - py) / 80, abs=1e-4)


def test_the_video_is_tagged_bt709(tiny_job, tmp_path, llvm_variant):
    import imageio_ffmpeg
    out = tmp_path / "run"
    assert main(["run", str(tiny_job()), "--out", str(out), "-q"]) == 0
    res = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i",
                          str(out / "video.mp4")], capture_output=True, text=True)
    video = next(line for line in res.stderr.splitlines() if "Video:" in line)
    assert "yuv420p(tv, bt709" in video and "unknown" not in video, video


def test_mukade_replay_plays_a_physics_run_again(tmp_path, capsys):
    _, out = physics_run(tmp_path, duration=2.0, fps=30, more="[body]\nsegments = 9\n")
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    said = capsys.readouterr().out
    assert "A B: 2 s replayed from its servo targets" in said and "at most 2 %" in said
    (out / "physics" / "00_A_B.xml").unlink()
    assert main(["replay", str(out)]) == 2
    assert "00_A_B.xml: missing" in capsys.readouterr().err
