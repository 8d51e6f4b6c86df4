"""Run the kinematic model for a set of centipede models at given sample times."""

from __future__ import annotations

from dataclasses import asdict
from typing import Sequence

import numpy as np

from .follow import ArcTable, follower_phases, stationary_shift
from .gait import LEFT, RIGHT
from .lead import LeadPath, rotate
from .legs import IKLegs
from .model import ModelSpec
from .trajectory import DIMENSION_KEYS, Trajectory


def sample_times(duration: float, fps: float) -> np.ndarray:
    """Sample times of a run: frames 0 .. round(duration * fps) inclusive, t = frame / fps.

    The last sample is the end state at ``t = duration``; a video of the run shows the first
    ``round(duration * fps)`` of them, the half-open range [0, duration * fps).
    """
    frames = int(round(duration * fps))
    return np.arange(frames + 1, dtype=np.float64) / fps


def _kinematics(spec: ModelSpec, times: np.ndarray) -> dict:
    """Body poses, stance and foot targets of one model, (F, N, ...) arrays."""
    d, g = spec.dims, spec.gait
    law = spec.gait_law()
    lead = LeadPath(law, d.hip_offset, d.leg_reach, origin=(spec.lane_x, 0.0))
    table = ArcTable(lead)
    phases = follower_phases(table, law.theta(times), d.segments, d.segment_spacing)
    pose = lead.pose(phases)
    shift = stationary_shift(table, d.segments, d.segment_spacing)
    body_xy = pose.body + shift
    feet_xy = pose.feet + shift[:, None, :]

    stance = np.stack([pose.stance == LEFT, pose.stance == RIGHT], axis=-1)   # (F, N, 2)
    lift = g.swing_height * np.sin(np.pi * pose.progress) ** 2
    targets = np.concatenate([feet_xy, np.where(stance, 0.0, lift[..., None])[..., None]], axis=-1)

    first = int(pose.interval.min())
    holds = lead.foothold(np.arange(first, int(pose.interval.max()) + 1))
    ids = pose.interval - first
    if not table.moving:
        # nobody travels, so nobody inherits: each segment stands on footholds of its own
        ids = ids + len(holds) * np.arange(d.segments)
        holds = (holds[None] + shift[:, None, :]).reshape(-1, 2)
    body = np.concatenate([body_xy, np.full(body_xy.shape[:-1] + (1,), d.body_height)], axis=-1)
    forward = rotate(np.array([0.0, 1.0]), pose.heading)
    forward = np.concatenate([forward, np.zeros(forward.shape[:-1] + (1,))], axis=-1)
    return dict(body_position=body, body_forward=forward, phase=phases, heading=pose.heading,
                foot_stance=stance, foot_target=targets,
                foothold_id=np.where(stance, ids[..., None], -1),
                footholds=np.concatenate([holds, np.zeros((len(holds), 1))], axis=-1))


def _stack(runs: list[dict], keys, n_max: int, k_max: int) -> dict[str, np.ndarray]:
    """Stack per-model arrays into (M, ...) ones, padding segments (and footholds) to size."""
    stacked = {}
    for key in keys:
        axis = 0 if key == "footholds" else 1
        size = k_max if key == "footholds" else n_max
        parts = []
        for run in runs:
            a = run[key]
            if a.shape[axis] < size:
                pad = [(0, 0)] * a.ndim
                pad[axis] = (0, size - a.shape[axis])
                a = np.pad(a, pad, constant_values=_PAD.get(key, np.nan))
            parts.append(a)
        stacked[key] = np.stack(parts)
    return stacked


def _solve_legs(specs: Sequence[ModelSpec], kin: dict[str, np.ndarray]) -> dict:
    """Solve the legs of every model from the stacked kinematics, one batch per distinct leg
    build (models with the same dimensions and IK settings share a batch)."""
    m, f, n = kin["heading"].shape
    groups: dict = {}
    for i, spec in enumerate(specs):
        groups.setdefault((spec.dims, spec.ik), []).append(i)
    padded = any(spec.dims.segments < n for spec in specs)
    make = (lambda shape: np.full(shape, np.nan)) if padded else np.empty
    out = {"foot_position": make((m, f, n, 2, 3)), "joint_angles": make((m, f, n, 2, 3)),
           "ik_residual": make((m, f, n, 2))}
    for (dims, ik), members in groups.items():
        rows = slice(None) if len(members) == m else members
        seg = slice(0, dims.segments)
        state = IKLegs(dims, ik).solve(kin["body_position"][rows, :, seg, :2],
                                       kin["heading"][rows, :, seg],
                                       kin["foot_target"][rows, :, seg])
        out["foot_position"][rows, :, seg] = state.foot
        out["joint_angles"][rows, :, seg] = state.joint_angles
        out["ik_residual"][rows, :, seg] = state.residual
    return out


_PAD = {"foot_stance": False, "foothold_id": -1}


def simulate(models: Sequence[ModelSpec], times: np.ndarray, fps: float) -> Trajectory:
    """Simulate every model at ``times`` (seconds, starting at 0) and stack the results.

    Models with fewer segments than the largest are padded (NaN, False, -1); so is the foothold
    table, to the longest one.
    """
    if not models:
        raise ValueError("simulate needs at least one model")
    times = np.asarray(times, dtype=np.float64)
    runs = [_kinematics(spec, times) for spec in models]
    n_max = max(spec.dims.segments for spec in models)
    k_max = max(len(run["footholds"]) for run in runs)
    stacked = _stack(runs, runs[0].keys(), n_max, k_max)
    stacked.update(_solve_legs(models, stacked))
    del stacked["heading"], stacked["foot_target"]

    table = [asdict(spec.dims) for spec in models]
    dims = {k: np.array([row[k] for row in table]) for k in DIMENSION_KEYS}
    return Trajectory(
        time=times, fps=float(fps),
        labels=np.array([spec.label for spec in models]),
        walk=np.array([spec.walk for spec in models], dtype=np.float64),
        undulation=np.array([spec.undulation for spec in models], dtype=np.float64),
        cycle_speed=np.array([spec.gait.cycle_speed for spec in models], dtype=np.float64),
        lane_x=np.array([spec.lane_x for spec in models], dtype=np.float64),
        dims=dims, **stacked)
