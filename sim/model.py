"""What the simulator needs to know about one centipede model: plain numbers, no job file.

``jobs/`` turns a validated job into these; the simulator never sees TOML.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .gait import SineGait
from .world import World


@dataclass(frozen=True)
class Dimensions:
    """Body and leg dimensions of one model, metres.

    segments : number of leg-bearing segments N (the head segment is segment 0).
    segment_spacing : arc length along the head's path between consecutive segment centres.
    segment_length, segment_width : size of a segment's body (used for meshes).
    hip_offset : lateral distance from a segment's centre to each leg root (hip).
    leg_reach : horizontal distance from hip to foot tip, the thesis' leg length l (eq. 3.3).
    body_height : height of segment centres and hips above the ground.
    coxa_length, femur_length, tibia_length : bones of L0, L1, L2 from the hip outwards.
    """

    segments: int = 21
    segment_spacing: float = 0.5
    segment_length: float = 0.46
    segment_width: float = 0.8
    hip_offset: float = 0.45
    leg_reach: float = 1.0
    body_height: float = 0.3
    coxa_length: float = 0.2
    femur_length: float = 0.5
    tibia_length: float = 0.55

    def reach_problem(self, swing_height: float) -> str | None:
        """Why the legs cannot reach the ground or their swing height, or None if they can."""
        horizontal = self.leg_reach - self.coxa_length
        if horizontal <= 0:
            return (f"leg_reach {self.leg_reach:g} must exceed coxa_length {self.coxa_length:g}")
        longest = self.femur_length + self.tibia_length
        shortest = abs(self.femur_length - self.tibia_length)
        need_ground = math.hypot(horizontal, self.body_height)
        if need_ground > longest:
            return (f"femur_length + tibia_length = {longest:g} cannot reach the ground "
                    f"{need_ground:.3f} m away (leg_reach {self.leg_reach:g}, "
                    f"coxa_length {self.coxa_length:g}, body_height {self.body_height:g})")
        need_lift = math.hypot(horizontal, self.body_height - swing_height)
        if need_lift < shortest:
            return (f"|femur_length - tibia_length| = {shortest:g} cannot fold to the swing "
                    f"height point {need_lift:.3f} m away")
        return None


#: inter-segment joints of physics legs: servo-driven to eq. 3.5, or a passive spring and damper
BODIES = ("driven", "passive")
#: MuJoCo's friction cones: the default pyramid, or the exact (elliptic) Coulomb cone
CONES = ("pyramidal", "elliptic")
#: the highest friction a pyramidal cone is run at: measured stable to 3 (the feet carry the
#: weight within 1.3 %); at 5 they carry half of it and the body drops on the ground, at 10
#: 3.5 % and it bounces (docs/method.md). The elliptic cone carries it at 10.
PYRAMID_FRICTION = 3.0
#: friction at the feet of FK legs: dry (Coulomb) or viscous (least squares)
FRICTIONS = ("dry", "viscous")
#: what the feet of FK legs balance: the body's translation only (its yaw prescribed by
#: eq. 3.5), or its translation and its yaw rate (the heading's drift comes from the feet)
BALANCES = ("force", "force_torque")
#: ``GaitSettings.leg_waves`` that takes the FK lag from the IK controller's head path
MATCH_IK = "match_ik"
#: which way the leg wave travels: head to tail (the centipede's, the thesis') or tail to head
#: (the millipede's)
WAVE_DIRECTIONS = ("retrograde", "direct")
#: the duty factors FK and physics legs take: from the thesis' half (a foot of each segment
#: down at a time) to a millipede's slow gait (every segment on both feet most of the time)
DUTY_FACTORS = (0.5, 0.85)


@dataclass(frozen=True)
class GaitSettings:
    """cycle_speed : C of eq. 3.1 (period 2 / C s).
    undulation_max : heading amplitude Phi1 at undulation weight 1, radians.
    swing_height : highest lift of a swinging foot, metres.
    legs : the leg controller, a name of ``mukade.sim.controllers.CONTROLLERS`` ('ik', 'fk',
    'physics').
    body_phase : radians by which the undulation (eq. 3.5) runs ahead of the legs' phase
    (eq. 3.2): the heading is ``Phi1 sin(theta + body_phase)``; 0 is the thesis' gait.
    leg_waves : FK only: leg waves along the body from head to tail (negative: tail to head),
    or ``MATCH_IK``: the IK controller's lag on average (see ``mukade.sim.fk``).
    friction : FK only: 'dry' or 'viscous' friction where a stance foot slips.
    balance : FK only: 'force' (the feet move the body, eq. 3.5 turns it) or 'force_torque'
    (the feet move and turn it).
    right_stride : FK only: the right legs' stride as a fraction of the left legs' (1: the
    thesis' symmetric gait; less turns the body to the right under 'force_torque').
    wave_direction : FK and physics only: 'retrograde' (the leg wave runs head to tail, as
    ``leg_waves`` says) or 'direct' (the same lag the other way: tail to head).
    duty_factor : FK and physics only: the fraction of its cycle each leg is down (0.5: the
    thesis' gait, one foot of a segment down at a time; more, a millipede's slower stroke and
    quicker return, ``mukade.sim.gait.duty_phases``).
    """

    cycle_speed: float = 2.0
    undulation_max: float = math.pi / 2
    swing_height: float = 0.2
    legs: str = "ik"
    body_phase: float = 0.0
    leg_waves: float | str = MATCH_IK
    friction: str = "dry"
    balance: str = "force"
    right_stride: float = 1.0
    wave_direction: str = "retrograde"
    duty_factor: float = 0.5


@dataclass(frozen=True)
class IKSettings:
    iterations: int = 64
    tolerance: float = 1e-6


@dataclass(frozen=True)
class FKSettings:
    """The FK body's integration: ``step``, the longest step of the head's phase (radians);
    ``smoothing``, dry friction's regularisation (leg reach per radian of phase, see
    ``mukade.sim.fk``)."""

    step: float = math.pi / 32
    smoothing: float = 0.01


#: the lowest friction coefficient of the physics legs' feet: the slipperiest pairs of real
#: surfaces (wet ice, PTFE) have 0.01 to 0.05
MIN_FRICTION = 0.01


@dataclass(frozen=True)
class PhysicsSettings:
    """friction : Coulomb friction coefficient mu of the feet on the ground.
    timestep : the longest physics step, seconds (the step is a whole fraction of a frame).
    density : of segments and bones, kg/m^3 (water: 1000).
    gravity : m/s^2.
    leg_gain, leg_damping : each leg joint's servo gain (N m/rad) and damping (N m s/rad).
    body : 'driven' or 'passive' inter-segment yaw joints.
    body_gain : the driven yaw joints' servo gain (N m/rad).
    body_stiffness, body_damping : a passive yaw joint's spring (N m/rad) and damper.
    cone : MuJoCo's friction cone, 'pyramidal' or 'elliptic'.
    """

    friction: float = 0.6
    timestep: float = 0.001
    density: float = 1000.0
    gravity: float = 9.81
    leg_gain: float = 5.0e4
    leg_damping: float = 500.0
    body: str = "driven"
    body_gain: float = 5.0e6
    body_stiffness: float = 2.0e4
    body_damping: float = 2.0e4
    cone: str = "pyramidal"


@dataclass(frozen=True)
class ModelSpec:
    """One model: its label, the thesis' two weights, and how it is built and driven.

    The weights map to the gait as alpha = walk and Phi1 = undulation * undulation_max
    (docs/method.md explains why). ``world`` is the job's course and ground, the same for
    every model of a run.
    """

    label: str
    walk: float
    undulation: float
    lane_x: float = 0.0
    gait: GaitSettings = GaitSettings()
    dims: Dimensions = Dimensions()
    ik: IKSettings = IKSettings()
    fk: FKSettings = FKSettings()
    physics: PhysicsSettings = PhysicsSettings()
    world: World = World()

    def gait_law(self) -> SineGait:
        return SineGait(cycle_speed=self.gait.cycle_speed, alpha=self.walk,
                        phi1=self.undulation * self.gait.undulation_max,
                        body_phase=self.gait.body_phase)
