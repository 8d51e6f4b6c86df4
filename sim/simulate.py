"""Simulate a set of centipede models at given sample times into one trajectory, lane by lane.

Each model has its own leg controller (``gait.legs``, registered in :mod:`.controllers`):
``ik``, the thesis' method (the head by eq. 3.1-3.6 in closed form, followers on its path, CCD
legs; :mod:`.kinematic`); ``fk``, joint angles prescribed by the phase and the body carried by
its feet (:mod:`.fk`); or ``physics``, the FK angles as servo targets on a MuJoCo body with mass
and contact (:mod:`.physics`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict

import numpy as np

from .controllers import CONTROLLERS
from .kinematic import blank_arrays, ik_arrays
from .model import ModelSpec
from .trajectory import DIMENSION_KEYS, Trajectory
from .world import World


def sample_times(duration: float, fps: float) -> np.ndarray:
    """Sample times of a run: frames 0 .. round(duration * fps) inclusive, t = frame / fps.

    The last sample is the end state at ``t = duration``; a video of the run shows the first
    ``round(duration * fps)`` of them, the half-open range [0, duration * fps).
    """
    frames = int(round(duration * fps))
    return np.arange(frames + 1, dtype=np.float64) / fps


def _merge(models: Sequence[ModelSpec], times: np.ndarray) -> dict[str, np.ndarray]:
    """The trajectory's arrays of a job whose models have more than IK legs: each controller
    fills its models' rows (:data:`mukade.sim.controllers.CONTROLLERS`), with the arrays only
    it has (NaN in the other rows)."""
    M, F = len(models), len(times)
    n = max(spec.dims.segments for spec in models)
    make = blank_arrays(any(spec.dims.segments < n for spec in models))
    out = {"body_position": make((M, F, n, 3)), "body_forward": make((M, F, n, 3)),
           "phase": make((M, F, n)), "foot_stance": np.zeros((M, F, n, 2), bool),
           "foothold_id": make((M, F, n, 2), -1, np.int64),
           "foot_position": make((M, F, n, 2, 3)), "joint_angles": make((M, F, n, 2, 3)),
           "ik_residual": np.full((M, F, n, 2), np.nan)}          # only IK rows have one
    size = {"M": M, "F": F, "N": n}
    holds: list[np.ndarray | None] = [None] * M
    for controller in CONTROLLERS.values():
        members = [i for i, spec in enumerate(models) if spec.gait.legs == controller.name]
        if not members:
            continue
        for name, axes in controller.arrays.items():
            out[name] = np.full(tuple(size.get(a, a) for a in axes), np.nan)
        controller.fill(out, holds, models, members, times)
    k = max(len(h) for h in holds)
    out["footholds"] = np.full((M, k, 3), np.nan)
    for i, h in enumerate(holds):
        out["footholds"][i, :len(h)] = h
    return out


def simulate(models: Sequence[ModelSpec], times: np.ndarray, fps: float) -> Trajectory:
    """Simulate every model at ``times`` (seconds, starting at 0, at least one; see
    :func:`sample_times`) and stack the results.

    Models with fewer segments than the largest are padded (NaN, False, -1); so is the foothold
    table, to the longest one.
    """
    if not models:
        raise ValueError("simulate needs at least one model")
    if np.ndim(times) != 1 or len(times) == 0:
        raise ValueError(f"times of shape {np.shape(times)}; expected a 1-D array of at least "
                         "one sample time (sample_times(duration, fps) gives them)")
    for spec in models:
        if spec.gait.legs not in CONTROLLERS:
            raise ValueError(f"model {spec.label!r}: legs {spec.gait.legs!r}; expected one of "
                             f"{', '.join(CONTROLLERS)}")
    world = models[0].world
    if any(spec.world != world for spec in models):
        raise ValueError("simulate takes models of one world (one course, one ground)")
    times = np.asarray(times, dtype=np.float64)
    if all(spec.gait.legs == "ik" for spec in models):       # the thesis' own: one batch
        stacked = ik_arrays(models, times)
    else:
        stacked = _merge(models, times)

    stacked["body_orientation"] = heading_orientation(
        stacked["body_forward"], stacked.get("body_orientation"),
        [CONTROLLERS[spec.gait.legs].rolls for spec in models])
    table = [asdict(spec.dims) for spec in models]
    dims = {k: np.array([row[k] for row in table]) for k in DIMENSION_KEYS}
    return Trajectory(
        time=times, fps=float(fps),
        labels=np.array([spec.label for spec in models]),
        walk=np.array([spec.walk for spec in models], dtype=np.float64),
        undulation=np.array([spec.undulation for spec in models], dtype=np.float64),
        cycle_speed=np.array([spec.gait.cycle_speed for spec in models], dtype=np.float64),
        lane_x=np.array([spec.lane_x for spec in models], dtype=np.float64),
        dims=dims, legs=np.array([spec.gait.legs for spec in models]),
        **_world_arrays(world), **stacked)


def heading_orientation(forward: np.ndarray, own: np.ndarray | None,
                        rolls: Sequence[bool]) -> np.ndarray:
    """(M, F, N, 4) every segment's orientation, a unit quaternion (w, x, y, z) of the frame
    its legs' joint angles are in: a model whose controller ``rolls`` its segments keeps its
    rows of ``own`` (physics: MuJoCo's); the others' is their heading, the level frame whose
    forward axis is ``forward`` (M, F, N, 3) with its climb (off the flat track) taken out,
    turned about +z by the yaw psi = atan2(-forward_x, forward_y), unwrapped
    along the run so that each segment's quaternion turns smoothly (no sign jumps)."""
    psi = np.unwrap(np.arctan2(-forward[..., 0], forward[..., 1]), axis=1)          # (M, F, N)
    half = 0.5 * psi
    q = np.zeros(forward.shape[:-1] + (4,))
    q[..., 0], q[..., 3] = np.cos(half), np.sin(half)
    q[np.isnan(psi)] = np.nan                                           # padding stays NaN
    for m, r in enumerate(rolls):
        if r:
            q[m] = own[m]
    return q


def _world_arrays(world: World) -> dict[str, np.ndarray]:
    """What a trajectory keeps of its world: nothing for the thesis' (a straight track on
    flat ground), else its description and a height map's heights."""
    if world.plain:
        return {}
    out = {"world": np.array(world.description())}
    if world.heights is not None:
        out["ground_grid"] = np.array(world.heights.grid)
    return out
