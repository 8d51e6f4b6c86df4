"""The flat ground met in closed form by the adaptive renderer (issue 24): found only where
the ground mesh is a level rectangle, the mesh put back for a uniform render (its bits as
before), and a sloped ground left to the BVH."""

from __future__ import annotations

import numpy as np

from mukade.jobs.format.loader import load_job
from mukade.jobs.runner.pictures import job_pipeline
from mukade.jobs.runner.run import simulate_job
from mukade.render.renderer import level_rectangle
from mukade.scene.ground import Track, ground_mesh

W, H, SPP = 160, 90, 4


def test_a_level_rectangle_is_found_and_nothing_else():
    track = Track.covering(np.array([0.0, 2.0]), 2.0, 60.0)
    vertices, faces = ground_mesh(track)
    z, x0, x1, y0, y1 = level_rectangle(vertices, faces)
    assert z == 0.0
    assert (x0, x1, y0, y1) == (vertices[:, 0].min(), vertices[:, 0].max(),
                                vertices[:, 1].min(), vertices[:, 1].max())
    tilted = vertices.copy()
    tilted[2, 2] = 0.01
    assert level_rectangle(tilted, faces) is None
    assert level_rectangle(vertices, faces[:1]) is None          # half of it: a triangle


def pipeline_of(job_path, llvm_variant, sampling):
    job = load_job(job_path)
    return job_pipeline(job, simulate_job(job), llvm_variant, W, H, SPP, threads=1,
                        sampling=sampling)


def test_the_uniform_render_meets_the_mesh_as_before(tiny_job, llvm_variant):
    job = tiny_job()
    mixed = pipeline_of(job, llvm_variant, "adaptive")
    assert mixed.renderer.plane is not None
    mixed.linear(5)
    assert mixed.renderer._ground_out                      # out of the BVH while adaptive
    uniform = mixed.linear(5, sampling="uniform")
    assert not mixed.renderer._ground_out
    alone = pipeline_of(job, llvm_variant, "uniform")
    assert np.array_equal(uniform, alone.linear(5))
    # and back: the adaptive frame is the same as before the uniform one
    assert np.array_equal(mixed.linear(5), mixed.linear(5, sampling="adaptive"))


def test_a_sloped_ground_stays_a_mesh(tiny_job, llvm_variant):
    pipeline = pipeline_of(tiny_job("ground.kind=\"slope\"", "ground.angle_deg=5"),
                           llvm_variant, "adaptive")
    assert pipeline.renderer.plane is None
    image = pipeline.linear(5)
    assert not pipeline.renderer._ground_out
    assert np.isfinite(image).all() and image.mean() > 0.05
