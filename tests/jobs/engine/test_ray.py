"""The Ray executor, against a local Ray instance started here (2 CPUs): it must write the
same frames, and the same sweep table, as a local run."""

import pytest

from mukade.jobs.runner.cli import main

ray = pytest.importorskip("ray")
pytestmark = pytest.mark.slow

SMALL = ("job.duration=2.0", "stills.times=[1.0, 2.0]")
@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_address_that_does_not_answer_is_a_clear_error(tiny_job, tmp_path, capsys,
                                                           llvm_variant):
    if ray.is_initialized():
        pytest.skip("a Ray instance is already connected in this process")
    code = main(["run", str(tiny_job(*SMALL)), "--out", str(tmp_path / "x"), "--executor",
                 "ray", "--address", "127.0.0.1:1"])
    assert code == 1
    assert "cannot connect to Ray" in capsys.readouterr().err


def test_ray_run_writes_the_same_files_as_a_local_run(tiny_job, tmp_path, local_ray,
                                                      llvm_variant, run_files):
    job = tiny_job(*SMALL)
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert main(["run", str(job), "--out", str(local), "--workers", "2"]) == 0
    assert main(["run", str(job), "--out", str(remote), "--executor", "ray",
                 "--workers", "2"]) == 0
    products = ["video.mp4", "figure.png", "contact_sheet.png", "stills/frame_00020.png",
                "trajectory.npz", "metrics.json"]
    assert run_files(remote, products) == run_files(local, products)
    assert len(list((remote / "frames").glob("*.png"))) == 20


def test_a_sweep_runs_on_ray(tmp_path, local_ray, data_dir):
    """Determinism on this machine: a sweep on Ray writes the bytes of a local one."""
    job = data_dir / "jobs" / "sweep.toml"
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert main(["run", str(job), "--out", str(local), "--workers", "2"]) == 0
    assert main(["run", str(job), "--out", str(remote), "--executor", "ray",
                 "--workers", "2"]) == 0
    rows = (remote / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 15                            # 5 walk x 3 undulation weights
    assert (remote / "sweep.csv").read_bytes() == (local / "sweep.csv").read_bytes()


def test_more_workers_than_the_cluster_has_cpus_do_not_hang(tiny_job, tmp_path, local_ray,
                                                            llvm_variant, capsys):
    out = tmp_path / "ray"
    assert main(["run", str(tiny_job(*SMALL)), "--out", str(out), "--executor", "ray",
                 "--workers", "5", "-q"]) == 0
    assert "warning: --workers 5: the Ray cluster has 2 CPU(s); using 2 actor(s)" in \
        capsys.readouterr().err
    assert len(list((out / "frames").glob("*.png"))) == 20


def test_a_malformed_ray_address_is_bad_input(tiny_job, tmp_path, capsys):
    for address in ("nocolon", "127.0.0.1:99999", "host:"):
        assert main(["run", str(tiny_job(*SMALL)), "--out", str(tmp_path / "x"),
                     "--executor", "ray", "--address", address]) == 2
        assert "not host:port with a port in 1..65535" in capsys.readouterr().err
        assert not (tmp_path / "x").exists()
