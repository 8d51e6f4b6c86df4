"""The ground under a run: flat (the thesis'), a slope, steps, or a heightfield.

A terrain is a height ``h(x, y)`` in metres over the world's ground plane (z up, +y the
travel direction at the start). The kinds:

- ``flat``: h = 0.
- ``slope``: a plane rising at ``angle_deg`` towards ``direction_deg`` (counter-clockwise
  from +y; 0: uphill along the start's travel), through the origin.
- ``steps``: flat up to ``spacing`` metres along ``direction_deg``, then a step of
  ``height`` (negative: down) every ``spacing`` metres; each riser is a ramp ``riser`` metres
  wide (smoothstep), so that the height is continuous and a heightfield can hold it.
- ``heightfield`` from noise: value noise on a lattice hashed from the integer cell and the
  ``seed`` with 32-bit integer arithmetic (so a point's height does not depend on what else
  is asked for, nor on the machine), ``octaves``
  octaves from ``wavelength`` down, each half the wavelength and half the amplitude, scaled
  so that the heights stay within +-``amplitude``; the same seed gives the same terrain bit
  for bit.
- ``heightfield`` from a map: a 16-bit PNG (its values 0..65535 times ``scale`` / 65535) or an
  EXR (its values times ``scale``), read by the job (``mukade.jobs.format.heights``),
  ``cell`` metres a pixel, columns along +x and rows along +y (the image's bottom row first)
  from ``origin`` (that row's first pixel's centre; default: the map centred across the
  lanes and starting 10 m behind the start line), bilinear between pixels and clamped at
  its edges.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

#: terrain kinds
GROUNDS = ("flat", "slope", "steps", "heightfield")
#: how far behind the start line a height map begins unless its ``origin`` says otherwise, m
MAP_BEHIND = 10.0
#: the highest (and lowest) ground a height map may hold, metres: a kilometre of relief is
#: far beyond any course a body walks, and float32 vertices (the renderer's) keep a
#: millimetre there
MAX_HEIGHT = 1000.0
#: the steepest slope (rise over run) any ground may have, about 79 degrees: a step's riser
#: may be steep (the default, 0.15 m over 0.1 m, is 2.25), but a steeper ground is a wall,
#: and climbing one is nothing the controllers model (they walk; nothing holds a foot on)
MAX_SLOPE = 5.0
#: the steepest a quintic fade rises: 15/8 of a lattice cell's step per cell
_FADE_SLOPE = 15.0 / 8.0


@dataclass(frozen=True)
class GroundSpec:
    """What a job's ``[ground]`` says (see the module's text for each kind's settings)."""

    kind: str = "flat"
    angle_deg: float = 5.0
    direction_deg: float = 0.0
    height: float = 0.15
    spacing: float = 6.0
    riser: float = 0.1
    amplitude: float = 0.15
    wavelength: float = 6.0
    octaves: int = 3
    seed: int = 0
    file: str = ""
    cell: float = 0.1
    scale: float = 1.0
    origin: tuple[float, ...] = ()

    @property
    def flat(self) -> bool:
        return self.kind == "flat"

    def description(self) -> dict:
        """The terrain as the trajectory records it: its kind and the settings it uses."""
        keys = {"flat": (), "slope": ("angle_deg", "direction_deg"),
                "steps": ("height", "spacing", "riser", "direction_deg"),
                "heightfield": (("file", "cell", "scale", "origin") if self.file else
                                ("amplitude", "wavelength", "octaves", "seed"))}[self.kind]
        out = {"kind": self.kind}
        for key in keys:
            value = getattr(self, key)
            out[key] = list(value) if isinstance(value, tuple) else value
        return out

    @classmethod
    def from_description(cls, d: dict) -> GroundSpec:
        values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()}
        return cls(**values)


class HeightMap:
    """A height map's heights (rows, cols), metres, rows along +y: compared and hashed by
    their digest, so that a world holding one is a plain value."""

    def __init__(self, grid: np.ndarray):
        self.grid = np.asarray(grid, dtype=np.float64)
        self.grid.flags.writeable = False
        self.digest = hashlib.sha256(np.ascontiguousarray(self.grid).tobytes()).hexdigest()

    def __eq__(self, other) -> bool:
        return isinstance(other, HeightMap) and other.digest == self.digest

    def __hash__(self) -> int:
        return hash(self.digest)

    def __repr__(self) -> str:
        return f"HeightMap({self.grid.shape[0]}x{self.grid.shape[1]}, {self.digest[:12]})"


