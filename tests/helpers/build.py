"""Models, trajectories, scenes and frame pipelines built straight from the lower layers (sim,
scene, render), as the tests of those layers need them: no job file and nothing of
``mukade.jobs``. ``tests/jobs/runner/test_builds.py`` holds each one to what the job format
and the runner make of the bundled job it stands for, so a test here means that job."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from mukade.names import mesh_path
from mukade.render.image import ImageSpec
from mukade.render.pipeline import FramePipeline
from mukade.scene.export import frame_mesh_bytes, frame_parts, scene_animation
from mukade.scene.frames import Scene, SceneSettings
from mukade.scene.gltf import trajectory_tokens
from mukade.sim.course import PathSpec
from mukade.sim.model import Dimensions, GaitSettings, ModelSpec
from mukade.sim.simulate import sample_times, simulate
from mukade.sim.terrain import GroundSpec
from mukade.sim.trajectory import Trajectory
from mukade.sim.world import World

#: the thesis' verification runs (jobs/paper/verification*.toml): (label, walk, undulation)
MIXES = {
    "verification1": (("A", 1.0, 0.0), ("B", 0.33, 0.66), ("C", 0.66, 0.33), ("D", 0.0, 1.0)),
    "verification2": (("A", 0.5, 0.0), ("B", 0.5, 0.66), ("C", 0.5, 0.5), ("D", 0.5, 0.65)),
    "verification3": (("A", 1.0, 0.0), ("B", 0.111, 0.833), ("C", 0.0, 1.0)),
    # the tests' own (tests/data/jobs/tiny.toml): two models of 6 segments
    "tiny": (("A", 1.0, 0.0), ("D", 0.0, 1.0)),
}
#: jobs/paper/ik_vs_fk.toml: each of the verifications' nine mixes with IK legs, then FK legs
NINE = ((1.0, 0.0), (0.33, 0.66), (0.66, 0.33), (0.0, 1.0), (0.5, 0.0), (0.5, 0.66),
        (0.5, 0.5), (0.5, 0.65), (0.111, 0.833))
MIXES["ik_vs_fk"] = tuple((f"{i} {legs.upper()}", w, u, legs) for i, (w, u) in enumerate(NINE, 1)
                          for legs in ("ik", "fk"))
#: each run's length and frame rate, and its models' body
RUNS = {"verification1": (10.0, 30), "verification2": (10.0, 30), "verification3": (10.0, 30),
        "tiny": (1.0, 10), "ik_vs_fk": (10.0, 30)}
BODIES = {"tiny": Dimensions(segments=6)}
#: metres between lanes (the job format's default, ``lanes.spacing``)
LANE_SPACING = 7.0
#: the thesis' world: the straight track on flat ground; and one off it, up a 6 degree slope
#: round an arc of 25 m
TRACK = World()
SLOPE_ARC = World(PathSpec(kind="arc", radius=25.0), GroundSpec(kind="slope", angle_deg=6.0))


def models(name: str = "verification1", lane_spacing: float = LANE_SPACING,
           world: World = TRACK, dims: Dimensions | None = None, **gait) -> list[ModelSpec]:
    """The models of run ``name``, lane by lane (the first at the largest x, so that seen
    from above with the travel pointing down they read left to right), in ``world``, with
    ``gait``'s settings changed from the defaults."""
    mixes = MIXES[name]
    centre = (len(mixes) - 1) / 2.0
    settings = replace(GaitSettings(), **gait)
    dims = dims or BODIES.get(name, Dimensions())
    return [ModelSpec(label, walk, undulation, lane_x=(centre - i) * lane_spacing,
                      gait=replace(settings, legs=own[0]) if own else settings, dims=dims,
                      world=world)
            for i, (label, walk, undulation, *own) in enumerate(mixes)]


def trajectory(name: str = "verification1", duration: float | None = None,
               fps: int | None = None, world: World = TRACK, dims: Dimensions | None = None,
               **gait) -> Trajectory:
    """Run ``name`` simulated (for its own length and frame rate unless given)."""
    own_duration, own_fps = RUNS[name]
    duration, fps = duration or own_duration, fps or own_fps
    return simulate(models(name, world=world, dims=dims, **gait), sample_times(duration, fps),
                    fps)


def ground(**settings) -> World:
    """The straight track on a ground of ``settings`` (``kind``, ``angle_deg``, ...)."""
    return World(ground=GroundSpec(**settings))


def scene(traj: Trajectory, width: int, height: int, **settings) -> Scene:
    """The scene of a run's pictures at ``width`` x ``height`` (the defaults of the job
    format's ``[camera]``, ``[look]`` and ``[lanes]``, with ``settings`` changed)."""
    colours = (None,) * traj.models
    return Scene(traj, SceneSettings(width=width, height=height, colours=colours, **settings))


def pipeline(traj: Trajectory, variant: str, image: ImageSpec, *, threads: int | None = 1,
             first: int = 0, labels: bool = True, seed: int = 0, **settings) -> FramePipeline:
    """The frame pipeline of a run's pictures (:func:`scene`), as ``image`` says."""
    return FramePipeline(scene(traj, image.width, image.height, **settings), variant, image,
                         labels=labels, seed=seed, threads=threads, first=first)


def export(traj: Trajectory, folder: Path) -> Path:
    """What ``mukade simulate --export-animation --export-meshes glb`` writes of a run into
    ``folder``: its trajectory.npz, animation.glb and every frame's GLB (of the scene the
    runner exports, 64 x 36)."""
    exported = scene(traj, 64, 36)
    (folder / "meshes").mkdir(parents=True, exist_ok=True)
    (folder / "trajectory.npz").write_bytes(traj.to_bytes())
    (folder / "animation.glb").write_bytes(scene_animation(exported))
    tokens = trajectory_tokens(traj)
    for f in range(len(traj.time) - 1):
        (folder / mesh_path(f, "glb")).write_bytes(
            frame_mesh_bytes(frame_parts(exported, f, tokens), "glb"))
    return folder
