"""The leg controllers, registered. Each entry says what the layers above ask of a controller:
its name (``gait.legs``) and its words for tables, the job's settings tables it reads, the
rules its gait must keep, how a batch of its models is simulated into a trajectory's rows, the
arrays only it fills, and what its rows measure. Nothing above ``sim/`` branches on a
controller's name; it asks :data:`CONTROLLERS`. A new controller is a module of ``sim/`` and
an entry here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import fk, kinematic, physics, stability, steer
from .model import MATCH_LEGS, GaitSettings, ModelSpec

#: fill(out, holds, models, members, times): simulate ``models[i]`` for ``i`` in ``members``
#: and write their rows of the stacked arrays ``out`` and their foothold tables ``holds[i]``
Fill = Callable[[dict, list, Sequence[ModelSpec], list, np.ndarray], None]


@dataclass(frozen=True)
class Controller:
    """One leg controller.

    name : the value of ``gait.legs``; short, words : in a table's cell and in a sentence.
    sections : the job's settings tables it reads besides ``[gait]`` and ``[body]``.
    fill : simulates a batch of its models (:data:`Fill`).
    arrays : the trajectory's arrays only it fills, by name, with their axes (``M`` models,
    ``F`` samples, ``N`` segments, numbers for fixed sizes); other controllers' rows hold NaN.
    solves_ik : its feet are placed by inverse kinematics, so ``ik_residual`` is its.
    rolls : its segments roll and pitch out of their heading's level frame, and it fills
    ``body_orientation`` with their own orientations (the others' are their headings).
    has_mass : its body has mass and contact: forces, work and cost of transport are measured.
    prescribed : its joint angles are prescribed by each leg's own phase, so its legs must
    swing clear of the ground (the FK postures) and its segments lag by ``gait.leg_waves``.
    chain : its body is a kinematic chain carried by the feet's friction, so
    ``gait.friction`` and ``gait.balance`` apply to it.
    paired_with : the controller its rows are set beside in a table where a run has a mix with
    both (FK beside IK).
    dashed : drawn dashed in a plot that has other controllers too.
    tie_relative : a lead among its models counts as a win only above this fraction of the
        winner's distance: about 2.5 times the most its numerical settings alone move a
        winner's margin, measured on verifications 1 to 3 (docs/science.md, "Wins and ties").
    gait_problem : why a gait cannot run with it (a message that begins with the key), or None.
    course_problem : why it cannot follow a course with this gait, (key, words), or None.
    """

    name: str
    short: str
    words: str
    sections: tuple[str, ...]
    fill: Fill
    arrays: dict[str, tuple] = field(default_factory=dict)
    solves_ik: bool = False
    rolls: bool = False
    has_mass: bool = False
    prescribed: bool = False
    chain: bool = False
    paired_with: str | None = None
    dashed: bool = False
    tie_relative: float = 0.002
    gait_problem: Callable[[GaitSettings], str | None] = lambda gait: None
    course_problem: Callable[[GaitSettings], tuple[str, str] | None] = lambda gait: None


def _fill_ik(out: dict, holds: list, models: Sequence[ModelSpec], members: list,
             times: np.ndarray) -> None:
    """IK models as one batch (:func:`mukade.sim.kinematic.ik_arrays`)."""
    part = kinematic.ik_arrays([models[i] for i in members], times)
    width = part["body_position"].shape[2]
    for key, value in part.items():
        if key != "footholds":
            out[key][members, :, :width] = value
    for row, i in enumerate(members):
        holds[i] = part["footholds"][row]


def _fill_fk(out: dict, holds: list, models: Sequence[ModelSpec], members: list,
             times: np.ndarray) -> None:
    """FK models in batches of one segment count, cycle speed, step and duty factor (one
    grid, one chain), laid on the ground where it is not flat."""
    batches: dict = {}
    for i in members:
        spec = models[i]
        batches.setdefault((spec.dims.segments, spec.gait.cycle_speed, spec.fk.step,
                            spec.gait.duty_factor), []).append(i)
    ground = models[0].world.ground
    steering = None if models[0].world.path.straight else steer.steer_models
    for (segments, _, _, _), batch in batches.items():
        for i, motion in zip(batch, fk.simulate_models([models[i] for i in batch], times,
                                                       steering)):
            if not ground.flat:
                motion = fk.lay_on_terrain(motion, models[i], models[i].world.terrain())
            duty = models[i].gait.duty_factor
            _put_rows(out, holds, i, segments, motion, fk.footholds(motion) if duty == 0.5 else
                      physics.stance_footholds(motion.stance, motion.feet))


def _fill_physics(out: dict, holds: list, models: Sequence[ModelSpec], members: list,
                  times: np.ndarray) -> None:
    """Physics models one by one (each its own MuJoCo model), with what only they have; one
    that MuJoCo could not integrate stops the run, naming the setting most likely at fault
    (:mod:`.stability`)."""
    for i in members:
        spec = models[i]
        try:
            m = physics.simulate_physics(spec, times)
        except physics.Unstable as exc:
            frame = float(times[1] - times[0]) if len(times) > 1 else spec.physics.timestep
            fault = stability.most_at_fault(spec, frame)
            raise exc.blamed(fault.key, fault.words) from None
        w = spec.dims.segments
        _put_rows(out, holds, i, w, m, physics.stance_footholds(m.stance, m.feet))
        out["foot_force"][i, :, :w] = m.normal_force
        out["joint_target"][i, :, :w] = m.target
        out["body_target"][i, :, :w] = m.yaw_target
        out["body_orientation"][i, :, :w] = m.orientation
        out["com_position"][i] = m.com
        out["mass"][i], out["gravity"][i] = m.mass, spec.physics.gravity
        for name, value in m.ledger.as_arrays().items():
            out[name][i] = value
        for name in physics.EFFORT_ARRAYS:
            out[name][i] = getattr(m.effort, name)


def _put_rows(out: dict, holds: list, i: int, w: int, m, footholds) -> None:
    """Write one model's arrays (an FK or a physics model: body, forward, phase, stance,
    feet, angles) and its ``footholds`` (ids, positions) into row ``i`` of the stacked
    trajectory."""
    out["body_position"][i, :, :w] = m.body
    out["body_forward"][i, :, :w] = m.forward
    out["phase"][i, :, :w] = m.phase
    out["foot_stance"][i, :, :w] = m.stance
    out["foot_position"][i, :, :w] = m.feet
    out["joint_angles"][i, :, :w] = m.angles
    out["foothold_id"][i, :, :w], holds[i] = footholds


def _own_body_wave(gait: GaitSettings, words: str) -> str | None:
    """A controller whose body wave is its legs' cannot take ``gait.body_waves``."""
    if gait.body_waves == MATCH_LEGS:
        return None
    return (f"body_waves {gait.body_waves:g} with {words}; expected \"{MATCH_LEGS}\", or "
            'legs = "physics"')


