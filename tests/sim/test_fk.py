"""Forward-kinematics legs: prescribed joint angles, a body carried by its feet, slip measured.

Every check reads the trajectory's arrays; the slip and the feet are recomputed here, from
foot_position and from the documented joint-angle convention (docs/trajectory.md), not taken
from the simulator's own metrics.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mukade.analysis.metrics import run_metrics
from mukade.sim.friction import dry_median, dry_median_path
from mukade.sim.model import Dimensions, GaitSettings, ModelSpec
from mukade.sim.posture import swing_problem
from mukade.sim.simulate import sample_times, simulate
from mukade.sim.world import GroundSpec, PathSpec, World

FK = GaitSettings(legs="fk")
MIXES = [(1.0, 0.0), (0.33, 0.66), (0.5, 0.5), (0.0, 1.0), (0.0, 0.0)]


def fk_run(fps=37, duration=4.0, **gait):
    """The mixes side by side with FK legs; 37 fps puts no sample on a stance switch."""
    specs = [ModelSpec(f"m{i}", w, u, lane_x=8.0 * i, gait=replace(FK, **gait))
             for i, (w, u) in enumerate(MIXES)]
    return simulate(specs, sample_times(duration, fps), fps)


@pytest.fixture(scope="module")
def run():
    return fk_run()


def feet_from_angles(traj, m):
    """The foot tips by forward kinematics of the joint angles, as docs/trajectory.md states
    the convention: L0 yaw from the outward lateral axis towards the front, L1 the femur's
    elevation, L2 the tibia relative to the femur."""
    n = traj.segments(m)
    d = {k: float(v[m]) for k, v in traj.dims.items()}
    body = traj.body_position[m, :, :n]
    fwd = traj.body_forward[m, :, :n]
    right = np.stack([fwd[..., 1], -fwd[..., 0], np.zeros(fwd.shape[:-1])], axis=-1)
    outward = np.stack([-right, right], axis=2)                       # left, right
    yaw, l1, l2 = np.moveaxis(traj.joint_angles[m, :, :n], -1, 0)
    along = np.cos(yaw)[..., None] * outward + np.sin(yaw)[..., None] * fwd[:, :, None]
    reach = (d["coxa_length"] + d["femur_length"] * np.cos(l1)
             + d["tibia_length"] * np.cos(l1 + l2))
    up = d["femur_length"] * np.sin(l1) + d["tibia_length"] * np.sin(l1 + l2)
    feet = body[:, :, None] + d["hip_offset"] * outward + reach[..., None] * along
    feet[..., 2] += up
    return feet


def test_joint_angles_are_periodic_in_the_gait_cycle():
    traj = fk_run(fps=40, duration=4.0)                  # C = 2: one cycle is 40 samples
    a = traj.joint_angles[:, 40:-40]
    b = traj.joint_angles[:, 80:]
    assert np.nanmax(np.abs(a - b[:, :a.shape[1]])) <= 1e-9


def test_stance_feet_on_the_ground_swing_feet_above(run):
    for m in range(run.models):
        z = run.foot_position[m, ..., 2]
        stance = run.foot_stance[m]
        assert np.abs(z[stance]).max() < 1e-9
        # a swinging foot is off the ground, but at the very instant of a stance switch
        into = np.mod(run.phase[m] + np.pi / 2, np.pi)
        switch = np.minimum(into, np.pi - into) < 1e-9
        swing = ~stance & ~switch[..., None]
        assert z[swing].min() > 0.0
        assert (stance.sum(axis=-1) == 1).all()                  # one foot down per segment


def test_the_body_stays_a_chain(run):
    for m in range(run.models):
        gaps = np.linalg.norm(np.diff(run.body_position[m], axis=1), axis=-1)
        ratio = gaps / run.segment_spacing[m]
        assert 0.95 <= ratio.min() and ratio.max() <= 1.05


def test_the_feet_are_the_forward_kinematics_of_the_angles(run):
    for m in range(run.models):
        assert np.abs(feet_from_angles(run, m) - run.foot_position[m]).max() < 1e-9


def test_ik_feet_are_the_forward_kinematics_of_their_angles_too():
    traj = simulate([ModelSpec("ik", 0.33, 0.66), ModelSpec("ik2", 1.0, 0.0, lane_x=7.0)],
                    sample_times(2.0, 30), 30)
    for m in range(traj.models):
        assert np.abs(feet_from_angles(traj, m) - traj.foot_position[m]).max() < 1e-9


def feet_from_orientation(traj, m):
    """The foot tips by the one formula docs/trajectory.md gives every controller: right,
    forward and up are the columns of body_orientation's rotation."""
    n = traj.segments(m)
    d = {k: float(v[m]) for k, v in traj.dims.items()}
    w, x, y, z = np.moveaxis(traj.body_orientation[m, :, :n], -1, 0)
    right = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], -1)
    fwd = np.stack([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], -1)
    up = np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], -1)
    outward = np.stack([-right, right], axis=2)
    yaw, l1, l2 = np.moveaxis(traj.joint_angles[m, :, :n], -1, 0)
    along = np.cos(yaw)[..., None] * outward + np.sin(yaw)[..., None] * fwd[:, :, None]
    reach = (d["coxa_length"] + d["femur_length"] * np.cos(l1)
             + d["tibia_length"] * np.cos(l1 + l2))
    height = d["femur_length"] * np.sin(l1) + d["tibia_length"] * np.sin(l1 + l2)
    return (traj.body_position[m, :, :n, None] + d["hip_offset"] * outward
            + reach[..., None] * along + height[..., None] * up[:, :, None])


