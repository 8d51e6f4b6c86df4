"""A real cluster fault: frames rendered on a Ray cluster of four nodes on this machine (Ray's
own test-cluster utilities: a head without CPUs and three worker nodes of one CPU), the node of
one of the two actors removed in the middle of the run; the run completes with the frames a
local run makes."""

import threading
import time

import pytest

from mukade.jobs.runner.cli import main

ray = pytest.importorskip("ray")
cluster_utils = pytest.importorskip("ray.cluster_utils")
pytestmark = pytest.mark.slow


def test_a_worker_node_lost_mid_run_changes_no_frame(tiny_job, tmp_path, llvm_variant,
                                                     run_files):
    """Determinism on this machine: frames rendered on a cluster that loses a node are the
    bytes of a local run's."""
    if ray.is_initialized():
        ray.shutdown()
    job = tiny_job("job.duration=6", "stills.times=[3.0]", "stills.contact_sheet=0")
    local = tmp_path / "local"
    assert main(["run", str(job), "--out", str(local), "--workers", "2", "-q"]) == 0
    cluster = cluster_utils.Cluster(initialize_head=True,
                                    head_node_args={"num_cpus": 0, "include_dashboard": False})
    try:
        nodes = [cluster.add_node(num_cpus=1) for _ in range(3)]
        cluster.wait_for_nodes()
        out = tmp_path / "cluster"
        removed = []

        def remove_a_node():
            from ray._private import state  # the actors' places, without a dashboard
            deadline = time.time() + 300
            while time.time() < deadline:
                done = len(list((out / "frames").glob("*.png"))) if (out / "frames").is_dir() \
                    else 0
                if done >= 15:
                    used = {a["Address"]["NodeID"] for a in state.actors().values()
                            if a["State"] == "ALIVE"}
                    node = next(n for n in nodes if n.node_id in used)   # an actor's node
                    removed.append(done)
                    cluster.remove_node(node, allow_graceful=False)
                    return
                time.sleep(0.05)
        remover = threading.Thread(target=remove_a_node, daemon=True)
        remover.start()
        code = main(["run", str(job), "--out", str(out), "--executor", "ray", "--address",
                     cluster.address, "--workers", "2", "-q"])
        remover.join(timeout=60)
        assert code == 0
        assert removed and removed[0] < 60               # the node went while frames were due
        frames = sorted(p.name for p in (local / "frames").glob("*.png"))
        assert len(frames) == 60
        products = [f"frames/{name}" for name in frames] + ["video.mp4", "figure.png",
                                                             "stills/frame_00030.png"]
        assert run_files(out, products) == run_files(local, products)
    finally:
        if ray.is_initialized():
            ray.shutdown()
        cluster.shutdown()
