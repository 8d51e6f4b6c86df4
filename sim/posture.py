"""An FK leg's pitch joints (L1, L2): the two postures of a model's build (stance: the foot on
the ground at the leg's reach; lift: ``swing_height`` above it), the way between them in swing,
and the planar geometry of femur and tibia that both rest on (knee up)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import Dimensions


@dataclass(frozen=True)
class Posture:
    """The two pitch postures (L1, L2) of an FK leg, radians: ``stance`` puts the foot on the
    ground at the leg's reach, ``lift`` ``swing_height`` above it at the same reach."""

    stance: tuple[float, float]
    lift: tuple[float, float]


def _pitch(horizontal: float, down: float, femur: float, tibia: float) -> tuple[float, float]:
    """(L1, L2) that put the tibia's end ``horizontal`` out from the coxa's end and ``down``
    below the hip, knee up; ValueError if the bones cannot reach."""
    reach2 = horizontal * horizontal + down * down
    cos_knee = (reach2 - femur * femur - tibia * tibia) / (2.0 * femur * tibia)
    if not -1.0 <= cos_knee <= 1.0:
        raise ValueError(f"femur {femur:g} and tibia {tibia:g} cannot reach a point "
                         f"{math.sqrt(reach2):.3f} m away")
    l2 = -math.acos(cos_knee)
    l1 = math.atan2(-down, horizontal) - math.atan2(tibia * math.sin(l2),
                                                     femur + tibia * math.cos(l2))
    return l1, l2


def posture(dims: Dimensions, swing_height: float) -> Posture:
    """The stance and lift postures of a model's legs (from its dimensions, once)."""
    horizontal = dims.leg_reach - dims.coxa_length
    return Posture(
        stance=_pitch(horizontal, dims.body_height, dims.femur_length, dims.tibia_length),
        lift=_pitch(horizontal, dims.body_height - swing_height, dims.femur_length,
                    dims.tibia_length))


def pitch_angles(progress: np.ndarray, swing: np.ndarray, pose: Posture) -> np.ndarray:
    """(..., 2) L1, L2: the stance posture, or in swing (``swing`` True) the way to the lift
    posture and back, ``sin^2(pi progress)`` of it."""
    lift = np.where(swing, np.sin(np.pi * progress) ** 2, 0.0)
    stance, up = np.asarray(pose.stance), np.asarray(pose.lift)
    return stance + lift[..., None] * (up - stance)


def reach_and_height(l1, l2, coxa, femur, tibia, height) -> tuple[np.ndarray, np.ndarray]:
    """The foot's horizontal distance from the hip and its height above the ground, for pitch
    angles ``l1``, ``l2`` and the bones' lengths and hip height (numbers or arrays that
    broadcast)."""
    return (coxa + femur * np.cos(l1) + tibia * np.cos(l1 + l2),
            height + femur * np.sin(l1) + tibia * np.sin(l1 + l2))


def foot_height(angles: np.ndarray, dims: Dimensions) -> np.ndarray:
    """Height of the foot above the ground for pitch ``angles`` (..., 2)."""
    return reach_and_height(angles[..., 0], angles[..., 1], dims.coxa_length, dims.femur_length,
                            dims.tibia_length, dims.body_height)[1]


def swing_problem(dims: Dimensions, swing_height: float) -> str | None:
    """Why FK legs of these dimensions cannot stand and swing, or None if they can: the
    postures must exist and a swinging foot must stay above the ground."""
    try:
        pose = posture(dims, swing_height)
    except ValueError as exc:
        return str(exc)
    s = np.linspace(0.0, 1.0, 129)[1:-1]
    low = float(foot_height(pitch_angles(s, np.ones_like(s, bool), pose), dims).min())
    if low <= 0.0:
        return (f"a swinging foot of FK legs must clear the ground, but its lowest point is "
                f"{low:.3f} m (swing_height {swing_height:g})")
    return None


def leg_pitch(horizontal, down, femur: float, tibia: float) -> tuple[np.ndarray, np.ndarray]:
    """(L1, L2) arrays that put the tibia's end ``horizontal`` out from the coxa's end and
    ``down`` below the hip, knee up (:func:`_pitch` for arrays); a point out of reach gets
    the nearest pose (the leg straight, or folded)."""
    reach2 = horizontal * horizontal + down * down
    cos_knee = np.clip((reach2 - femur * femur - tibia * tibia) / (2.0 * femur * tibia), -1, 1)
    l2 = -np.arccos(cos_knee)
    l1 = np.arctan2(-down, horizontal) - np.arctan2(tibia * np.sin(l2), femur + tibia * np.cos(l2))
    return l1, l2
