"""Shared fixtures: small simulations of the thesis' models, computed once per session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sim.model import ModelSpec  # noqa: E402
from sim.simulate import sample_times, simulate  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"

#: every model of the three verification runs (walk, undulation)
PAPER_MODELS = sorted({(1.0, 0.0), (0.33, 0.66), (0.66, 0.33), (0.0, 1.0), (0.5, 0.0),
                       (0.5, 0.66), (0.5, 0.5), (0.5, 0.65), (0.111, 0.833)})


@pytest.fixture(scope="session")
def paper_run():
    """All paper models side by side, 6 s at 60 samples per second."""
    specs = [ModelSpec(label=f"m{i}", walk=w, undulation=u, lane_x=8.0 * i)
             for i, (w, u) in enumerate(PAPER_MODELS)]
    return simulate(specs, sample_times(6.0, 60), 60)


def pytest_addoption(parser):
    parser.addoption("--regen-thumbnails", action="store_true", default=False,
                     help="render the reference thumbnails in tests/data/thumbnails anew "
                     "(and pass the comparisons)")


@pytest.fixture(scope="session")
def regen_thumbnails(request):
    return request.config.getoption("--regen-thumbnails")


def _variant(name):
    from render.backend import probe
    ok, why = probe(name)
    if not ok:
        pytest.skip(f"Mitsuba variant {name} does not work here: {why}")
    return name


@pytest.fixture(scope="session")
def llvm_variant():
    return _variant("llvm_ad_rgb")


@pytest.fixture(scope="session")
def scalar_variant():
    return _variant("scalar_rgb")
