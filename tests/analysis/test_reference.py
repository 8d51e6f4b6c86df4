"""Agreement with stored references: the paper jobs' trajectories and metrics against values
stored in tests/data/reference/, each compared within a tolerance chosen from what the physics
and the pictures need, so they pass on any machine (other CPUs and SIMD paths round the last
bits of transcendental functions differently).

Every test here carries the ``reference`` marker, and so do the reference thumbnails
(tests/test_render.py). ``test_references_hold_with_numpys_dispatch_narrowed`` runs all of
them again in a subprocess with numpy's dispatch narrowed to its baseline, to see another
machine's arithmetic on this one. ``pytest --regen-references`` stores the values anew.

Determinism on one machine (the same bytes from two productions) is tested elsewhere, each
test saying so.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import DATA, ROOT, TESTS, build

from mukade.analysis.metrics import RunMetrics, run_metrics

pytestmark = pytest.mark.reference

REFERENCE = DATA / "reference"
TRAJECTORIES = REFERENCE / "paper_trajectories.npz"
METRICS = REFERENCE / "paper_metrics.json"
#: the jobs whose trajectories are stored (IK legs, the thesis' own runs)
IK_JOBS = ("verification1", "verification2", "verification3")
#: the jobs whose metrics are stored: the IK runs and every mix with IK and FK legs
METRIC_JOBS = IK_JOBS + ("ik_vs_fk",)
#: the samples stored: every 17th (17 is prime to the 30 samples of a gait cycle at the paper
#: jobs' 30 fps, so the stored samples meet every phase of the cycle) and the last
STRIDE = 17

#: tolerances of the stored arrays, in their own units (metres, radians, seconds). Discrete
#: arrays (stance flags, foothold numbers, labels, counts) must be equal.
DEFAULT_TOLERANCE = 1e-6     # 1 um (or 1 urad): 1000x finer than the thesis' mm; the body's
#                              closed forms agree across machines to about 1e-12
IK_TOLERANCE = {             # what inverse kinematics solves: CCD stops within 1e-6 m of
    "foot_position": 1e-5,   # its target, and another machine's rounding may take one sweep
    "joint_angles": 1e-5,    # more or less, anywhere within that; 10x its stopping distance
    "ik_residual": 1e-5,     # (0.01 mm, 0.01 mrad) is still 100x finer than the thesis' mm
}
#: metrics: lengths in metres, angles in degrees, counts of waves, ratios; 1e-6 of each is far
#: below what a table prints (mm, 0.01 degree) and far above rounding (relative 1e-12); the
#: IK residuals are the CCD's own precision, as above. FK's body comes from an iterative median
#: each step, but measured, its metrics respond linearly to a change of the inputs (weights
#: changed by a relative 1e-13 move them by at most 1.5e-10 m, over 300 steps): a rounding-
#: sized change stays some 10^6 below this
METRIC_TOLERANCE = 1e-6
METRIC_TOLERANCES = {"ik_residual_max_m": 1e-5, "ik_residual_mean_m": 1e-5}


def stored_samples(samples: int) -> np.ndarray:
    return np.unique(np.r_[np.arange(0, samples, STRIDE), samples - 1])


def sampled(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The arrays of a trajectory at the stored samples (axis 1 of the per-sample arrays)."""
    samples = len(arrays["time"])
    keep = stored_samples(samples)
    out = {}
    for name, value in arrays.items():
        if name == "time":
            value = value[keep]
        elif value.ndim >= 2 and value.shape[1] == samples:
            value = value[:, keep]
        out[name] = value
    return out


def _metric_values(metrics: RunMetrics) -> dict:
    """{label: {key: value}} of a run's metrics, numbers as floats (NaN as None)."""
    rows = {}
    for row in metrics.models:
        rows[row.label] = {k: (None if isinstance(v, float) and math.isnan(v) else v)
                           for k, v in row.as_dict().items() if k != "label"}
    return {"fastest": metrics.fastest, "models": rows}


@pytest.fixture(scope="module")
def paper_runs():
    return {name: build.trajectory(name) for name in METRIC_JOBS}


@pytest.fixture(scope="module")
def references(paper_runs, request):
    """The stored references, written anew first under ``--regen-references``."""
    if request.config.getoption("--regen-references"):
        REFERENCE.mkdir(parents=True, exist_ok=True)
        arrays = {f"{name}/{key}": value for name in IK_JOBS
                  for key, value in sampled(paper_runs[name].to_arrays()).items()}
        np.savez_compressed(TRAJECTORIES, **arrays)
        values = {name: _metric_values(run_metrics(paper_runs[name])) for name in METRIC_JOBS}
        METRICS.write_text(json.dumps(values, indent=1, sort_keys=True) + "\n")
    for path in (TRAJECTORIES, METRICS):
        if not path.exists():
            pytest.fail(f"no reference {path}; run pytest --regen-references")
    with np.load(TRAJECTORIES) as data:
        arrays = {key: data[key] for key in data.files}
    return arrays, json.loads(METRICS.read_text())


