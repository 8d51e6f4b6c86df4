"""The thesis' method for a set of models at once (IK legs): the head by eq. 3.1-3.6 in closed
form (``lead``), followers on its path at arc-length spacing (``follow``), laid on the job's
course and ground (``world``), then every leg solved by CCD (``legs``). Models are stacked as
(M, F, N, ...) arrays, padded to the largest one's segments.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .follow import ArcTable, follower_phases, stationary_shift
from .gait import LEFT, RIGHT, SineGait
from .lead import LeadPath
from .legs import IKLegs
from .model import ModelSpec
from .world import forward_vectors, lay_body


def _column(values, dtype=np.float64) -> np.ndarray:
    """Per-model values as an (M, 1, 1) array, to broadcast over (M, F, N)."""
    return np.asarray(values, dtype=dtype)[:, None, None]


def _foothold_tables(models: Sequence[ModelSpec], leads: list, tables: list,
                     interval: np.ndarray, shift: np.ndarray) -> tuple[np.ndarray, list]:
    """Every model's foothold table (K, 3), and each sample's stance interval as an index
    into its model's table (M, F, N)."""
    ids = np.empty(interval.shape, dtype=np.int64)
    holds = []
    for m, (spec, lead_m, table) in enumerate(zip(models, leads, tables)):
        n = spec.dims.segments
        k = interval[m, :, :n]
        first = int(k.min())
        h = lead_m.foothold(np.arange(first, int(k.max()) + 1))
        ids[m, :, :n] = k - first
        if not table.moving:
            # nobody travels, so nobody inherits: each segment stands on footholds of its own
            ids[m, :, :n] += len(h) * np.arange(n)
            h = (h[None] + shift[m, :n, None, :]).reshape(-1, 2)
        holds.append(np.concatenate([h, np.zeros((len(h), 1))], axis=-1))
    return ids, holds


def _kinematics(models: Sequence[ModelSpec], times: np.ndarray) -> dict[str, np.ndarray]:
    """Body poses, stance and foot targets of every model, (M, F, N, ...) arrays (N: the
    largest model's segments; the others padded), and each model's foothold table."""
    M, F = len(models), len(times)
    n_max = max(spec.dims.segments for spec in models)
    laws = [spec.gait_law() for spec in models]
    leads = [LeadPath(law, s.dims.hip_offset, s.dims.leg_reach, origin=(s.lane_x, 0.0))
             for law, s in zip(laws, models)]
    phases = np.empty((M, F, n_max))
    shift = np.zeros((M, n_max, 2))
    tables = []
    for m, (spec, law, lead) in enumerate(zip(models, laws, leads)):
        d = spec.dims
        table = ArcTable(lead)
        tables.append(table)
        phases[m, :, :d.segments] = follower_phases(table, law.theta(times), d.segments,
                                                    d.segment_spacing)
        phases[m, :, d.segments:] = phases[m, :, d.segments - 1:d.segments]   # padding
        shift[m, :d.segments] = stationary_shift(table, d.segments, d.segment_spacing)

    # the head's closed form, every model at once: parameters broadcast as (M, 1, 1)
    gait = SineGait(cycle_speed=_column([g.cycle_speed for g in laws]),
                    alpha=_column([g.alpha for g in laws]), phi1=_column([g.phi1 for g in laws]),
                    body_phase=_column([g.body_phase for g in laws]))
    lead = LeadPath(gait, _column([s.dims.hip_offset for s in models]),
                    _column([s.dims.leg_reach for s in models]),
                    origin=np.array([[s.lane_x, 0.0] for s in models])[:, None, None, :])
    pose = lead.pose(phases)
    body_xy = pose.body + shift[:, None]
    feet_xy = pose.feet + shift[:, None, :, None, :]

    stance = np.stack([pose.stance == LEFT, pose.stance == RIGHT], axis=-1)   # (M, F, N, 2)
    lift = _column([s.gait.swing_height for s in models]) * np.sin(np.pi * pose.progress) ** 2
    targets = np.concatenate([feet_xy, np.where(stance, 0.0, lift[..., None])[..., None]], axis=-1)
    height = _column([s.dims.body_height for s in models])
    body = np.concatenate([body_xy, np.broadcast_to(height, body_xy.shape[:-1])[..., None]],
                          axis=-1)
    forward = np.zeros(body.shape)
    forward[..., 0], forward[..., 1] = -np.sin(pose.heading), np.cos(pose.heading)

    ids, holds = _foothold_tables(models, leads, tables, pose.interval, shift)
    foothold_id = np.where(stance, ids[..., None], -1)

    for m, spec in enumerate(models):                       # padded segments: no data
        n = spec.dims.segments
        if n < n_max:
            for a in (body, forward, targets, phases):
                a[m, :, n:] = np.nan
            stance[m, :, n:] = False
            foothold_id[m, :, n:] = -1
    k_max = max(len(h) for h in holds)
    footholds = np.full((M, k_max, 3), np.nan)
    for m, h in enumerate(holds):
        footholds[m, :len(h)] = h
    return dict(body_position=body, body_forward=forward, phase=phases, heading=pose.heading,
                foot_stance=stance, foot_target=targets, foothold_id=foothold_id,
                footholds=footholds)