@pytest.mark.parametrize("legs", ["ik", "fk"])
@pytest.mark.parametrize("world", [World(), World(PathSpec(kind="arc", radius=25.0),
                                                  GroundSpec(kind="slope", angle_deg=6.0))])
def test_every_segment_has_its_orientation_and_the_feet_follow_it(legs, world):
    """IK and FK segments' body_orientation is their heading's level frame: unit
    quaternions, up +z, forward body_forward without its climb, no sign flip from sample to
    sample; the feet are the documented formula of it and the angles."""
    specs = [ModelSpec(f"m{i}", w, u, lane_x=8.0 * i, gait=GaitSettings(legs=legs),
                       world=world) for i, (w, u) in enumerate(MIXES[:3])]
    traj = simulate(specs, sample_times(2.0, 30), 30)
    q = traj.body_orientation
    assert q.shape == traj.body_position.shape[:3] + (4,)
    assert np.abs(np.linalg.norm(q, axis=-1) - 1).max() < 1e-12
    assert np.abs(q[..., 1:3]).max() == 0.0                           # a turn about z
    assert (np.sum(q[:, 1:] * q[:, :-1], axis=-1) > 0).all()
    level = traj.body_forward[..., :2] / np.linalg.norm(traj.body_forward[..., :2], axis=-1,
                                                        keepdims=True)
    psi = 2 * np.arctan2(q[..., 3], q[..., 0])
    assert np.abs(np.stack([-np.sin(psi), np.cos(psi)], -1) - level).max() < 1e-12
    for m in range(traj.models):
        assert np.abs(feet_from_orientation(traj, m) - traj.foot_position[m]).max() < 1e-9


def slips_by_hand(traj, m):
    """Each stance (a foot's run of stance samples): the largest distance from where it
    touched down, and the length of its path; recomputed from foot_position alone."""
    biggest, paths = 0.0, []
    stance, pos = traj.foot_stance[m], traj.foot_position[m]
    for i in range(traj.segments(m)):
        for side in (0, 1):
            f = 0
            while f < traj.samples:
                if not stance[f, i, side]:
                    f += 1
                    continue
                start = f
                while f < traj.samples and stance[f, i, side]:
                    f += 1
                track = pos[start:f, i, side]
                biggest = max(biggest, float(np.linalg.norm(track - track[0], axis=-1).max()))
                whole = start > 0 and f < traj.samples          # not cut short by the run
                paths.append((float(np.linalg.norm(np.diff(track, axis=0), axis=-1).sum()),
                              whole))
    return biggest, paths


def test_a_run_shorter_than_a_stance_has_no_mean_slide():
    spec = ModelSpec("A", 1.0, 0.0, gait=GaitSettings(legs="fk"), dims=Dimensions(segments=5))
    row = run_metrics(simulate([spec], sample_times(0.2, 10), 10)).models[0]
    assert row.total_slip_m > 0.1 and math.isnan(row.mean_stance_slip_m)