def _fk_gait(gait: GaitSettings) -> str | None:
    """FK legs: the feet carry the body on one phase lag, the legs' and the body's."""
    return _own_body_wave(gait, "FK legs, whose feet carry the body on one phase lag for "
                                "the legs and the body")


def _ik_gait(gait: GaitSettings) -> str | None:
    """IK legs: the head pivots on one stance foot at a time (eq. 3.6) and the followers step
    in its footholds, so the strides are equal, the wave runs head to tail, and each foot is
    down half the cycle; and the followers take the head's heading where they reach its
    path, so the body wave is the path's."""
    own = _own_body_wave(gait, "IK legs, whose followers take the head's heading where they "
                               "reach its path (the body wave is the path's)")
    if own is not None:
        return own
    if gait.right_stride != 1.0:
        return (f"right_stride {gait.right_stride:g} with IK legs, whose feet stand on the "
                "head's footholds; expected 1, or legs = \"fk\"")
    if gait.wave_direction == "direct":
        return ("wave_direction \"direct\" with IK legs, whose followers step on the head's "
                "footholds, so that their wave runs head to tail; expected \"retrograde\", or "
                "legs = \"fk\" or \"physics\"")
    if gait.duty_factor != 0.5:
        return (f"duty_factor {gait.duty_factor:g} with IK legs, whose head pivots on one "
                "stance foot at a time (eq. 3.6), so that each foot is down half the cycle; "
                'expected 0.5, or legs = "fk" or "physics"')
    return None


def _steered_stride(gait: GaitSettings) -> tuple[str, str] | None:
    """A controller that steers by its strides sets each side's stride itself."""
    if gait.right_stride != 1.0:
        return ("gait.right_stride", f"{gait.right_stride:g} on a course, where the steering "
                "sets each side's stride; expected 1")
    return None


def _fk_course(gait: GaitSettings) -> tuple[str, str] | None:
    """FK legs turn by their strides, which needs the feet to settle the body's yaw."""
    if gait.balance != "force_torque":
        return ("gait.balance", f'FK legs with balance "{gait.balance}" on a course: their '
                'feet do not turn the body, so they cannot steer; expected balance = '
                '"force_torque"')
    return _steered_stride(gait)


#: every leg controller, by name, in the order the job format lists them
CONTROLLERS: dict[str, Controller] = {c.name: c for c in (
    # IK: the head's path is closed-form, no numerical setting moves a margin; FK: the
    # frame rate, the integration step and the friction smoothing move one by at most
    # 0.081 % of the winner's distance; physics: the time step (0.5 to 2 ms) and the frame
    # rate by up to 1.63 % (verification 2, the 2 ms step; the friction cone, a model of
    # friction rather than a numerical setting, by up to 10 %: docs/physics.md)
    Controller("ik", "IK", "IK legs", ("ik",), _fill_ik, solves_ik=True,
               tie_relative=0.002, gait_problem=_ik_gait),
    Controller("fk", "FK", "FK legs", ("fk",), _fill_fk, prescribed=True, chain=True,
               paired_with="ik", dashed=True, tie_relative=0.002, gait_problem=_fk_gait,
               course_problem=_fk_course),
    Controller("physics", "physics", "physics legs", ("physics",), _fill_physics,
               arrays={"foot_force": ("M", "F", "N", 2), "joint_target": ("M", "F", "N", 2, 3),
                       "body_target": ("M", "F", "N"), "body_orientation": ("M", "F", "N", 4),
                       "com_position": ("M", "F", 3), "mass": ("M",), "gravity": ("M",),
                       **{name: ("M",) for name in (*physics.LEDGER_ARRAYS,
                                                    *physics.EFFORT_ARRAYS)}},
               rolls=True, has_mass=True, prescribed=True, tie_relative=0.04,
               course_problem=_steered_stride),
)}


def names(where: Callable[[Controller], bool] = lambda c: True) -> tuple[str, ...]:
    """The names of the controllers ``where`` holds for (default: all)."""
    return tuple(c.name for c in CONTROLLERS.values() if where(c))


def reads(name: str, section: str) -> bool:
    """Whether controller ``name`` reads the job's settings table ``section``."""
    return section in CONTROLLERS[name].sections