class Terrain:
    """The heights of a :class:`GroundSpec`; a height map's (``spec.file``) are given as
    ``heights`` (the job reads the file; a trajectory keeps them), already scaled."""

    def __init__(self, spec: GroundSpec, heights: HeightMap | None = None):
        self.spec = spec
        a = math.radians(spec.direction_deg)
        self.uphill = np.array([-math.sin(a), math.cos(a)])
        self.grid = None
        if spec.kind == "heightfield" and spec.file:
            if heights is None:
                raise ValueError(f"the height map {spec.file} has no heights here; expected "
                                 "them read by the job (mukade.jobs) or kept by the trajectory")
            self.grid = heights.grid
            rows, cols = self.grid.shape
            if spec.origin:
                self.origin = np.asarray(spec.origin, dtype=np.float64)
            else:
                self.origin = np.array([-0.5 * (cols - 1) * spec.cell, -MAP_BEHIND])

    @property
    def flat(self) -> bool:
        return self.spec.kind == "flat"

    def height(self, x, y) -> np.ndarray:
        """h at points ``x``, ``y`` (arrays that broadcast), metres; NaN where they are (a
        padded segment's)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64),
                                   np.asarray(y, dtype=np.float64))
        if self.spec.kind == "flat":
            return np.where(np.isnan(x) | np.isnan(y), np.nan, 0.0)
        bad = ~(np.isfinite(x) & np.isfinite(y))
        if bad.any():
            h = self._height(np.where(bad, 0.0, x), np.where(bad, 0.0, y))
            return np.where(bad, np.nan, h)
        return self._height(x, y)

    def _height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        s = self.spec
        along = x * self.uphill[0] + y * self.uphill[1]
        if s.kind == "slope":
            return math.tan(math.radians(s.angle_deg)) * along
        if s.kind == "steps":
            return s.height * _stairs(along / s.spacing, s.riser / s.spacing)
        if self.grid is not None:
            return self._map(x, y)
        return _noise(x, y, s.amplitude, s.wavelength, s.octaves, s.seed)

    def _map(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        rows, cols = self.grid.shape
        u = np.clip((x - self.origin[0]) / self.spec.cell, 0.0, cols - 1)
        v = np.clip((y - self.origin[1]) / self.spec.cell, 0.0, rows - 1)
        i0 = np.minimum(np.floor(u).astype(np.int64), max(cols - 2, 0))
        j0 = np.minimum(np.floor(v).astype(np.int64), max(rows - 2, 0))
        fu, fv = u - i0, v - j0
        i1, j1 = np.minimum(i0 + 1, cols - 1), np.minimum(j0 + 1, rows - 1)
        g = self.grid
        return ((1 - fv) * ((1 - fu) * g[j0, i0] + fu * g[j0, i1])
                + fv * ((1 - fu) * g[j1, i0] + fu * g[j1, i1]))

    def slope_along(self, x, y, dx, dy, length: float) -> tuple[np.ndarray, np.ndarray]:
        """The mean height under a segment of ``length`` centred at (x, y) along the unit
        direction (dx, dy), and its pitch there: the heights at its two ends, averaged, and
        the angle of the line between them (radians, positive nose up)."""
        half = 0.5 * length
        front = self.height(x + half * dx, y + half * dy)
        back = self.height(x - half * dx, y - half * dy)
        return 0.5 * (front + back), np.arctan2(front - back, length)

    def steepest(self) -> float:
        """The steepest slope of the ground (rise over run), or a bound on it: a slope's own,
        a riser's (a smoothstep rises 1.5 times its mean), a map's (the largest gradient of a
        cell, from its edges' differences) and, for noise, the bound of every octave's fade
        at its steepest between lattice values 2 apart, in both directions at once."""
        s = self.spec
        if s.kind == "flat":
            return 0.0
        if s.kind == "slope":
            return abs(math.tan(math.radians(s.angle_deg)))
        if s.kind == "steps":
            return 1.5 * abs(s.height) / s.riser
        if self.grid is not None:
            g = self.grid
            along_x = np.abs(np.diff(g, axis=1)) / s.cell          # (R, C - 1)
            along_y = np.abs(np.diff(g, axis=0)) / s.cell          # (R - 1, C)
            cx = np.maximum(along_x[:-1], along_x[1:])
            cy = np.maximum(along_y[:, :-1], along_y[:, 1:])
            return float(np.hypot(cx, cy).max())
        weight = sum(0.5**k for k in range(s.octaves))
        return math.sqrt(2.0) * 2.0 * _FADE_SLOPE * s.octaves * s.amplitude / (
            s.wavelength * weight)

    def relief(self) -> float:
        """A scale of the terrain's bumps, metres (for the ground mesh's resolution): the
        shortest length over which it changes."""
        s = self.spec
        if s.kind in ("flat", "slope"):
            return math.inf
        if s.kind == "steps":
            return max(s.riser, 1e-3)
        if self.grid is not None:
            return s.cell
        return s.wavelength / 2 ** (s.octaves - 1)



def _stairs(u: np.ndarray, ramp: float) -> np.ndarray:
    """Steps of height 1 at u = 1, 2, ...: 0 below u = 1 - ramp / 2, each riser a smoothstep
    ``ramp`` wide."""
    k = np.floor(u + 0.5)                       # the nearest riser
    t = np.clip((u - k) / max(ramp, 1e-9) + 0.5, 0.0, 1.0)
    rise = t * t * (3.0 - 2.0 * t)
    level = np.maximum(k - 1.0 + rise, 0.0)
    return np.where(k >= 1.0, level, 0.0)


_K1 = np.uint32(0x9E3779B1)
_K2 = np.uint32(0x85EBCA77)
_K3 = np.uint32(0xC2B2AE3D)
_F1 = np.uint32(0x7FEB352D)
_F2 = np.uint32(0x846CA68B)
_S15, _S16 = np.uint32(15), np.uint32(16)


def _lattice(h: np.ndarray) -> np.ndarray:
    """A value in [-1, 1) for each lattice point's key ``h`` (uint32, from its cell and the
    seed): a 32-bit integer finaliser (xor-shift-multiply, "lowbias32"), so any point's value
    is the same whatever else is computed."""
    h = h ^ (h >> _S16)
    h *= _F1
    h ^= h >> _S15
    h *= _F2
    h ^= h >> _S16
    return h.astype(np.float64) * (2.0 / 2.0**32) - 1.0


def _noise(x: np.ndarray, y: np.ndarray, amplitude: float, wavelength: float, octaves: int,
           seed: int) -> np.ndarray:
    """Value noise of ``octaves`` octaves (see the module's text), within +-amplitude."""
    x, y = np.broadcast_arrays(x, y)
    total = np.zeros(x.shape)
    weight = 0.0
    for k in range(octaves):
        a, lam = 0.5**k, wavelength * 0.5**k
        u, v = x / lam, y / lam
        i0, j0 = np.floor(u), np.floor(v)
        fu, fv = u - i0, v - j0
        su = fu * fu * fu * (fu * (fu * 6.0 - 15.0) + 10.0)       # quintic fade
        sv = fv * fv * fv * (fv * (fv * 6.0 - 15.0) + 10.0)
        # each corner's key: its cell's two coordinates and the seed, mixed (uint32 wraps)
        with np.errstate(over="ignore"):
            ki = i0.astype(np.int64).astype(np.uint32) * _K1
            kj = j0.astype(np.int64).astype(np.uint32) * _K2 + \
                np.uint32((seed * 7919 + k) & 0xFFFFFFFF) * _K3
            c00, c10 = _lattice(ki ^ kj), _lattice((ki + _K1) ^ kj)
            c01, c11 = _lattice(ki ^ (kj + _K2)), _lattice((ki + _K1) ^ (kj + _K2))
        total += a * ((1 - sv) * (c00 + su * (c10 - c00)) + sv * (c01 + su * (c11 - c01)))
        weight += a
    return total * (amplitude / weight)
