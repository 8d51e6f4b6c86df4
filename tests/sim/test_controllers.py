"""The leg controllers are plug-ins: a controller registered in sim/controllers.py alone is
simulated, validated in a trajectory, measured and tabled by the layers above, which ask the
registry, not the name."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from mukade.analysis.metrics import controller_pairs, run_metrics
from mukade.report.tables import distances_markdown
from mukade.sim import controllers
from mukade.sim.model import Dimensions, GaitSettings, ModelSpec
from mukade.sim.simulate import sample_times, simulate
from mukade.sim.trajectory import Trajectory

FPS = 15


def specs(*legs: str) -> list[ModelSpec]:
    return [ModelSpec(f"m{i}", 0.5, 0.5, lane_x=7.0 * i, gait=GaitSettings(legs=kind),
                      dims=Dimensions(segments=9)) for i, kind in enumerate(legs)]


@pytest.fixture
def fourth(monkeypatch):
    """A fourth controller, ``fk2``: FK legs under another name and other words, registered
    in the registry alone (what a new controller's author does)."""
    entry = replace(controllers.CONTROLLERS["fk"], name="fk2", short="FK2", words="FK2 legs",
                    paired_with=None)
    monkeypatch.setitem(controllers.CONTROLLERS, "fk2", entry)
    return entry


def test_every_controller_fills_its_rows_and_only_it_its_arrays():
    traj = simulate(specs(*controllers.CONTROLLERS), sample_times(1.0, FPS), FPS)
    assert list(traj.legs) == list(controllers.CONTROLLERS)
    for m, controller in enumerate(controllers.CONTROLLERS.values()):
        assert np.isfinite(traj.body_position[m]).all(), controller.name
        residual = np.isfinite(traj.ik_residual[m]).all()
        assert residual == controller.solves_ik, controller.name
        for name in ("foot_force", "mass"):
            has = np.isfinite(getattr(traj, name)[m]).all()
            assert has == (name in controller.arrays), (controller.name, name)


def test_a_registered_controller_is_simulated_saved_measured_and_tabled(fourth, tmp_path):
    times = sample_times(1.0, FPS)
    traj = simulate(specs("ik", "fk2"), times, FPS)
    reference = simulate(specs("ik", "fk"), times, FPS)
    # its rows are the FK rows it reuses, bit for bit
    assert np.array_equal(traj.body_position, reference.body_position, equal_nan=True)
    # a trajectory that names it is valid while it is registered
    (tmp_path / "trajectory.npz").write_bytes(traj.to_bytes())
    assert list(Trajectory.load(tmp_path / "trajectory.npz").legs) == ["ik", "fk2"]
    metrics = run_metrics(traj)
    assert [r.legs for r in metrics.models] == ["ik", "fk2"]
    assert np.isnan(metrics.models[1].ik_residual_max_m)         # it solves no IK
    assert controller_pairs(metrics.models) == []                 # paired with nothing
    table = distances_markdown(metrics, {}, "two controllers")
    assert "| legs | IK | FK2 |" in table


def test_a_paired_controller_is_set_beside_its_partner():
    metrics = run_metrics(simulate(specs("fk", "ik"), sample_times(1.0, FPS), FPS))
    (ik, fk), = controller_pairs(metrics.models)
    assert (ik.legs, fk.legs) == ("ik", "fk")
    assert "**IK and FK legs, mix by mix**" in distances_markdown(metrics, {}, "pairs")


def test_the_registry_holds_each_rule_once():
    ik, fk, physics = (controllers.CONTROLLERS[x] for x in ("ik", "fk", "physics"))
    assert ik.gait_problem(GaitSettings(legs="ik", duty_factor=0.8)).startswith("duty_factor")
    assert fk.gait_problem(GaitSettings(legs="fk", duty_factor=0.8)) is None
    assert fk.course_problem(GaitSettings(legs="fk"))[0] == "gait.balance"
    assert physics.course_problem(GaitSettings(legs="physics")) is None
    assert physics.course_problem(GaitSettings(legs="physics", right_stride=0.8))[0] == \
        "gait.right_stride"
    assert controllers.names(lambda c: c.prescribed) == ("fk", "physics")
