"""gait.duty_factor: each leg down for that fraction of its cycle (FK and physics legs).

The duty factor, the wave direction and the feet down are measured on the trajectory's
foot_stance and feet (the metrics read those arrays), not taken from the gait law.
"""

from __future__ import annotations

import numpy as np
import pytest

from mukade.analysis.metrics import run_metrics
from mukade.sim.gait import duty_phases
from mukade.sim.model import GaitSettings, ModelSpec
from mukade.sim.simulate import sample_times, simulate

MIXES = {"A": (0.5, 0.5), "B": (1.0, 0.0), "D": (1.0, 0.5)}


def fk_run(duty: float, balance="force", wave="retrograde", duration=4.0):
    gait = GaitSettings(legs="fk", balance=balance, duty_factor=duty, wave_direction=wave)
    specs = [ModelSpec(label, w, u, lane_x=7.0 * i, gait=gait)
             for i, (label, (w, u)) in enumerate(MIXES.items())]
    return simulate(specs, sample_times(duration, 30), 30)


def test_a_leg_stands_for_its_duty_factor_of_each_cycle():
    psi = np.linspace(-4 * np.pi, 6 * np.pi, 200_000, endpoint=False)   # five whole cycles
    for duty in (0.5, 0.6, 0.8):
        phi, stance, rate = duty_phases(psi, duty)
        assert stance.mean() == pytest.approx(duty, abs=1e-3)
        assert np.all(np.diff(phi) > 0)                           # it only moves on
        assert np.abs(np.diff(phi)).max() < 1e-3                  # without a jump
        # the thesis' stance intervals of phi: a right leg is down while phi - pi/2 is in
        # [0, pi) of its cycle (but for rounding where a stance begins or ends)
        rest = np.mod(phi - 0.5 * np.pi, 2 * np.pi)
        edge = np.abs(np.remainder(rest + 0.5 * np.pi, np.pi) - 0.5 * np.pi) < 1e-9
        assert np.array_equal(stance[~edge], rest[~edge] < np.pi)
    phi, stance, rate = duty_phases(psi, 0.5)
    assert np.allclose(phi, psi) and np.all(rate == 1.0)          # the thesis' gait


@pytest.mark.parametrize("balance", ["force", "force_torque"])
@pytest.mark.parametrize("duty", [0.5, 0.65, 0.8])
def test_the_measured_duty_factor_is_the_gaits(duty, balance):
    for row in run_metrics(fk_run(duty, balance)).models:
        assert row.duty_factor == pytest.approx(duty, abs=0.02), (row.label, duty)


def test_a_millipede_gait_stands_on_several_feet_per_side_and_both_of_a_segment():
    traj = fk_run(0.8)
    for m in range(traj.models):
        stance = traj.foot_stance[m]                              # (F, N, 2)
        per_side = stance.sum(axis=1)                             # feet down on each side
        assert per_side.min() >= 0.8 * stance.shape[1] - 3        # most of each side, always
        both = stance.all(axis=2).mean()                          # a segment on both feet
        assert both == pytest.approx(0.6, abs=0.03)               # 2 x 0.8 - 1
    thesis = fk_run(0.5)
    assert not thesis.foot_stance.all(axis=-1).any()              # one foot down at a time


def test_a_direct_millipede_wave_runs_tail_to_head():
    rows = run_metrics(fk_run(0.8, wave="direct")).models
    assert all(r.leg_wave_direction == "tail to head" for r in rows)
    assert all(r.duty_factor == pytest.approx(0.8, abs=0.02) for r in rows)


def test_the_stance_feet_stand_where_they_came_down_less_the_slip():
    """Each contact's foot starts where the trajectory's foothold says (a contact is a run
    of one foot's stance samples)."""
    traj = fk_run(0.7, duration=2.0)
    for m in range(traj.models):
        ids = traj.foothold_id[m]
        down = ids >= 0
        assert np.array_equal(down, traj.foot_stance[m])
        first = down & ~np.concatenate([np.zeros_like(down[:1]), down[:-1]])
        assert np.allclose(traj.footholds[m][ids[first]], traj.foot_position[m][first])


def test_physics_legs_take_the_duty_factor_as_servo_targets():
    """The feet's forces decide stance on a body with mass: a foot lingers down a little
    longer than its servo's stance, so the measured duty factor is a little above the
    prescribed one, and rises with it."""
    measured = []
    for duty in (0.5, 0.75):
        gait = GaitSettings(legs="physics", duty_factor=duty)
        traj = simulate([ModelSpec("D", 1.0, 0.5, gait=gait)], sample_times(2.0, 30), 30)
        measured.append(run_metrics(traj).models[0].duty_factor)
    assert measured[0] < measured[1]
    assert 0.5 <= measured[0] < 0.65 and 0.75 <= measured[1] < 0.9
