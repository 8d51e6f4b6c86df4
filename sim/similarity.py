"""Dynamic similarity of physics models: the thesis' body's physics at any size.

A body ``s`` times the thesis' default one (its leg reach against 1 m), of density ``r``
times 1000 kg/m^3 under gravity ``q`` times 9.81 m/s^2, is dynamically similar to it when
every setting with a unit scales as that unit does: mass as r s^3, time as sqrt(s / q),
torque and stiffness as mass x gravity x length (r q s^4), damping as torque x time, inertia
as mass x length^2; dimensionless settings (friction, damping ratios, angles) stay. Walked at
the same Froude number v^2 / (g l) (its gait's frequency times sqrt(q / s)), such a model goes
the same body lengths per cycle: the same motion in units of its own length and time.

``physics.scaling = "similar"`` reads a job's gains, damping, stiffness, torque limits and step
as the thesis' body's and scales them, with the MuJoCo settings mukade leaves at MuJoCo's
defaults (the joints' armature, the contacts' softness and their rolling and torsional
friction, which are lengths and times too), to the model's body; ``"absolute"`` (the default)
takes them as given, in SI units, at any size. The thesis' body gets the same values either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .model import SCALINGS, Dimensions, ModelSpec, PhysicsSettings

__all__ = ["SCALINGS", "Scales", "effective", "scales"]
#: the reference body's length (its leg reach, the Froude number's length), density and
#: gravity: the thesis' default body
REFERENCE_LENGTH = Dimensions().leg_reach
REFERENCE_DENSITY = PhysicsSettings().density
REFERENCE_GRAVITY = PhysicsSettings().gravity
#: MuJoCo's settings that mukade keeps at its defaults for the thesis' body: the joints'
#: armature (kg m^2), the contacts' softness (solref's time constant, s; solimp's width, m)
#: and their torsional and rolling friction (m)
ARMATURE, CONTACT_TIME, CONTACT_WIDTH, TORSION, ROLLING = 0.01, 0.02, 0.001, 0.005, 0.0001


@dataclass(frozen=True)
class Scales:
    """The units of a model against the thesis' body's: ``length``, ``mass`` (of a segment
    and its legs) and ``gravity``, each a ratio; the others follow."""

    length: float = 1.0
    mass: float = 1.0
    gravity: float = 1.0

    @property
    def time(self) -> float:
        return math.sqrt(self.length / self.gravity)

    @property
    def torque(self) -> float:
        return self.mass * self.gravity * self.length

    @property
    def damping(self) -> float:
        return self.torque * self.time

    @property
    def inertia(self) -> float:
        return self.mass * self.length ** 2

    @property
    def unit(self) -> bool:
        """The thesis' body's own units (nothing to scale)."""
        return self == Scales()


def scales(spec: ModelSpec) -> Scales:
    """The model's units against the thesis' body's (all 1 with ``physics.scaling =
    "absolute"``)."""
    p = spec.physics
    if p.scaling == "absolute":
        return Scales()
    s = spec.dims.leg_reach / REFERENCE_LENGTH
    return Scales(length=s, mass=p.density / REFERENCE_DENSITY * s ** 3,
                  gravity=p.gravity / REFERENCE_GRAVITY)


def effective(spec: ModelSpec, settings: PhysicsSettings | None = None) -> PhysicsSettings:
    """The settings (default: the model's own) that MuJoCo runs, in SI units: as given, or
    scaled to the model's body (``scaling = "similar"``)."""
    p = spec.physics if settings is None else settings
    if p.scaling == "absolute":
        return p
    u = scales(replace(spec, physics=p))
    return replace(p, leg_gain=p.leg_gain * u.torque, leg_damping=p.leg_damping * u.damping,
                   leg_torque=p.leg_torque * u.torque, body_torque=p.body_torque * u.torque,
                   body_gain=p.body_gain * u.torque,
                   body_stiffness=p.body_stiffness * u.torque,
                   body_damping=p.body_damping * u.damping, timestep=p.timestep * u.time)