def _lay_ik(models: Sequence[ModelSpec], kin: dict[str, np.ndarray]) -> None:
    """Lay the IK models' walk on the straight, flat track into their world, in place: body,
    headings, foot targets and footholds onto the course; then heights: each segment at its
    clearance over the ground under it, pitched with it, each foot target on the ground
    under it (a swinging one its lift above it)."""
    world = models[0].world
    lane = _column([s.lane_x for s in models])                       # (M, 1, 1)
    body, targets, holds = kin["body_position"], kin["foot_target"], kin["footholds"]
    if not world.path.straight:
        course = world.course()
        mean = lane + _column([_mean_across(s) for s in models])      # the head's mean line
        body[..., :2], psi = course.place(body[..., :2], lane, mean)
        kin["heading"] = kin["heading"] + psi
        targets[..., :2] = course.place(targets[..., :2], lane[..., None], mean[..., None])[0]
        holds[..., :2] = course.place(holds[..., :2], lane[:, 0], mean[:, 0])[0]
    pitch = None
    level = (-np.sin(kin["heading"]), np.cos(kin["heading"]))
    if not world.ground.flat:
        terrain = world.terrain()
        body[..., 2], pitch = lay_body(terrain, body[..., :2], level,
                                       _column([s.dims.segment_length for s in models]),
                                       _column([s.dims.body_height for s in models]))
        targets[..., 2] += terrain.height(targets[..., 0], targets[..., 1])
        holds[..., 2] = terrain.height(holds[..., 0], holds[..., 1])
    kin["body_forward"] = forward_vectors(kin["heading"], pitch, level)
    kin["body_forward"][np.isnan(body[..., 0])] = np.nan          # padded segments


def _mean_across(spec: ModelSpec) -> float:
    """How far to the right of its start the head's mean course runs on the straight track
    (its mean over a cycle: the thesis' gait starts on a left stance, so it sways about a
    line beside its start), metres."""
    d = spec.dims
    theta = LeadPath.theta0 + np.linspace(0.0, 2.0 * np.pi, 257)[:-1]
    return float(LeadPath(spec.gait_law(), d.hip_offset, d.leg_reach).body(theta)[:, 0].mean())


def blank_arrays(padded: bool):
    """``make(shape, fill=nan, dtype=float64)`` for arrays whose rows are all written whole:
    filled with the padding ``fill`` only where some model has fewer segments (``padded``),
    else left unset (filling them first would cost a pass over every array)."""
    if padded:
        return lambda shape, fill=np.nan, dtype=np.float64: np.full(shape, fill, dtype)
    return lambda shape, fill=None, dtype=np.float64: np.empty(shape, dtype)


def _solve_legs(specs: Sequence[ModelSpec], kin: dict[str, np.ndarray]) -> dict:
    """Solve the legs of every model from the stacked kinematics, one batch per distinct leg
    build (models with the same dimensions and IK settings share a batch)."""
    m, f, n = kin["heading"].shape
    groups: dict = {}
    for i, spec in enumerate(specs):
        groups.setdefault((spec.dims, spec.ik), []).append(i)
    make = blank_arrays(any(spec.dims.segments < n for spec in specs))
    out = {"foot_position": make((m, f, n, 2, 3)), "joint_angles": make((m, f, n, 2, 3)),
           "ik_residual": make((m, f, n, 2))}
    for (dims, ik), members in groups.items():
        rows = slice(None) if len(members) == m else members
        seg = slice(0, dims.segments)
        hip_z = None if specs[0].world.ground.flat else kin["body_position"][rows, :, seg, 2]
        state = IKLegs(dims, ik).solve(kin["body_position"][rows, :, seg, :2],
                                       kin["heading"][rows, :, seg],
                                       kin["foot_target"][rows, :, seg], hip_z)
        out["foot_position"][rows, :, seg] = state.foot
        out["joint_angles"][rows, :, seg] = state.joint_angles
        out["ik_residual"][rows, :, seg] = state.residual
    return out


def ik_arrays(models: Sequence[ModelSpec], times: np.ndarray) -> dict[str, np.ndarray]:
    """The trajectory's arrays of models with IK legs (stacked, padded to the largest)."""
    stacked = _kinematics(models, times)
    if not models[0].world.plain:
        _lay_ik(models, stacked)
    stacked.update(_solve_legs(models, stacked))
    del stacked["heading"], stacked["foot_target"]
    return stacked
