"""The Ray executor, against a local Ray instance started here (2 CPUs): it must write the
same frames as a local run."""

import pytest

from jobs.cli import main

from test_scale import JOB, files

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_ray_address_that_does_not_answer_is_a_clear_error(tmp_path, capsys, llvm_variant):
    if ray.is_initialized():
        pytest.skip("a Ray instance is already connected in this process")
    job = tmp_path / "scale.toml"
    job.write_text(JOB)
    code = main(["run", str(job), "--out", str(tmp_path / "x"), "--executor", "ray",
                 "--address", "127.0.0.1:1"])
    assert code == 1
    assert "cannot connect to Ray" in capsys.readouterr().err


def test_ray_run_writes_the_same_files_as_a_local_run(tmp_path, local_ray, llvm_variant):
    job = tmp_path / "scale.toml"
    job.write_text(JOB)
    local, remote = tmp_path / "local", tmp_path / "ray"
    assert main(["run", str(job), "--out", str(local), "--workers", "2"]) == 0
    assert main(["run", str(job), "--out", str(remote), "--executor", "ray",
                 "--workers", "2"]) == 0
    assert files(remote) == files(local)