def test_slip_metrics_match_a_recomputation_from_the_feet(run):
    metrics = run_metrics(run).models
    for m, row in enumerate(metrics):
        biggest, paths = slips_by_hand(run, m)
        assert row.legs == "fk"
        assert row.max_stance_slip_m == pytest.approx(biggest, abs=1e-12)
        assert row.total_slip_m == pytest.approx(sum(p for p, _ in paths), rel=1e-12,
                                                    abs=1e-12)
        whole = [p for p, complete in paths if complete]
        assert len(whole) < len(paths)                  # the run cuts some stances short
        assert row.mean_stance_slip_m == pytest.approx(np.mean(whole), rel=1e-12, abs=1e-12)
    moving = [row for row in metrics if row.walk or row.undulation]
    assert all(row.total_slip_m > 1.0 for row in moving)        # FK feet do slip
    still = [row for row in metrics if not (row.walk or row.undulation)][0]
    assert still.total_slip_m < 1e-9 and still.distance_m == pytest.approx(0, abs=1e-12)


def test_ik_feet_never_slip_and_follow_the_footholds():
    traj = simulate([ModelSpec("a", 0.33, 0.66)], sample_times(4.0, 30), 30)
    row = run_metrics(traj).models[0]
    assert row.legs == "ik" and row.total_slip_m < 1e-6
    assert row.footfall_error_max_m < 1e-6                       # contact-point following


def test_fk_footfalls_miss_the_footholds_of_the_segment_in_front(run):
    for row in run_metrics(run).models:
        if row.walk or row.undulation:
            assert 1e-4 < row.footfall_error_mean_m < 1.0
            assert math.isnan(row.foothold_error_m)             # no foothold is shared


def test_leg_waves_travel_head_to_tail_by_default_and_can_be_reversed():
    forward = fk_run(duration=1.0)
    assert (np.diff(forward.phase[:, :, :], axis=2) < 0).all()       # followers later
    backward = fk_run(duration=1.0, leg_waves=-2.0)
    assert (np.diff(backward.phase, axis=2) > 0).all()
    waves = run_metrics(backward).models[0].leg_waves      # measured on the feet
    assert waves == pytest.approx(-2.0, rel=0.01)


@pytest.mark.parametrize("legs", ["fk", "physics"])
def test_a_direct_wave_runs_tail_to_head_with_the_retrograde_lag_negated(legs):
    """gait.wave_direction = "direct" (the millipede's): the measured leg wave runs tail to
    head, as many waves along the body as the retrograde gait's (its lag matched to IK; to
    1 %, and 5 % for the physics servos that take the FK angles)."""
    specs = [ModelSpec(w, 0.5, 0.5, gait=GaitSettings(legs=legs, wave_direction=w))
             for w in ("retrograde", "direct")]
    rows = run_metrics(simulate(specs, sample_times(2.0, 30), 30)).models
    assert [r.leg_wave_direction for r in rows] == ["head to tail", "tail to head"]
    # (physics: measured on the feet's contacts, whose touch-downs the forces decide)
    assert rows[1].leg_waves == pytest.approx(-rows[0].leg_waves,
                                              rel=0.01 if legs == "fk" else 0.05)


def test_one_segment_with_fk_legs_is_the_thesis_head():
    """A lone segment pivots exactly about its stance foot (eq. 3.6), like the IK head."""
    dims = Dimensions(segments=1)
    times = sample_times(5.0, 30)
    for w, u in ((1.0, 0.0), (0.33, 0.66)):
        ik = simulate([ModelSpec("h", w, u, dims=dims)], times, 30)
        fk = simulate([ModelSpec("h", w, u, dims=dims, gait=FK)], times, 30)
        assert np.abs(ik.body_position - fk.body_position).max() < 0.02
        stance = ik.foot_stance
        assert np.abs(ik.foot_position[stance] - fk.foot_position[stance]).max() < 0.03


def test_viscous_friction_covers_the_ik_distance_in_whole_cycles():
    times = sample_times(5.0, 30)                                # five whole cycles
    for w, u in ((1.0, 0.0), (0.5, 0.5), (0.0, 1.0)):
        ik = simulate([ModelSpec("a", w, u)], times, 30)
        fk = simulate([ModelSpec("a", w, u, gait=replace(FK, friction="viscous"))], times, 30)
        gone = lambda t: t.body_position[0, -1, 0, 1] - t.body_position[0, 0, 0, 1]  # noqa: E731
        assert gone(fk) == pytest.approx(gone(ik), abs=5e-3)


def test_dry_friction_loses_distance_to_slip():
    times = sample_times(5.0, 30)
    ik = simulate([ModelSpec("a", 1.0, 0.0)], times, 30)
    fk = simulate([ModelSpec("a", 1.0, 0.0, gait=FK)], times, 30)
    assert fk.body_position[0, -1, 0, 1] < 0.9 * ik.body_position[0, -1, 0, 1]


