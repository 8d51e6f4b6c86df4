"""The metrics of a run as typed records: what names them, and how metrics.json holds them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import build

from mukade.analysis.biology import ROWS
from mukade.analysis.metrics import ModelMetrics, RunMetrics, run_metrics
from mukade.analysis.sweep import METRIC_COLUMNS


def test_every_metric_a_table_names_is_a_field():
    fields = {f.name for f in dataclasses.fields(ModelMetrics)}
    assert {key for key, *_ in ROWS} <= fields
    assert set(METRIC_COLUMNS) <= fields


def test_the_records_are_frozen_and_their_json_keeps_the_fields_order():
    metrics = run_metrics(build.trajectory("tiny"))
    assert isinstance(metrics, RunMetrics) and all(isinstance(m, ModelMetrics)
                                                   for m in metrics.models)
    with pytest.raises(dataclasses.FrozenInstanceError):
        metrics.models[0].distance_m = 1.0
    written = metrics.as_json("tiny", {})
    assert list(written) == ["duration_s", "samples", "fps", "fastest", "conclusion", "models",
                            "job"]
    for row, model in zip(written["models"], metrics.models, strict=True):
        assert list(row) == [f.name for f in dataclasses.fields(ModelMetrics)] + \
            ["paper_distance_m"]
        assert row["label"] == model.label and row["distance_m"] == model.distance_m


def test_the_plotted_series_agree_with_the_metrics_and_the_trajectory():
    from mukade.analysis.series import (
        distance_series,
        head_footholds,
        heading_kymograph,
        right_touchdowns,
        stepping_rows,
    )
    from mukade.sim.model import Dimensions, ModelSpec
    from mukade.sim.simulate import sample_times, simulate
    traj = simulate([ModelSpec("A", 0.5, 0.5), ModelSpec("B", 1.0, 0.0,
                                                         dims=Dimensions(segments=5))],
                    sample_times(3.0, 30), 30)
    metrics = run_metrics(traj)
    distance, speed = distance_series(traj)
    assert distance[:, 0].tolist() == [0.0, 0.0]
    assert distance[:, -1].tolist() == [m.distance_m for m in metrics.models]
    assert speed.shape == distance.shape
    rows = stepping_rows(traj)                                  # (M, 2N, F - 1)
    n = traj.foot_stance.shape[2]
    assert rows.shape == (2, 2 * n, traj.samples - 1)
    assert (rows[:, :n] == np.moveaxis(traj.foot_stance[:, :-1, :, 0], 1, 2)).all()
    kymo = heading_kymograph(traj)
    assert np.isnan(kymo[1, 5:]).all() and np.isfinite(kymo[1, :5]).all()
    onsets = right_touchdowns(traj, 0)
    assert onsets.shape[1] == 2 and (np.diff(onsets[:, 0]) >= 0).all()
    view = head_footholds(traj, 0)
    assert view["marks"].shape == (3, 2) and view["bodies"].shape == (3, n, 2)
    # the current foothold is one the head stands on, and the axis starts there
    assert any(np.allclose(view["marks"][1], h[:2]) for h in view["holds"])
    assert np.allclose(view["axis"][0], view["marks"][1])