def tolerance(name: str) -> float:
    return IK_TOLERANCE.get(name, DEFAULT_TOLERANCE)


@pytest.mark.parametrize("name", IK_JOBS)
def test_paper_ik_trajectories_agree_with_the_stored_reference(name, paper_runs, references):
    """Reference (values within tolerances): every array of the thesis' IK runs, at every
    17th sample and the last."""
    stored, _ = references
    got = sampled(paper_runs[name].to_arrays())
    want = {key.split("/", 1)[1]: value for key, value in stored.items()
            if key.startswith(f"{name}/")}
    assert set(got) == set(want), f"{name}: arrays {sorted(set(got) ^ set(want))}"
    for key, value in got.items():
        ref = want[key]
        assert value.shape == ref.shape and value.dtype == ref.dtype, (name, key)
        if value.dtype.kind == "f":
            assert np.array_equal(np.isnan(value), np.isnan(ref)), (name, key)
            worst = float(np.nanmax(np.abs(value - ref), initial=0.0))
            assert worst <= tolerance(key), f"{name}: {key} differs by {worst:.3g}, " \
                f"more than {tolerance(key):g}"
        else:
            assert np.array_equal(value, ref), f"{name}: {key} differs"


@pytest.mark.parametrize("name", METRIC_JOBS)
def test_paper_metrics_agree_with_the_stored_reference(name, paper_runs, references):
    """Reference (values within tolerances): every metric of every model of the paper runs,
    IK and FK legs, and which model was fastest."""
    _, stored = references
    got = _metric_values(run_metrics(paper_runs[name]))
    want = stored[name]
    assert got["fastest"] == want["fastest"], name
    assert set(got["models"]) == set(want["models"]), name
    for label, row in got["models"].items():
        ref = want["models"][label]
        assert set(row) == set(ref), (name, label)
        for key, value in row.items():
            if isinstance(value, str) or value is None or ref[key] is None:
                assert value == ref[key], (name, label, key)
                continue
            limit = METRIC_TOLERANCES.get(key, METRIC_TOLERANCE)
            assert abs(value - ref[key]) <= limit, \
                f"{name}: {label} {key} is {value!r}, the reference {ref[key]!r} (within {limit:g})"


def narrowed_features() -> list[str]:
    """The SIMD targets numpy dispatches to on this machine above its baseline (what
    ``numpy.show_runtime()`` lists as found): disabling them all runs numpy's baseline code."""
    try:                                        # where numpy.show_runtime() reads them
        from numpy._core import _multiarray_umath as umath
    except ImportError:                         # numpy 1.x
        from numpy.core import _multiarray_umath as umath
    found = umath.__cpu_features__
    return [name for name in umath.__cpu_dispatch__
            if found.get(name) and name not in umath.__cpu_baseline__]


@pytest.mark.slow
def test_references_hold_with_numpys_dispatch_narrowed(tmp_path):
    """Every reference test again, in a subprocess whose numpy runs its baseline code only
    (NPY_DISABLE_CPU_FEATURES set to the targets found above the baseline): another machine's
    arithmetic, seen on this one."""
    if os.environ.get("NPY_DISABLE_CPU_FEATURES"):
        pytest.skip("numpy's dispatch is narrowed already (this is the narrowed run)")
    features = narrowed_features()
    if not features:
        pytest.skip("numpy dispatches to nothing above its baseline here: nothing to disable")
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=" ".join(features))
    here = Path(__file__).resolve().parent
    res = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "reference",
         "--basetemp", str(tmp_path / "narrowed"), str(TESTS)],
        env=env, cwd=ROOT, capture_output=True, text=True, timeout=1500)
    tail = "\n".join(res.stdout.splitlines()[-15:])
    assert res.returncode == 0, f"with {env['NPY_DISABLE_CPU_FEATURES']} disabled:\n{tail}"
    assert " passed" in tail and "failed" not in tail, tail
    check = subprocess.run([sys.executable, "-c", "import test_reference as t; "
                            "print(t.narrowed_features())"],
                           env=dict(env, PYTHONPATH=str(TESTS)), cwd=here,
                           capture_output=True, text=True, timeout=60)
    assert check.stdout.strip() == "[]", f"numpy did not narrow its dispatch: {check.stderr}"