def test_the_dry_median_minimises_the_sum_of_distances():
    rng = np.random.default_rng(7)
    points = rng.normal(size=(200, 21, 2)) * [0.2, 1.0]
    points[::4, :, 0] *= 1e-3                                       # nearly collinear sets
    eps = 0.01
    got = dry_median(points, eps)

    def total(y):
        return np.sqrt(((points - y[:, None]) ** 2).sum(-1) + eps * eps).sum(-1)
    best = total(got)
    for dx, dy in ((1e-4, 0), (-1e-4, 0), (0, 1e-4), (0, -1e-4)):
        assert (total(got + [dx, dy]) >= best - 1e-12).all()


def test_a_hard_median_is_found_within_its_newton_steps():
    """Five wishes of a 5-segment model, two pairs nearly on top of each other: from a start
    beside one pair, Newton's full steps fail and need halving or a Weiszfeld step. Those
    retries are part of one step, so six steps still reach the minimum."""
    points = np.array([[[-1.5439283837304392, -0.6606539346753383],
                        [-0.5290013799376366, -0.36025152046392117],
                        [0.04526967045466743, 0.12268650194864639],
                        [0.03875397175933645, 0.1157633005367901],
                        [-0.5401857232644816, -0.3670660617767917]]])
    eps = 0.01

    def total(y):
        return np.sqrt(((points[0] - y) ** 2).sum(-1) + eps * eps).sum()
    for start in ([0.04, 0.12], [-0.49, -0.30], [0.0, 0.0]):
        got = dry_median(points, eps, iterations=6, start=np.array([start]))[0]
        best = total(got)
        for dx, dy in ((1e-5, 0), (-1e-5, 0), (0, 1e-5), (0, -1e-5)):
            assert total(got + [dx, dy]) >= best - 1e-12, start


def test_the_median_along_a_path_is_the_median_of_each_set():
    rng = np.random.default_rng(3)
    theta = np.linspace(0.0, 6.0, 157)
    base = rng.normal(size=(2, 21, 1, 2))                  # two sequences of slowly moving sets
    points = base + np.stack([np.sin(theta), np.cos(2 * theta)], -1)[None, None] * 0.3
    smoothing = np.array([0.01, 0.05])
    path = dry_median_path(points[..., 0], points[..., 1], smoothing)        # (2, 157, 2)
    for s in range(2):
        direct = dry_median(np.moveaxis(points[s], 0, 1), smoothing[s])
        assert np.abs(path[s] - direct).max() < 1e-9


def test_fk_contacts_are_numbered_by_segment_side_and_interval():
    """Every run of stance samples of one foot is one contact; contacts are numbered in the
    order of (segment, side, first sample), and a contact's foothold is its foot at that first
    sample. Checked by walking the samples, for head-to-tail and tail-to-head leg waves."""
    for waves in ("match_ik", -1.5):
        traj = fk_run(fps=23, duration=3.0, leg_waves=waves)
        for m in range(traj.models):
            stance, ids = traj.foot_stance[m], traj.foothold_id[m]
            assert (ids[~stance] == -1).all() and (ids[stance] >= 0).all()
            runs = []
            F, N, _ = stance.shape
            for i in range(N):
                for side in (0, 1):
                    for f in range(F):
                        if stance[f, i, side] and (f == 0 or not stance[f - 1, i, side]):
                            runs.append((i, side, f))
            assert len(runs) == len(np.unique(ids[stance]))
            for number, (i, side, f) in enumerate(sorted(runs)):
                end = f
                while end < F and stance[end, i, side]:
                    end += 1
                assert (ids[f:end, i, side] == number).all()
                assert np.array_equal(traj.footholds[m, number], traj.foot_position[m, f, i, side])


def test_an_ik_lane_beside_fk_lanes_is_unchanged():
    """Determinism on this machine: an IK lane's arrays are the same bits alone and beside
    FK lanes."""
    times = sample_times(2.0, 30)
    ik = ModelSpec("ik", 0.33, 0.66, lane_x=7.0)
    alone = simulate([ik], times, 30)
    mixed = simulate([ik, ModelSpec("fk", 0.33, 0.66, gait=FK)], times, 30)
    for name in ("body_position", "foot_position", "joint_angles", "foot_stance",
                 "ik_residual"):
        a, b = getattr(alone, name)[0], getattr(mixed, name)[0]
        assert np.array_equal(a, b, equal_nan=True), name


def test_fk_swing_needs_clearance():
    assert swing_problem(Dimensions(), 0.2) is None
    assert "clear the ground" in swing_problem(Dimensions(), 0.0)
    assert "cannot reach" in swing_problem(Dimensions(), 1.5)
