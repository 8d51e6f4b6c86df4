"""Forward-kinematics legs: the thesis' future work (chapter 5).

No inverse kinematics anywhere. Every leg's three joint angles are prescribed functions of that
leg's own gait phase, and the feet are wherever forward kinematics puts them:

- L0 (yaw) is the stride of eq. 3.2-3.4 for the leg's own phase value ``P``:
  ``yaw = atan2(alpha P, 1 - |alpha P|)`` from the outward lateral axis, positive forward;
- L1, L2 (pitch) hold a stance posture, the one that puts the foot on the ground at the leg's
  reach (``leg_reach`` from the hip), and in swing move towards a lift posture (the foot at
  ``swing_height`` above the ground at the same reach) and back, by ``sin^2(pi s)`` of the swing
  progress ``s``. The two postures are constants of the model's build.

Segment ``i`` runs the gait ``lag`` radians behind segment ``i - 1`` (``theta_i = theta - i lag``,
a leg wave from head to tail for ``lag > 0``), and its heading is eq. 3.5 with its own phase:
the undulation is delayed from segment to segment. The body is a chain: the centres of
neighbouring segments are exactly ``segment_spacing`` apart, along the mean of their headings,
so the headings give the body its shape at every instant.

Where the body is comes from the legs. Each segment's stance foot asks for the body velocity of
eq. 3.6, the one that keeps that foot where it is while the segment turns and sweeps its leg
(the thesis' pivot about the foot that is down). The chain cannot follow them all; it moves
with the velocity that the feet's friction settles on, and every other stance foot slips:

- ``dry`` (Coulomb) friction: the velocity that needs the least total sliding, the geometric
  median of the feet's wishes (regularised below ``DRY_SMOOTHING`` leg reach per radian of
  phase, where a foot's friction fades to zero, so that the median is unique and smooth);
- ``viscous`` friction: the least-squares velocity, their mean. Over a whole cycle the chain
  then moves exactly by the legs' mean stroke, which is the IK controller's distance.

The position is the integral of that velocity over the phase (trapezoids, at most ``MAX_STEP``
apart), so nothing is assumed about slip: it is what the feet do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .follow import STATIONARY_LAG, ArcTable
from .friction import dry_median_path, torque_balance
from .gait import (
    LEFT,
    RIGHT,
    body_phase_value,
    duty_phases,
    interval_index,
    interval_start,
    stance_side,
    strides,
)
from .lead import LeadPath
from .model import MATCH_IK, FKSettings, ModelSpec
from .posture import leg_pitch, posture, reach_and_height
from .world import forward_vectors, lay_body

#: dry friction's regularisation: a slip slower than this (in leg reach per radian of phase)
#: is opposed less than fully (the default of ``FKSettings.smoothing``)
DRY_SMOOTHING = FKSettings().smoothing
#: longest step of the velocity's integration, radians of the head's phase (the default of
#: ``FKSettings.step``)
MAX_STEP = FKSettings().step
TWO_PI = 2.0 * math.pi


def yaw_angle(P: np.ndarray, alpha) -> np.ndarray:
    """L0 of a leg with phase value ``P`` (its own): the direction of eq. 3.2-3.3, as an angle
    from the outward lateral axis, positive forward (``alpha`` a number or an array that
    broadcasts)."""
    ap = alpha * np.asarray(P, dtype=np.float64)
    return np.arctan2(ap, 1.0 - np.abs(ap))


def segment_lag(spec: ModelSpec) -> float:
    """Phase lag between neighbouring segments, radians (positive: the leg wave travels from
    head to tail): ``gait.leg_waves`` waves along the body, or with ``MATCH_IK`` the lag of the
    IK controller on average: a follower runs as far behind as the head needs to travel one
    segment spacing along its path (and ``STATIONARY_LAG`` of a cycle for a model that does
    not travel); a ``direct`` wave (``gait.wave_direction``) has the same lag negated."""
    d = spec.dims
    way = -1.0 if spec.gait.wave_direction == "direct" else 1.0
    if spec.gait.leg_waves != MATCH_IK:
        return way * TWO_PI * float(spec.gait.leg_waves) / d.segments
    table = ArcTable(LeadPath(spec.gait_law(), d.hip_offset, d.leg_reach))
    if not table.moving:
        return way * TWO_PI * STATIONARY_LAG
    return way * TWO_PI * d.segment_spacing / table.cycle_length


def _chain(phi: np.ndarray, spacing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment centres relative to the head, x and y (..., N) each, for headings ``phi``
    (..., N): neighbours ``spacing`` apart along the mean of their headings."""
    psi = 0.5 * (phi[..., 1:] + phi[..., :-1])
    x = np.zeros(phi.shape)
    y = np.zeros(phi.shape)
    x[..., 1:] = spacing * np.cumsum(np.sin(psi), axis=-1)
    y[..., 1:] = -spacing * np.cumsum(np.cos(psi), axis=-1)
    return x, y


