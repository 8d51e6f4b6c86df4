"""The camera: a pinhole model in numpy that matches Mitsuba's ``perspective`` sensor exactly,
and the framing of a run (fixed over the whole stretch, or following the pack).

Mitsuba's ``look_at(origin, target, up)`` gives the camera axes ``left = up x dir`` and
``up' = dir x left``; a point at camera coordinates (lx, ly, lz) lands on pixel
``(W/2 - f lx/lz, H/2 - f ly/lz)`` with ``f = (W/2) / tan(fov_x / 2)``. Pixel x runs right and
y down, from the image's top-left corner.

The view is the thesis' figures': from above, the travel direction (+y) pointing down the
picture, so the lanes (along x) read left to right with the first model (largest x) on the
left. The camera stands ahead of the models and tilts back towards them by ``tilt_deg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

UP_IN_IMAGE = np.array([0.0, -1.0, 0.0])       # world -y is "up" in the picture


@dataclass(frozen=True)
class Camera:
    """origin, target : (3,) metres; fov_x_deg : horizontal field of view; width, height : px."""

    origin: tuple[float, float, float]
    target: tuple[float, float, float]
    fov_x_deg: float
    width: int
    height: int

    @property
    def axes(self) -> np.ndarray:
        """(3, 3) rows: left, up', dir (Mitsuba's camera frame in world coordinates)."""
        return view_axes(np.asarray(self.target) - np.asarray(self.origin))

    @property
    def focal(self) -> float:
        return 0.5 * self.width / math.tan(math.radians(self.fov_x_deg) / 2)

    def to_world(self) -> np.ndarray:
        """(4, 4) camera-to-world matrix, as Mitsuba's look_at builds it."""
        m = np.eye(4)
        m[:3, :3] = self.axes.T
        m[:3, 3] = self.origin
        return m

    def world_to_camera(self) -> np.ndarray:
        """(4, 4) the inverse of :meth:`to_world` (camera space: x to the image's left, y up,
        z along the view)."""
        return np.linalg.inv(self.to_world())

    def world_to_screen(self) -> np.ndarray:
        """(4, 4) world -> homogeneous screen coordinates: after dividing by w, x runs from -1
        at the image's left edge to +1 at its right, y upwards on the same scale (the image
        spans y in [-H/W, H/W]), as :meth:`project` puts pixels."""
        s = 1.0 / math.tan(math.radians(self.fov_x_deg) / 2)
        screen = np.array([[-s, 0.0, 0.0, 0.0], [0.0, s, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                           [0.0, 0.0, 1.0, 0.0]])
        return screen @ self.world_to_camera()

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """points : (..., 3) -> pixel coordinates (..., 2) and depth along the view (...)."""
        local = (np.asarray(points, dtype=np.float64) - np.asarray(self.origin)) @ self.axes.T
        depth = local[..., 2]
        safe = np.where(np.abs(depth) > 1e-12, depth, 1e-12)
        px = 0.5 * self.width - self.focal * local[..., 0] / safe
        py = 0.5 * self.height - self.focal * local[..., 1] / safe
        return np.stack([px, py], axis=-1), depth

    def scaled(self, width: int, height: int) -> Camera:
        """The same view at another resolution of the same aspect."""
        return Camera(self.origin, self.target, self.fov_x_deg, width, height)


def view_axes(direction: np.ndarray) -> np.ndarray:
    """(3, 3) rows: left, up', dir of a camera looking along ``direction`` (any length), as
    Mitsuba's ``look_at`` builds them with the picture's up :data:`UP_IN_IMAGE`."""
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    left = np.cross(UP_IN_IMAGE, d)
    left /= np.linalg.norm(left)
    return np.stack([left, np.cross(d, left), d])


def view_direction(tilt_deg: float) -> np.ndarray:
    """Looking down, tilted back towards -y (the camera is ahead of the models)."""
    t = math.radians(tilt_deg)
    return np.array([0.0, -math.sin(t), -math.cos(t)])


def fit_distance(points: np.ndarray, target: np.ndarray, direction: np.ndarray,
                 fov_x_deg: float, width: int, height: int,
                 margins: tuple[float, float, float, float]) -> np.ndarray:
    """Smallest camera distance from each target (along ``-direction``) at which all of its
    points project inside the image, kept ``margins`` (left, top, right, bottom; fractions of
    the image size) away from the borders.

    points : (K, P, 3) P points for each of K views; target : (K, 3). Returns (K,).
    """
    points = np.asarray(points, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    probe = Camera((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), fov_x_deg, width, height)
    rel = (points - target[:, None, :]) @ view_axes(direction).T    # camera coords from target
    ml, mt, mr, mb = margins

    def fits(dist):
        lx, ly, lz = rel[..., 0], rel[..., 1], rel[..., 2] + dist[:, None]
        ok = lz > 1e-9
        z = np.where(ok, lz, 1.0)
        px = 0.5 * width - probe.focal * lx / z
        py = 0.5 * height - probe.focal * ly / z
        ok &= (px >= ml * width) & (px <= (1 - mr) * width)
        ok &= (py >= mt * height) & (py <= (1 - mb) * height)
        return ok.all(axis=1)

    lo = np.full(len(target), 1e-3)
    hi = np.ones(len(target))
    for _ in range(60):
        bad = ~fits(hi)
        if not bad.any():
            break
        hi[bad] *= 2.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        good = fits(mid)
        hi = np.where(good, mid, hi)
        lo = np.where(good, lo, mid)
    return hi


def _box_corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average with edge padding."""
    if window <= 1:
        return values
    pad = window // 2
    padded = np.pad(values, (pad, pad), mode="edge")
    kernel = np.ones(window) / window
    return np.convolve(padded, kernel, mode="valid")[: len(values)]


def track_cameras(body: np.ndarray, reach: float, mode: str, tilt_deg: float, fov_x_deg: float,
                  width: int, height: int, margins=(0.05, 0.05, 0.05, 0.05),
                  fps: float = 30.0, straight: bool = True,
                  ground: float | None = None, distance: float = 1.0) -> list[Camera]:
    """One camera per sample, framing every model.

    body : (M, F, N, 3) segment centres (NaN for padding); reach : how far legs and antennae
    stick out of the body, metres; margins : (left, top, right, bottom) free fractions of the
    image (room for labels).
    mode 'fixed': one view of the whole stretch of track the run covers.
    mode 'follow': the view moves along the track with the pack (the middle of all segments,
    smoothed over one second); its distance is fixed for the run, the smallest that keeps every
    model in view at every sample. Off the ``straight`` track it follows the pack across too.
    ``ground``: the lowest ground under the run (None: the flat ground, z = 0).
    ``distance``: the camera's distance in units of the nearest that frames every model.
    """
    flat = body.reshape(body.shape[0], body.shape[1], -1, 3)
    lo_f = np.nanmin(flat, axis=(0, 2)) - reach                  # (F, 3) per-sample box
    hi_f = np.nanmax(flat, axis=(0, 2)) + reach
    lo_f[:, 2] = 0.0 if ground is None else ground
    hi_f[:, 2] = max(float(np.nanmax(flat[..., 2])), 0.0) + 0.2
    direction = view_direction(tilt_deg)
    samples = body.shape[1]
    if mode == "fixed":
        lo, hi = lo_f.min(axis=0), hi_f.max(axis=0)
        target = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.0])
        dist = fit_distance(_box_corners(lo, hi)[None], target[None], direction, fov_x_deg,
                            width, height, margins)[0]
        dist = dist * distance if distance != 1.0 else dist
        cam = Camera(tuple(target - dist * direction), tuple(target), fov_x_deg, width, height)
        return [cam] * samples
    centre_y = _smooth(0.5 * (lo_f[:, 1] + hi_f[:, 1]), max(1, int(round(fps))))
    if straight:
        centre_x = np.full(samples, 0.5 * (lo_f[:, 0].min() + hi_f[:, 0].max()))
    else:
        centre_x = _smooth(0.5 * (lo_f[:, 0] + hi_f[:, 0]), max(1, int(round(fps))))
    targets = np.stack([centre_x, centre_y, np.zeros(samples)], axis=-1)
    corners = np.stack([_box_corners(lo_f[f], hi_f[f]) for f in range(samples)])
    dist = float(fit_distance(corners, targets, direction, fov_x_deg, width, height,
                              margins).max())
    dist = dist * distance if distance != 1.0 else dist
    return [Camera(tuple(t - dist * direction), tuple(t), fov_x_deg, width, height)
            for t in targets]
