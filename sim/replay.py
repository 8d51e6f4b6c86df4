"""A physics run replayed from its recorded servo targets: the model of its MJCF (the run's
``physics/NN_label.xml``) started at its ``start`` keyframe, and its servos commanded at every
physics step from the trajectory's ``joint_target`` and ``body_target``, interpolated between
samples by cubic Hermite curves through their rates (the run's own PD lead is kept: a command
leads its target by damping / gain times the target's rate). The replay's segments are then
compared with the trajectory's.

The run itself commanded its servos from the gait at every step; the replay has only the
samples (the rates by five-point differences). A contact-rich run is sensitive to the least
difference (a start state rounded in its ninth digit strays by centimetres within seconds,
which is why the keyframe keeps every digit; with it and the run's own commands a replay is
the run, bit for bit), so a replay from the samples drifts slowly: the largest distance of a
segment's centre from its recorded place was 2.5 cm over 10 s of verification 2's mix C at
30 fps (43.2 m walked, 0.06 %), and 0.06 to 1.5 % of the distance walked over walking alone,
undulation alone, a passive body, an 8 degree slope and a 9-segment body (measured);
:data:`TOLERANCE` allows 2 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .trajectory import Trajectory

#: the largest deviation of a replay from its run, as a fraction of the distance walked
TOLERANCE = 0.02


@dataclass(frozen=True)
class Replay:
    """label : the model's; times : (F,) s; deviation : (F,) the largest distance of a
    segment's centre from the trajectory's at each sample, m; travelled : how far the head
    went in the run, m."""

    label: str
    times: np.ndarray
    deviation: np.ndarray
    travelled: float

    @property
    def within(self) -> bool:
        """Whether the replay kept within :data:`TOLERANCE` of the distance walked."""
        return float(self.deviation.max()) <= TOLERANCE * max(self.travelled, 1.0)


def _hermite(p0, p1, m0, m1, s: float, h: float):
    """Value and rate at ``s`` in [0, 1] of the cubic through p0, p1 with slopes m0, m1 (per
    unit of ``s``) over a step of ``h`` seconds."""
    s2, s3 = s * s, s * s * s
    value = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (3 * s2 - 2 * s3) * p1 + \
        (s3 - s2) * m1
    rate = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (6 * s - 6 * s2) * p1
            + (3 * s2 - 2 * s) * m1) / h
    return value, rate


def _slopes(values: np.ndarray) -> np.ndarray:
    """(F, K) each series' rate per sample: five-point central differences inside, second
    order at the ends (the rate leads the servos' commands, so its error counts)."""
    if len(values) < 3:
        return np.zeros_like(values)
    out = np.gradient(values, axis=0, edge_order=2)
    if len(values) >= 5:
        out[2:-2] = (values[:-4] - 8 * values[1:-3] + 8 * values[3:-1] - values[4:]) / 12.0
    return out


def replay(xml: str, traj: Trajectory, m: int) -> Replay:
    """Model ``m`` of a physics run replayed in the MuJoCo model ``xml`` (its MJCF file)."""
    import mujoco
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    n, frames = traj.segments(m), len(traj.time)
    frame = 1.0 / traj.fps
    steps = max(1, int(np.ceil(frame / model.opt.timestep - 1e-9)))
    model.opt.timestep = frame / steps
    targets = traj.joint_target[m, :, :n].reshape(frames, -1)
    if model.nu > targets.shape[1]:                           # a driven body's yaw servos
        targets = np.concatenate([targets, traj.body_target[m, :, 1:n]], axis=1)
    slopes = _slopes(targets)
    joints = model.actuator_trnid[:, 0]
    lead = model.dof_damping[model.jnt_dofadr[joints]] / model.actuator_gainprm[:, 0]
    bodies = [model.body(f"s{i:02d}").id for i in range(n)]
    deviation = np.zeros(frames)
    deviation[0] = np.linalg.norm(data.xpos[bodies] - traj.body_position[m, 0, :n], axis=1).max()
    for f in range(frames - 1):
        for k in range(steps):
            value, rate = _hermite(targets[f], targets[f + 1], slopes[f], slopes[f + 1],
                                   k / steps, frame)
            data.ctrl[:] = value + lead * rate
            mujoco.mj_step(model, data)
        mujoco.mj_kinematics(model, data)          # the positions of the state reached
        deviation[f + 1] = np.linalg.norm(data.xpos[bodies] - traj.body_position[m, f + 1, :n],
                                          axis=1).max()
    head = traj.body_position[m, :, 0, :2]
    return Replay(str(traj.labels[m]), traj.time.copy(), deviation,
                  float(np.linalg.norm(head[-1] - head[0])))