def _sin_cos(grid: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sin and cos of ``grid - offsets`` (arrays that broadcast, say phases along one axis and
    segment offsets along another) by the angle-difference formulas: sines and cosines of the
    two small arrays instead of the whole one."""
    sg, cg = np.sin(grid), np.cos(grid)
    so, co = np.sin(offsets), np.cos(offsets)
    return sg * co - cg * so, cg * co + sg * so


def _running_sum(values: np.ndarray, out: np.ndarray) -> None:
    """``out[..., i + 1, :] = sum of values[..., :i + 1, :]`` and ``out[..., 0, :] = 0``: a
    cumulative sum over the segments (axis -2), row by row (far faster than ``np.cumsum`` over
    a short axis, and the same sums in the same order)."""
    out[..., 0, :] = 0.0
    total = out[..., 0, :]
    for i in range(values.shape[-2]):
        total = np.add(total, values[..., i, :], out=out[..., i + 1, :])


def _foot_offset(P: np.ndarray, dP: np.ndarray, sign: np.ndarray, p: dict
                 ) -> tuple[np.ndarray, ...]:
    """The stance foot's offset from its hip in the segment frame (x right, y forward), ``lx``,
    ``ly``, and its derivative per radian of phase, ``mx``, ``my``: the right foot's formula,
    with that side's stride (the left legs' alpha, the right legs' times ``right_stride``)."""
    alpha = p["alpha"]
    if np.any(p["right_stride"] != 1.0):
        alpha = np.where(sign > 0, alpha * p["right_stride"], alpha)
    a = alpha * P
    rest = 1.0 - np.abs(a)
    inv = 1.0 / np.sqrt(rest * rest + a * a)
    lx = p["hip"] + p["reach"] * rest * inv
    ly = p["reach"] * a * inv
    if p.get("d_alpha") is None:
        k = p["reach"] * alpha * inv * inv * inv * dP
    else:                          # a steered stride changes: d(alpha P) = alpha dP + P d(alpha)
        d_alpha = np.where(sign > 0, p["d_alpha"][1], p["d_alpha"][0])
        k = p["reach"] * inv * inv * inv * (alpha * dP + P * d_alpha)
    return lx, ly, -a * k, rest * k


def _wishes(own: np.ndarray, P: np.ndarray, dP: np.ndarray, p: dict, where: bool = False,
            sign: np.ndarray | None = None, body: tuple | None = None
            ) -> tuple[np.ndarray, ...]:
    """x and y (M, N, G) each of the body velocity each segment's stance foot asks for, per
    radian of phase: the one that keeps the foot still (eq. 3.6 differentiated), for own phases
    ``own`` (M, N, G: segments before grid points), their sines ``P`` and cosines ``dP``;
    ``p`` holds each model's parameters as (M, 1, 1) columns. With ``where``, also the stance
    feet's x and y relative to the head's centre (for the torque balance).

    The foot is at ``centre + sign R(phi) (hip + l d(alpha P))`` (sign -1 for the left foot,
    ``alpha`` that side's stride), the centre at ``head + chain(phi)``; both move with the
    phase. The heading ``phi`` runs ``body_phase`` ahead of the legs (eq. 3.5).

    A gait whose duty factor is not a half (:func:`mukade.sim.gait.duty_phases`) asks for each
    foot's wish on its own: ``sign`` (+1 right, -1 left) says which foot, ``P`` and ``dP`` are
    then that foot's phase value (the left one's negated, as the right leg's formula takes it)
    and its rate, and ``body`` the heading's phase value and its rate."""
    if body is None:
        Pb = body_phase_value(own, P, p["body_phase"])
        dPb = dP if Pb is P else np.cos(own + p["body_phase"])
    else:
        Pb, dPb = body
    phi, d_phi = p["phi1"] * Pb, p["phi1"] * dPb
    # the chain: d/dtheta of -spacing * sum (-sin psi, cos psi), psi the mean of two headings
    psi = 0.5 * (phi[..., 1:, :] + phi[..., :-1, :])
    d_psi = 0.5 * (d_phi[..., 1:, :] + d_phi[..., :-1, :])
    cx = np.empty(phi.shape)
    cy = np.empty(phi.shape)
    _running_sum(np.cos(psi) * d_psi, cx)
    _running_sum(np.sin(psi) * d_psi, cy)
    # the stance foot's side: +1 right (odd stance intervals), -1 left (even ones)
    if sign is None:
        k = np.floor((own + 0.5 * np.pi) / np.pi)
        sign = 4.0 * (0.5 * k - np.floor(0.5 * k)) - 1.0
    lx, ly, mx, my = _foot_offset(P, dP, sign, p)
    c, s = np.cos(phi), np.sin(phi)
    # d/dtheta of R(phi) l: R(phi) dl + R(phi + pi/2) l dphi
    ox = c * mx - s * my - (s * lx + c * ly) * d_phi
    oy = s * mx + c * my + (c * lx - s * ly) * d_phi
    wishes = (-(p["spacing"] * cx + sign * ox), -(p["spacing"] * cy + sign * oy))
    if not where:
        return wishes
    # the stance feet's positions: the chain's centres (_chain) plus the signed offset
    _running_sum(np.sin(psi), cx)
    _running_sum(np.cos(psi), cy)
    return wishes + (p["spacing"] * cx + sign * (c * lx - s * ly),
                     -p["spacing"] * cy + sign * (s * lx + c * ly))


class Legs(NamedTuple):
    """The prescribed legs at some phases: every joint angle (..., 2, 3), whether the right
    foot is down, the L0 of the left and the right leg, and the (L1, L2) of the leg in
    stance and of the leg in swing."""

    angles: np.ndarray
    right: np.ndarray
    yaw_l: np.ndarray
    yaw_r: np.ndarray
    stance: tuple
    swing: tuple


def prescribed_legs(theta: np.ndarray, P: np.ndarray, alpha, right_stride, stance, lift) -> Legs:
    """The FK controller's legs at own phases ``theta`` (their sines ``P``): L0 the stride of
    eq. 3.2-3.4 (the right legs' ``alpha`` times ``right_stride``), L1 and L2 the ``stance``
    posture, or in swing the way to the ``lift`` posture and back, ``sin^2(pi progress)`` of
    it (numbers or arrays that broadcast: FK legs take them per model, physics per leg)."""
    k = interval_index(theta)
    right = stance_side(k) == RIGHT                                  # the right foot is down
    progress = np.clip((theta - interval_start(k)) / np.pi, 0.0, 1.0)
    yaw_r = yaw_angle(P, alpha * right_stride)                       # the right leg's L0
    yaw_l = yaw_r if np.all(right_stride == 1.0) else yaw_angle(P, alpha)
    up = np.sin(np.pi * progress) ** 2                               # of the swinging leg
    (s1, s2), (u1, u2) = stance, lift
    q1, q2 = s1 + up * (u1 - s1), s2 + up * (u2 - s2)                # its pitch angles
    angles = np.empty(np.shape(theta) + (2, 3))
    angles[..., LEFT, 0], angles[..., RIGHT, 0] = -yaw_l, yaw_r
    angles[..., LEFT, 1], angles[..., RIGHT, 1] = np.where(right, q1, s1), np.where(right, s1, q1)
    angles[..., LEFT, 2], angles[..., RIGHT, 2] = np.where(right, q2, s2), np.where(right, s2, q2)
    return Legs(angles, right, yaw_l, yaw_r, (s1, s2), (q1, q2))


def _grid(times: np.ndarray, speed: float, step: float = MAX_STEP
          ) -> tuple[np.ndarray, np.ndarray, int]:
    """The integration grid (head phases), where each sample time lies in it, and where t = 0
    does: every sample and t = 0 are grid points, at most ``step`` apart."""
    t = np.unique(np.concatenate([[0.0], times]))
    theta = speed * np.pi * t
    parts = np.maximum(1, np.ceil(np.diff(theta) / step - 1e-9).astype(np.int64))
    starts = np.concatenate([[0], np.cumsum(parts)])
    frac = np.arange(int(starts[-1])) - np.repeat(starts[:-1], parts)
    grid = np.concatenate([np.repeat(theta[:-1], parts)
                           + frac * np.repeat(np.diff(theta) / parts, parts), theta[-1:]])
    at = starts[np.searchsorted(t, times)]
    return grid, at, int(starts[np.searchsorted(t, 0.0)])


@dataclass
class FKModel:
    """One model with FK legs, sampled: arrays (F, N, ...) as in the trajectory."""

    body: np.ndarray            # (F, N, 3)
    forward: np.ndarray         # (F, N, 3)
    phase: np.ndarray           # (F, N) each segment's own phase angle
    stance: np.ndarray          # (F, N, 2) bool
    feet: np.ndarray            # (F, N, 2, 3) forward kinematics of ``angles``
    angles: np.ndarray          # (F, N, 2, 3) L0, L1, L2
    lag: float                  # radians between neighbouring segments


def _columns(specs: list[ModelSpec]) -> dict[str, np.ndarray]:
    """Each model's parameters as (M, 1, 1) columns, to broadcast over (M, F, N)."""
    def col(values):
        return np.asarray(values, dtype=np.float64)[:, None, None]
    laws = [spec.gait_law() for spec in specs]
    poses = [posture(spec.dims, spec.gait.swing_height) for spec in specs]
    return {"alpha": col([g.alpha for g in laws]), "phi1": col([g.phi1 for g in laws]),
            "body_phase": col([g.body_phase for g in laws]),
            "right_stride": col([s.gait.right_stride for s in specs]),
            "lag": col([segment_lag(spec) for spec in specs]),
            "spacing": col([s.dims.segment_spacing for s in specs]),
            "hip": col([s.dims.hip_offset for s in specs]),
            "reach": col([s.dims.leg_reach for s in specs]),
            "coxa": col([s.dims.coxa_length for s in specs]),
            "femur": col([s.dims.femur_length for s in specs]),
            "tibia": col([s.dims.tibia_length for s in specs]),
            "height": col([s.dims.body_height for s in specs]),
            "smoothing": col([s.fk.smoothing for s in specs]),
            "stance": np.asarray([pose.stance for pose in poses])[:, None, None, None, :],
            "lift": np.asarray([pose.lift for pose in poses])[:, None, None, None, :],
            "lane": np.asarray([[s.lane_x, 0.0] for s in specs])[:, None, :]}


def _cumulative(values: np.ndarray, grid: np.ndarray, zero: int) -> np.ndarray:
    """The trapezoid integral of ``values`` (M, G, ...) over the ``grid``, 0 at ``zero``."""
    shape = (1, -1) + (1,) * (values.ndim - 2)
    steps = 0.5 * (values[:, 1:] + values[:, :-1]) * np.diff(grid).reshape(shape)
    out = np.concatenate([np.zeros_like(values[:, :1]), np.cumsum(steps, axis=1)], axis=1)
    return out - out[:, zero:zero + 1]


def _duty_wishes(own: np.ndarray, one: dict, duty: float, where: bool
                 ) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """Each foot's wish (x, y and with ``where`` its position; (1, 2N, G) each, the right
    feet then the left) under a duty factor (:func:`mukade.sim.gait.duty_phases`), and
    (1, 2N, G) whether each is down (1) or in the air (0), for own phases ``own`` (1, N, G)."""
    bp = one["body_phase"]
    body = (np.sin(own + bp), np.cos(own + bp))
    phi_r, down_r, rate_r = duty_phases(own, duty)
    phi_l, down_l, rate_l = duty_phases(own + np.pi, duty)
    ones = np.ones(own.shape)
    right = _wishes(own, np.sin(phi_r), np.cos(phi_r) * rate_r, one, where, ones, body)
    # the left foot by the right one's formula: its phase value negated, its side -1
    left = _wishes(own, -np.sin(phi_l), -np.cos(phi_l) * rate_l, one, where, -ones, body)
    return (tuple(np.concatenate([a, b], axis=1) for a, b in zip(right, left)),
            np.concatenate([down_r, down_l], axis=1).astype(np.float64))


def duty_legs(theta: np.ndarray, alpha, right_stride, stance, lift, duty: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`prescribed_legs` under a duty factor: every joint angle (..., 2, 3) and whether
    each foot is down (..., 2), each leg on its own phase (the left half a cycle after the
    right, :func:`mukade.sim.gait.duty_phases`)."""
    theta = np.asarray(theta, dtype=np.float64)
    angles = np.empty(theta.shape + (2, 3))
    down = np.empty(theta.shape + (2,), bool)
    (s1, s2), (u1, u2) = stance, lift
    for side, psi, a in ((RIGHT, theta, alpha * right_stride), (LEFT, theta + np.pi, alpha)):
        phi, standing, _ = duty_phases(psi, duty)
        # the L0 of eq. 3.2-3.4 for the leg's own phase value (the left one's is its yaw too)
        angles[..., side, 0] = yaw_angle(np.sin(phi), a)
        rest = np.mod(phi - 0.5 * np.pi, 2.0 * np.pi)
        progress = np.clip((rest - np.pi) / np.pi, 0.0, 1.0)
        up = np.where(standing, 0.0, np.sin(np.pi * progress) ** 2)
        angles[..., side, 1] = s1 + up * (u1 - s1)
        angles[..., side, 2] = s2 + up * (u2 - s2)
        down[..., side] = standing
    return angles, down


def _body_motion(specs: list[ModelSpec], p: dict, along: np.ndarray, grid: np.ndarray,
                 zero: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The head's centre (M, G, 2) on the ``grid``, carried by the stance feet, and the body's
    yaw (M, G) that the feet turn it by (None where no model balances torques: the yaw is then
    eq. 3.5's alone). ``along`` (M, N, 1): each segment's phase offset behind the head."""
    M, n = along.shape[:2]
    torque = np.array([s.gait.balance == "force_torque" for s in specs])
    viscous = np.array([s.gait.friction == "viscous" for s in specs])
    # (M, N, G), one model at a time: one model's temporaries stay in the processor's cache
    wx, wy = np.empty((M, n, len(grid))), np.empty((M, n, len(grid)))
    velocity = np.empty((M, len(grid), 2))
    yaw_rate = np.zeros((M, len(grid)))
    duty = specs[0].gait.duty_factor
    if duty != 0.5:                  # each foot on its own, weighted by whether it is down
        wx, wy = np.empty((M, 2 * n, len(grid))), np.empty((M, 2 * n, len(grid)))
        down = np.empty((M, 2 * n, len(grid)))
    for m in range(M):
        one = {key: value[m:m + 1] for key, value in p.items()}
        own = grid - along[m:m + 1]
        if duty != 0.5:
            w, weights = _duty_wishes(own, one, duty, torque[m])
            down[m] = weights[0]
        else:
            w, weights = _wishes(own, *_sin_cos(grid, along[m:m + 1]), one, where=torque[m]), None
        if torque[m]:
            x = torque_balance(*(a[0] for a in w), p["smoothing"][m, 0, 0] * p["reach"][m, 0, 0],
                               bool(viscous[m]), weights=None if weights is None else weights[0])
            velocity[m], yaw_rate[m] = x[:, :2], x[:, 2]
        else:
            wx[m], wy[m] = w[0][0], w[1][0]
    force = ~torque
    if (force & viscous).any():
        rows = force & viscous
        if duty == 0.5:
            velocity[rows] = np.stack([wx[rows].mean(axis=1), wy[rows].mean(axis=1)], -1)
        else:
            total = down[rows].sum(axis=1)
            velocity[rows] = np.stack([(wx[rows] * down[rows]).sum(axis=1) / total,
                                       (wy[rows] * down[rows]).sum(axis=1) / total], -1)
    if (force & ~viscous).any():
        rows = force & ~viscous
        velocity[rows] = dry_median_path(wx[rows], wy[rows],
                                         (p["smoothing"] * p["reach"])[rows, 0, 0],
                                         weights=None if duty == 0.5 else down[rows])
    yaw = None
    if torque.any():
        # the feet solve in the body's own frame; the world sees that frame turned by the yaw
        yaw = _cumulative(yaw_rate, grid, zero)
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy = velocity[..., 0].copy(), velocity[..., 1]
        velocity[..., 0] = np.where(torque[:, None], c * vx - s * vy, vx)
        velocity[..., 1] = np.where(torque[:, None], s * vx + c * vy, vy)
    steps = 0.5 * (velocity[:, 1:] + velocity[:, :-1]) * np.diff(grid)[None, :, None]
    head = np.concatenate([np.zeros((M, 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    head += p["lane"] - head[:, zero:zero + 1]
    return head, yaw


def simulate_models(specs: list[ModelSpec], times: np.ndarray, steering=None
                    ) -> list[FKModel]:
    """The FK motion of models that share a segment count, a cycle speed, an integration
    step and a duty factor, at ``times`` (seconds), computed together. ``steering``: how the
    body moves when the legs steer it along a course (``mukade.sim.steer.steer_models``: the
    head, yaw and steering on the grid); None, where the feet carry it straight on."""
    n, speed, step = specs[0].dims.segments, specs[0].gait.cycle_speed, specs[0].fk.step
    if any(s.dims.segments != n or s.gait.cycle_speed != speed or s.fk.step != step
           or s.gait.duty_factor != specs[0].gait.duty_factor for s in specs):
        raise ValueError("simulate_models takes models of one segment count, cycle speed, "
                         "FK step and duty factor")
    p = _columns(specs)
    M = len(specs)
    offsets = np.arange(n) * p["lag"]                                # (M, 1, N)

    # the body's velocity, from the stance feet, on a fine grid of the head's phase
    grid, at, zero = _grid(np.asarray(times, dtype=np.float64), speed, step)
    alpha, right_stride = p["alpha"], p["right_stride"]
    if steering is None:
        head, yaw = _body_motion(specs, p, offsets.transpose(0, 2, 1), grid, zero)
    else:                          # steered along a course by the strides (mukade.sim.steer)
        head, yaw, delta = steering(specs, p, offsets.transpose(0, 2, 1), grid)
        left, right = strides(delta[:, at, None])
        alpha, right_stride = p["alpha"] * left, right / left

    # the samples: chain, legs (forward kinematics of the prescribed angles), feet; the left
    # leg is the right one mirrored (eq. 3.4): its phase value is -P, so its yaw is the right
    # one's negative and its direction the right one's opposite
    theta = grid[at][None, :, None] - offsets                        # (M, F, N)
    P, _ = _sin_cos(grid[at][None, :, None], offsets)
    phi = p["phi1"] * body_phase_value(theta, P, p["body_phase"])
    if yaw is not None:
        phi = phi + yaw[:, at, None]
    rx, ry = _chain(phi, p["spacing"])
    shape = theta.shape
    body = np.empty(shape + (3,))
    body[..., 0] = head[:, at, 0, None] + rx
    body[..., 1] = head[:, at, 1, None] + ry
    body[..., 2] = p["height"]
    c, s = np.cos(phi), np.sin(phi)
    forward = np.zeros(shape + (3,))
    forward[..., 0], forward[..., 1] = -s, c
    angles, stance, feet = _legs_and_feet(theta, P, alpha, right_stride, p, body, c, s,
                                          specs[0].gait.duty_factor)
    return [FKModel(body=body[m], forward=forward[m], phase=theta[m], stance=stance[m],
                    feet=feet[m], angles=angles[m], lag=float(p["lag"][m, 0, 0]))
            for m in range(M)]


def _legs_and_feet(theta, P, alpha, right_stride, p: dict, body: np.ndarray, c, s,
                   duty: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The prescribed legs at the samples (own phases ``theta``, their sines ``P``), and
    where they put the feet: joint angles (M, F, N, 2, 3), stance (M, F, N, 2) and feet
    (M, F, N, 2, 3), from the segments' centres ``body`` and their headings' cosines and
    sines ``c``, ``s``. The left leg is the right one mirrored (eq. 3.4): its phase value is
    -P, so its yaw is the right one's negative and its direction the right one's opposite."""
    stance_pose, lift_pose = ([p[name][..., 0, j] for j in (0, 1)] for name in ("stance", "lift"))
    bones = (p["coxa"], p["femur"], p["tibia"], p["height"])
    hip = (p["hip"] * c, p["hip"] * s)
    feet = np.empty(theta.shape + (2, 3))
    if duty != 0.5:
        angles, stance = duty_legs(theta, alpha, right_stride, stance_pose, lift_pose, duty)
        for side, sign in ((LEFT, -1.0), (RIGHT, 1.0)):
            leg_yaw = sign * angles[..., side, 0]
            horizontal, feet[..., side, 2] = reach_and_height(angles[..., side, 1],
                                                              angles[..., side, 2], *bones)
            cy, sy = np.cos(leg_yaw), np.sin(leg_yaw)
            direction = (cy * c - sy * s, cy * s + sy * c)
            for axis in (0, 1):
                feet[..., side, axis] = (body[..., axis] + sign * hip[axis]
                                         + horizontal * (sign * direction[axis]))
        return angles, stance, feet
    legs = prescribed_legs(theta, P, alpha, right_stride, stance_pose, lift_pose)
    right, yaw_l, yaw_r, angles = legs.right, legs.yaw_l, legs.yaw_r, legs.angles
    (s1, s2), (q1, q2) = legs.stance, legs.swing
    stance = np.empty(theta.shape + (2,), bool)
    stance[..., LEFT], stance[..., RIGHT] = ~right, right
    (h_stance, z_stance), (h_swing, z_swing) = (reach_and_height(s1, s2, *bones),
                                                reach_and_height(q1, q2, *bones))
    for side, sign, down, leg_yaw in ((LEFT, -1.0, ~right, yaw_l), (RIGHT, 1.0, right, yaw_r)):
        cy, sy = np.cos(leg_yaw), np.sin(leg_yaw)
        direction = (cy * c - sy * s, cy * s + sy * c)               # the right leg's L0
        horizontal = np.where(down, h_stance, h_swing)
        for axis in (0, 1):
            feet[..., side, axis] = (body[..., axis] + sign * hip[axis]
                                     + horizontal * (sign * direction[axis]))
        feet[..., side, 2] = np.where(down, z_stance, z_swing)
    return angles, stance, feet


def lay_on_terrain(m: FKModel, spec: ModelSpec, terrain) -> FKModel:
    """An FK model's motion on uneven ground: its horizontal motion is the flat ground's (the
    legs' yaw and horizontal reach as prescribed), each segment rides at its clearance over
    the ground under it, pitched with it (``world.lay_body``), and each leg's pitch joints
    (L1, L2) take the posture that puts its foot as high over the ground under it as on flat
    ground: on it in stance, the swing's lift above it in swing (a foot out of reach gets the
    nearest pose, and its foot is where that pose puts it)."""
    d = spec.dims
    level = (m.forward[..., 0], m.forward[..., 1])          # the FK body's axes are level
    z, pitch = lay_body(terrain, m.body[..., :2], level, d.segment_length, d.body_height)
    body = m.body.copy()
    body[..., 2] = z
    out_x, out_y = level[1][..., None], -level[0][..., None]       # the right axis (F, N, 1)
    sign = np.array([-1.0, 1.0])
    hip_x = body[..., 0, None] + sign * d.hip_offset * out_x
    hip_y = body[..., 1, None] + sign * d.hip_offset * out_y
    rx, ry = m.feet[..., 0] - hip_x, m.feet[..., 1] - hip_y
    horizontal = np.hypot(rx, ry)
    ground = terrain.height(m.feet[..., 0], m.feet[..., 1])
    l1, l2 = leg_pitch(horizontal - d.coxa_length, z[..., None] - (ground + m.feet[..., 2]),
                       d.femur_length, d.tibia_length)
    reach, foot_z = reach_and_height(l1, l2, d.coxa_length, d.femur_length, d.tibia_length,
                                     z[..., None])
    scale = reach / np.maximum(horizontal, 1e-12)
    feet = np.stack([hip_x + rx * scale, hip_y + ry * scale, foot_z], axis=-1)
    angles = m.angles.copy()
    angles[..., 1], angles[..., 2] = l1, l2
    return FKModel(body=body, forward=forward_vectors(None, pitch, level), phase=m.phase,
                   stance=m.stance, feet=feet, angles=angles, lag=m.lag)


def simulate_model(spec: ModelSpec, times: np.ndarray) -> FKModel:
    """The FK motion of one model at ``times`` (seconds)."""
    return simulate_models([spec], times)[0]


def footholds(model: FKModel) -> tuple[np.ndarray, np.ndarray]:
    """Each contact (a foot's stance from touch-down to lift-off) as a foothold: (F, N, 2)
    int64 ids (-1 in swing) and (K, 3) positions, where each contact's foot is at its first
    sample in stance. Contacts are numbered by segment, then side, then stance interval.

    A segment's phase only grows (cycle speeds are positive and sample times increase), so a
    contact is one run of samples in one stance interval, which also says the side."""
    k = interval_index(model.phase)                                  # (F, N)
    F, N = k.shape
    low = int(k.min())
    span = int(k.max()) - low + 1
    side = k & 1                                                     # odd intervals: RIGHT
    key = (np.arange(N) * 2 + side) * span + (k - low)
    present = np.zeros(2 * N * span, bool)
    present[key] = True
    contact = (np.cumsum(present) - 1)[key]                          # (F, N) its number
    ids = np.empty((F, N, 2), dtype=np.int64)
    ids[..., LEFT] = np.where(side == LEFT, contact, -1)
    ids[..., RIGHT] = np.where(side == RIGHT, contact, -1)
    start = np.ones((F, N), bool)                                    # a contact's first sample
    start[1:] = k[1:] != k[:-1]
    frame, segment = np.nonzero(start)
    positions = np.empty((int(present.sum()), 3))
    positions[contact[start]] = model.feet[frame, segment, side[start]]
    return ids, positions
