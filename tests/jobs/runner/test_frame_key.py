"""The ledger's key of a job's frames: everything that decides pixels, and nothing else."""

from __future__ import annotations

import importlib.util

import pytest

from mukade.jobs.engine.provenance import source_key
from mukade.jobs.format.loader import load_job
from mukade.jobs.format.plan import picture_plan
from mukade.jobs.runner.pictures import PIXEL_PACKAGES, frame_key_base
from mukade.render.image import ImageSpec


def key(job) -> str:
    return frame_key_base(picture_plan(job), "scalar_rgb", ImageSpec(320, 180, 4, "uniform"))


def test_what_changes_pixels_changes_the_key_and_nothing_else_does(tiny_job):
    base = key(load_job(tiny_job()))
    for same in ("job.title=another", "plots.enabled=true", "video.crf=30",
                 "stills.times=[0.5]", "render.frames=false"):
        assert key(load_job(tiny_job(same))) == base, same
    for other in ("camera.tilt_deg=30", "lanes.spacing=9", "render.seed=3",
                  "models[0].walk=0.25", "render.labels=false"):
        assert key(load_job(tiny_job(other))) != base, other
    plan = picture_plan(load_job(tiny_job()))
    assert frame_key_base(plan, "llvm_ad_rgb", ImageSpec(320, 180, 4, "uniform")) != base
    assert frame_key_base(plan, "scalar_rgb", ImageSpec(320, 180, 9, "uniform")) != base


def test_the_code_key_is_of_packages_named_as_packages():
    """The pixel packages are importable by name (a package that moved or was renamed fails
    here, not silently); the key of the code is that of their modules and nothing else."""
    for name in PIXEL_PACKAGES:
        assert importlib.util.find_spec(name).submodule_search_locations, name
    assert source_key(PIXEL_PACKAGES) == source_key(PIXEL_PACKAGES)
    assert source_key(PIXEL_PACKAGES) != source_key(PIXEL_PACKAGES + ("mukade.report",))
    assert source_key(("mukade.sim",)) != source_key(("mukade.scene",))
    with pytest.raises(ValueError, match="not an importable package"):
        source_key(("mukade.no_such_layer",))
