"""What every frame of a run shows, independent of any renderer.

A :class:`Scene` is built once per run from a trajectory and :class:`SceneSettings` (plain
values, not a job file): the meshes with their colours (every model's body and legs, then the
ground and its lines), the light, one camera per sample, and the overlay's layout. Each
:meth:`Scene.frame` then poses the moving meshes for one sample with numpy. A renderer takes
the meshes and the light once, and a :class:`Frame` per picture.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from mukade.sim.trajectory import Trajectory
from mukade.sim.world import world_of

from . import style
from .camera import Camera, track_cameras
from .ground import (
    Track,
    course_markers,
    ground_mesh,
    lines_mesh,
    terrain_mesh,
    visible_box,
)
from .overlay import Item, Lane, Measure, OverlayLayout
from .pose import Poser, SceneMesh

#: free fractions of the image (left, top, right, bottom) kept around the models: room for
#: the overlay's bands and labels
MARGINS = (0.07, 0.12, 0.03, 0.08)


@dataclass(frozen=True)
class SceneSettings:
    """width, height : pixels; colours : each model's '#rrggbb' or None (palette);
    lane_spacing : metres between lanes; camera_mode : 'follow' or 'fixed'; tilt_deg, fov_deg :
    the camera's tilt back along the track and horizontal field of view; light : the light;
    ground : the ground's linear RGB; distance : the camera's distance in units of the
    nearest that frames every model."""

    width: int
    height: int
    colours: tuple[str | None, ...] = ()
    lane_spacing: float = 7.0
    camera_mode: str = "follow"
    tilt_deg: float = 20.0
    fov_deg: float = 40.0
    light: style.Light = style.DEFAULT_LIGHT
    ground: tuple[float, float, float] = style.GROUND
    distance: float = 1.0


@dataclass(frozen=True)
class Frame:
    """One sample of the run: its index and time, the world vertices (V, 3) float32 of every
    moving mesh by name, the camera, and each model's distance from its start, metres."""

    index: int
    time: float
    vertices: dict[str, np.ndarray]
    camera: Camera
    distances: np.ndarray


class Scene:
    """Everything about a run's pictures that does not depend on the renderer."""

    def __init__(self, traj: Trajectory, settings: SceneSettings):
        self.traj = traj
        self.settings = settings
        self.light = settings.light
        self.width, self.height = settings.width, settings.height
        self.poser = Poser(traj)
        overrides = tuple(settings.colours) + (None,) * traj.models
        self.colours = [style.model_colour(i, overrides[i]) for i in range(traj.models)]
        reach = float(np.max(traj.dims["hip_offset"] + traj.dims["leg_reach"])) + 0.6
        body = traj.body_position
        self.laid = world_of(traj)
        self.progress = np.stack([self.laid.course.progress(body[m, :, 0, :2],
                                                            float(traj.lane_x[m]))
                                  for m in range(traj.models)])                 # (M, F)
        self.cameras = track_cameras(body, reach, settings.camera_mode, settings.tilt_deg,
                                     settings.fov_deg, self.width, self.height,
                                     margins=MARGINS, fps=traj.fps,
                                     distance=settings.distance,
                                     straight=self.laid.world.path.straight,
                                     ground=None if self.laid.world.ground.flat else
                                     float(np.nanmin(body[..., 2]) - np.max(
                                         traj.dims["body_height"]) - 0.5))
        meshes = []
        for spec in self.poser.meshes:
            body_colour = self.colours[spec.model]
            colour = body_colour if spec.role == "body" else style.leg_colour(body_colour)
            meshes.append(replace(spec, colour=colour))
        ground, lines, anchors = self._ground(traj, settings, reach)
        for name, (vertices, faces), colour in (("ground", ground, settings.ground),
                                                ("lines", lines, style.LINES)):
            meshes.append(SceneMesh(name, -1, name, faces, len(vertices), colour, vertices))
        self.meshes: list[SceneMesh] = meshes
        lanes = [Lane(str(traj.labels[i]), float(traj.walk[i]), float(traj.undulation[i]),
                      self.colours[i], float(traj.lane_x[i])) for i in range(traj.models)]
        self.overlay = OverlayLayout(lanes, self.lines, anchors, self.width, self.height)

    def _ground(self, traj: Trajectory, settings: SceneSettings, reach: float):
        """The ground and marker meshes, and the markers' label anchors: the thesis' plane
        and lines across the lanes every 10 m on the straight, flat track (``track``); else
        the terrain draped over the region the run covers, with a marker across each lane's
        course every 10 m of its arc length."""
        body = traj.body_position
        far = float(np.nanmax(self.progress)) + 2 * reach
        if self.laid.world.plain:
            self.track = Track.covering(traj.lane_x, settings.lane_spacing,
                                        float(np.nanmax(body[..., 1])) + 2 * reach)
            self.lines = self.track.lines
            # the lines' left ends, as the overlay has always placed their labels
            return ground_mesh(self.track), lines_mesh(self.track), self.track.x_max
        self.track = None
        markers = course_markers(self.laid.course, self.laid.terrain, traj.lane_x,
                                 settings.lane_spacing, far)
        self.lines = markers.lines
        flat = body[..., :2].reshape(-1, 2)
        lo = np.minimum(np.nanmin(flat, axis=0), markers.anchors[:, :2].min(axis=0))
        hi = np.maximum(np.nanmax(flat, axis=0), markers.anchors[:, :2].max(axis=0))
        level = float(np.nanmin(body[..., 2]) - np.max(traj.dims["body_height"]))
        lo, hi = visible_box(self.cameras, level, lo, hi)
        return terrain_mesh(self.laid.terrain, lo, hi), markers.mesh, markers.anchors

    @property
    def samples(self) -> int:
        return len(self.traj.time)

    def frame(self, f: int) -> Frame:
        """Sample ``f`` posed (0 <= f < samples)."""
        return Frame(f, float(self.traj.time[f]), self.poser.pose(f), self.cameras[f],
                     self.progress[:, f] - self.progress[:, 0])

    def vertices(self, frame: Frame) -> list[tuple[SceneMesh, np.ndarray]]:
        """Every mesh with its vertices in ``frame`` (moving ones posed, static ones as built)."""
        return [(m, m.vertices if m.vertices is not None else frame.vertices[m.name])
                for m in self.meshes]

    def overlay_items(self, frame: Frame, measure: Measure) -> list[Item]:
        """The overlay of ``frame``: labels, distances, time, line distances."""
        return self.overlay.items(frame.camera, frame.time, frame.distances, measure)
