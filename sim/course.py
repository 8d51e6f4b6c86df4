"""The course a run walks: the straight track of the thesis, an arc, or a smooth curve through
waypoints.

A course is a curve ``C(s)`` parametrised by arc length ``s`` (metres), starting at the origin
heading along +y (``C(0) = 0``, tangent angle ``psi(0) = 0``, counter-clockwise from +y). Every
model walks the same course shifted to its lane (its start at ``(lane_x, 0)``), so all see the
same bends.

The simulators solve the walk on the straight track and the course lays it on the curve: a
point ``(x, y)`` of the straight walk (``x`` across the lane, ``y`` along it) goes to

    C(y) + (x - lane_x) n(y),     n = (cos psi, sin psi), the curve's right-hand normal,

and a heading turns by ``psi(y)``. The map is fixed in time, so a foot that stands still on the
straight track stands still on the curve, and the undulation is laid across the curve's
normal. Lengths across the course are kept; along it they are scaled by ``1 + kappa d`` at a
distance ``d`` to the right of the centre line (``kappa`` the curvature, positive turning
left), which is why a course's radius must be well above the models' width (``min_radius``).
Before its start and past its end a waypoint course runs straight on along its end
tangents; an arc keeps circling (so the body behind the start line at t = 0 lies on it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: course kinds
PATHS = ("straight", "arc", "waypoints")
#: chord samples per metre of a waypoint course's tables
SAMPLES_PER_METRE = 20
#: the interpolating curve's samples per span between two waypoints, at least
SAMPLES_PER_SPAN = 64


@dataclass(frozen=True)
class PathSpec:
    """What a job's ``[path]`` says: ``kind`` ('straight', 'arc', 'waypoints'); an arc's
    ``radius`` (metres) and ``turn`` ('left' or 'right'); the ``waypoints`` ((x, y) pairs,
    metres from the start, the first after the start)."""

    kind: str = "straight"
    radius: float = 40.0
    turn: str = "left"
    waypoints: tuple[tuple[float, float], ...] = ()

    @property
    def straight(self) -> bool:
        return self.kind == "straight"

    def description(self) -> dict:
        """The course as the trajectory records it (only what its kind uses)."""
        if self.kind == "arc":
            return {"kind": "arc", "radius": self.radius, "turn": self.turn}
        if self.kind == "waypoints":
            return {"kind": "waypoints", "waypoints": [list(p) for p in self.waypoints]}
        return {"kind": "straight"}

    @classmethod
    def from_description(cls, d: dict) -> PathSpec:
        kind = d.get("kind", "straight")
        if kind == "arc":
            return cls(kind, radius=float(d["radius"]), turn=str(d["turn"]))
        if kind == "waypoints":
            return cls(kind, waypoints=tuple((float(x), float(y)) for x, y in d["waypoints"]))
        return cls()


class Course:
    """The geometry of a :class:`PathSpec`: points, tangents and normals at arc lengths, the
    straight walk laid on the curve (:meth:`place`), and how far along it points are
    (:meth:`progress`)."""

    def __init__(self, spec: PathSpec):
        self.spec = spec
        self.kind = spec.kind
        if spec.kind == "arc":
            self.curvature = (1.0 if spec.turn == "left" else -1.0) / spec.radius
        elif spec.kind == "waypoints":
            self._table(_through(np.array(spec.waypoints, dtype=np.float64)))

    def _table(self, points: np.ndarray) -> None:
        """Arc-length tables of a dense polyline from the origin."""
        step = np.linalg.norm(np.diff(points, axis=0), axis=-1)
        keep = np.concatenate([[True], step > 1e-12])
        points = points[keep]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=-1))])
        # resample evenly in arc length, tangents by central differences of the curve
        count = max(2, int(math.ceil(s[-1] * SAMPLES_PER_METRE)) + 1)
        self.s = np.linspace(0.0, s[-1], count)
        self.length = float(s[-1])
        x, y = np.interp(self.s, s, points[:, 0]), np.interp(self.s, s, points[:, 1])
        dx, dy = np.gradient(x, self.s), np.gradient(y, self.s)
        psi = np.unwrap(np.arctan2(-dx, dy))
        psi[0] = 0.0                                    # the start heads along +y
        self.x, self.y, self.psi = x, y, psi

    @property
    def length_m(self) -> float:
        """The course's own length (infinite for a straight track or an arc)."""
        return self.length if self.kind == "waypoints" else math.inf

    def frame(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(*S, 2) the centre line's points and (*S,) its tangent angles at arc lengths ``s``."""
        s = np.asarray(s, dtype=np.float64)
        if self.kind == "straight":
            return np.stack([np.zeros_like(s), s], axis=-1), np.zeros_like(s)
        if self.kind == "arc":
            k = self.curvature
            psi = k * s
            return np.stack([-(1.0 - np.cos(psi)) / k, np.sin(psi) / k], axis=-1), psi
        inside = np.clip(s, 0.0, self.length)
        psi = np.interp(inside, self.s, self.psi)
        x, y = np.interp(inside, self.s, self.x), np.interp(inside, self.s, self.y)
        beyond = s - inside                              # straight on past either end
        x, y = x - beyond * np.sin(psi), y + beyond * np.cos(psi)
        return np.stack([x, y], axis=-1), psi

    def place(self, xy: np.ndarray, lane_x, centre_x=None) -> tuple[np.ndarray, np.ndarray]:
        """Lay points of the straight walk on the course: ``xy`` (..., 2) with ``lane_x``
        (broadcasting against xy[..., 0]); ``centre_x`` (the same): the straight walk's
        line that goes onto the course's centre line (default: the lane's). Returns the
        points (..., 2) and the turn of the heading there, ``psi`` (...)."""
        across = xy[..., 0] - (lane_x if centre_x is None else centre_x)
        centre, psi = self.frame(xy[..., 1])
        c, s = np.cos(psi), np.sin(psi)
        out = np.empty(np.broadcast_shapes(centre.shape, across.shape + (2,)))
        out[..., 0] = lane_x + centre[..., 0] + across * c
        out[..., 1] = centre[..., 1] + across * s
        return out, psi

    def progress(self, points: np.ndarray, lane_x: float) -> np.ndarray:
        """(F,) how far along the course each of a sequence of points (F, 2) is (the arc
        length of the nearest point of the course, followed continuously from the first: a
        course that crosses itself or comes round again is not confused)."""
        p = np.asarray(points, dtype=np.float64) - np.array([lane_x, 0.0])
        if self.kind == "straight":
            return p[:, 1].copy()
        if self.kind == "arc":
            k = self.curvature
            # the angle about the centre (-1/k, 0), unwrapped, times the radius
            angle = np.unwrap(np.arctan2(p[:, 1] * k, 1.0 + p[:, 0] * k))
            return angle / k
        return self._follow(p)

    def _follow(self, p: np.ndarray) -> np.ndarray:
        """Arc length of the nearest course point to each of ``p`` (F, 2), each searched near
        the last, the first near the start."""
        out = np.empty(len(p))
        last = 0.0
        for f, q in enumerate(p):
            out[f] = last = self.nearest(q, last)
        return out

    def _dense(self) -> tuple[np.ndarray, np.ndarray]:
        """A waypoint course's arc lengths and centre points, with 100 m straight on either
        side."""
        if not hasattr(self, "_dense_table"):
            pad = 100.0
            s = np.concatenate([np.linspace(-pad, 0.0, 201)[:-1], self.s,
                                self.length + np.linspace(0.0, pad, 201)[1:]])
            self._dense_table = (s, self.frame(s)[0])
        return self._dense_table

    def nearest(self, q: np.ndarray, near: float, window: float = 50.0) -> float:
        """The arc length of the course point nearest to ``q`` (2,), relative to the course's
        start (not shifted to a lane), among those within ``window`` metres of ``near``."""
        if self.kind == "straight":
            return float(q[1])
        if self.kind == "arc":
            k = self.curvature
            s = math.atan2(q[1] * k, 1.0 + q[0] * k) / k
            lap = 2.0 * math.pi / abs(k)
            return s + round((near - s) / lap) * lap
        s, centre = self._dense()
        # the samples within the window only (``s`` rises): the search costs the window's
        # length, not the course's
        a = max(int(np.searchsorted(s, near - window, side="left")) - 1, 0)
        b = int(np.searchsorted(s, near + window, side="right")) + 1
        d2 = ((centre[a:b] - q) ** 2).sum(axis=-1)
        d2 = np.where(np.abs(s[a:b] - near) <= window, d2, np.inf)
        if np.isfinite(d2).any():
            i = a + int(np.argmin(d2))
            best, best_s = d2[i - a], s[i]
        else:                                        # none near: the first, as ever
            i, best, best_s = 0, np.inf, s[0]
        for j in (i - 1, i):                     # refine on the chords either side
            if 0 <= j < len(s) - 1:
                a, b = centre[j], centre[j + 1]
                ab = b - a
                t = float(np.clip(np.dot(q - a, ab) / max(np.dot(ab, ab), 1e-300), 0, 1))
                d = float(((a + t * ab - q) ** 2).sum())
                if d < best:
                    best, best_s = d, s[j] + t * (s[j + 1] - s[j])
        return float(best_s)

    def locate(self, point: np.ndarray, lane_x: float, near: float
               ) -> tuple[float, float, float]:
        """Where a point is against a lane's course: its arc length (searched near ``near``),
        its distance to the right of the centre line, and the course's tangent angle there."""
        q = np.asarray(point, dtype=np.float64) - np.array([lane_x, 0.0])
        s = self.nearest(q, near)
        right, psi = self.right_of(q, np.array(s))
        return s, float(right), float(psi)

    def right_of(self, q: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """How far points ``q`` (..., 2, relative to the lane's start) lie to the right of
        the centre line at arc lengths ``s`` (...), and the tangent angle there."""
        centre, psi = self.frame(s)
        return ((q[..., 0] - centre[..., 0]) * np.cos(psi)
                + (q[..., 1] - centre[..., 1]) * np.sin(psi)), psi

    def track(self, points: np.ndarray, lane_x: float) -> tuple[np.ndarray, np.ndarray]:
        """(F,) how far along a lane's course a sequence of points (F, 2) is
        (:meth:`progress`) and (F,) how far each lies to the right of its centre line."""
        s = self.progress(points, lane_x)
        return s, self.right_of(np.asarray(points, dtype=np.float64) - [lane_x, 0.0], s)[0]

    def curvature_at(self, s: float) -> float:
        """Signed curvature (positive turning left), 1/m, at arc length ``s``."""
        if self.kind == "straight":
            return 0.0
        if self.kind == "arc":
            return self.curvature
        if not 0.0 <= s <= self.length:
            return 0.0
        if not hasattr(self, "_kappa"):
            self._kappa = np.gradient(self.psi, self.s)
        return float(np.interp(s, self.s, self._kappa))

    def min_radius(self) -> float:
        """The tightest bend's radius, metres (infinite for a straight track)."""
        if self.kind == "straight":
            return math.inf
        if self.kind == "arc":
            return self.spec.radius
        ds = np.diff(self.s)
        kappa = np.abs(np.diff(self.psi)) / np.where(ds > 0, ds, 1.0)
        # smooth over a metre: a chord table's curvature is noisy sample by sample
        width = max(1, SAMPLES_PER_METRE)
        kappa = np.convolve(kappa, np.ones(width) / width, mode="same")
        top = float(kappa.max(initial=0.0))
        return 1.0 / top if top > 0 else math.inf


def _through(waypoints: np.ndarray) -> np.ndarray:
    """A dense polyline from the origin through ``waypoints`` (W, 2): a centripetal
    Catmull-Rom spline (no cusps or self-loops within a span), leaving the origin along +y
    and running straight on past the last waypoint."""
    first = max(float(np.linalg.norm(waypoints[0])), 1e-6)
    # a point straight ahead of the start (a quarter of the way to the first waypoint, at most
    # 5 m) and one behind it make the curve leave the start along +y
    ahead = min(0.25 * first, 5.0)
    pts = np.concatenate([np.zeros((1, 2)), [[0.0, ahead]], waypoints], axis=0)
    before = np.array([[0.0, -ahead]])
    after = pts[-1:] + (pts[-1:] - pts[-2:-1])
    ctrl = np.concatenate([before, pts, after], axis=0)
    out = [pts[:1]]
    for i in range(1, len(ctrl) - 2):
        p0, p1, p2, p3 = ctrl[i - 1], ctrl[i], ctrl[i + 1], ctrl[i + 2]
        span = float(np.linalg.norm(p2 - p1))
        count = max(SAMPLES_PER_SPAN, int(math.ceil(span * SAMPLES_PER_METRE * 2)))
        out.append(_catmull_rom(p0, p1, p2, p3, np.linspace(0.0, 1.0, count + 1)[1:]))
    return np.concatenate(out, axis=0)


def _catmull_rom(p0, p1, p2, p3, u: np.ndarray) -> np.ndarray:
    """Points of the centripetal (alpha 1/2) Catmull-Rom span from p1 to p2 at ``u`` in
    [0, 1] (Barry and Goldman's pyramidal form)."""
    def knot(a, b):
        return max(float(np.linalg.norm(b - a)) ** 0.5, 1e-9)
    t0 = 0.0
    t1 = t0 + knot(p0, p1)
    t2 = t1 + knot(p1, p2)
    t3 = t2 + knot(p2, p3)
    t = (t1 + u * (t2 - t1))[:, None]
    a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
    a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
    a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
    b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
    b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
    return (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2
