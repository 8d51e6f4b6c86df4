"""Adaptive anti-aliasing: one sample in every pixel, the full stratified pattern only where the
first pass shows that a pixel is not settled.

The figure integrator's lighting has no noise, so a pixel that sees one surface, facing one
way, all lit or all in shadow, is the same after one sample as after many; the noise of a
uniform render is almost all anti-aliasing at edges. So a frame is rendered in two passes:

1. **One sample per pixel**: sample 0 of the pixel's stratified pattern. Each sample also
   reports what it saw: the shape hit, whether the sun reaches it, the distance and the
   shading normal.
2. **Refinement**: a pixel is refined when it and one of its eight neighbours saw a different
   shape or a different shadow (silhouettes, the 10 m lines, shadow boundaries), or the same
   shape with normals or distances far apart (creases; a leg in front of its own body); see
   :class:`Criteria`. The refined set is then grown by one pixel up, down, left and right,
   which catches the pixels that a thin leg crosses between two of its first-pass hits. A
   refined pixel takes samples ``1 .. spp - 1`` of the same pattern.

Each sample's position is the one Mitsuba's ``stratified`` sampler gives it in a uniform render
of ``spp`` samples per pixel (:func:`stratified_position` reproduces it bit for bit, a test
checks that), and each pixel is the box-filtered mean of its samples, as in the uniform render.
A refined pixel therefore equals the uniform renderer's pixel up to float rounding, and a pixel
that is not refined holds sample 0 alone.

Every kernel takes the seed and the sizes as parameters, not constants, so a frame compiles
nothing new once the first frames have run, although the number of refined pixels changes
from frame to frame. No step accumulates with atomics (the reduction is per block and the
final write is one scatter per pixel), so a frame has the same bits every time, with any
number of render threads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .image import ImageSpec


@dataclass(frozen=True)
class Criteria:
    """When a pixel is refined: it and one of its eight neighbours saw, in pass 1, a different
    shape (``shapes``), a different side of a shadow boundary (``shadows``), normals whose
    dot product is below ``normal_cos`` or distances apart by more than ``depth_jump`` of the
    nearer one; then (``grow``) the refined set takes in its four-neighbours too."""

    shapes: bool = True
    shadows: bool = True
    #: about 26 degrees between neighbouring shading normals marks a crease
    normal_cos: float | None = 0.9
    #: neighbouring distances 5 % apart mark an occlusion (a leg in front of its own body)
    depth_jump: float | None = 0.05
    grow: bool = True


#: the criteria chosen by measuring (``benchmarks/bench_render.py --criteria``)
CRITERIA = Criteria()

#: the eight neighbours compared in pass 1 (each pair once: the four ahead of a pixel), and
#: the four the refined set grows by
NEIGHBOURS = ((-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1))
AHEAD = ((1, 0), (-1, 1), (0, 1), (1, 1))
GROW = ((0, -1), (-1, 0), (1, 0), (0, 1))
#: the refined pixels are traced in lists of a multiple of this many
PAD_TO = 1024


def shifted(dx: int, dy: int, width: int, height: int) -> tuple[slice, slice]:
    """The (rows, columns) of an image whose pixels (x, y) have a pixel (x - dx, y - dy)
    inside the image: ``a[shifted(dx, dy)] |= b[shifted(-dx, -dy)]`` moves ``b`` by
    (dx, dy)."""
    def axis(d, n):
        return slice(d, n) if d >= 0 else slice(0, n + d)
    return axis(dy, height), axis(dx, width)


@dataclass
class FrameStats:
    """What one frame cost: camera samples traced (with the padding of the refined list) and
    pixels refined."""

    pixels: int
    refined: int
    samples: int

    @property
    def refined_fraction(self) -> float:
        return self.refined / self.pixels if self.pixels else 0.0


def stratified_position(mi, dr, index, spp: int, seed):
    """The in-pixel position (in [0, 1)^2) of wavefront sample ``index`` of a uniform render at
    ``spp`` samples per pixel (``index = pixel * spp + j``, sample ``j`` of the pixel), as
    Mitsuba's ``stratified`` sampler draws it with its first ``next_2d`` after
    ``set_samples_per_wavefront(spp)`` and ``seed(seed, width * height * spp)`` (base seed
    0, jitter on): the pixel's own permutation of the ``sqrt(spp)^2`` strata, and a PCG32
    jitter whose stream is hashed from the seed and the index."""
    side = int(round(spp ** 0.5))
    j = index % spp
    permutation = mi.sample_tea_32(mi.UInt32(0), (index - j) + seed)[0]
    stratum = mi.permute_kensler(j, spp, permutation)
    y = stratum // side
    x = stratum - y * side
    v0, v1 = mi.sample_tea_32(seed, index)
    rng = mi.PCG32()
    rng.seed(mi.UInt64(v0), mi.UInt64(v1))
    jx = rng.next_float32()
    jy = rng.next_float32()
    inv = dr.rcp(float(side))
    return mi.Point2f((mi.Float(x) + jx) * inv, (mi.Float(y) + jy) * inv)


@dataclass(frozen=True)
class SampleHits:
    """What the samples of a frame saw: ``first`` (each pixel's first sample's ID) and
    ``first_plane`` (None unless asked for), the depth at the pixel's centre of the plane it
    met; then, for the refined pixels ``pixels`` (padded, a pixel may repeat), their first
    sample's depth along the view (``first_depth``, one a refined pixel) and their ``more``
    further samples' IDs, depths and planes, pixel by pixel (``more`` each)."""

    first: np.ndarray
    first_depth: np.ndarray
    first_plane: np.ndarray | None
    more: int
    pixels: np.ndarray
    extra: np.ndarray
    extra_depth: np.ndarray
    extra_plane: np.ndarray | None

    def nearest(self, keep) -> tuple[np.ndarray, np.ndarray | None]:
        """(ID, depth at the centre or None) a pixel: of the nearest of its samples whose ID
        ``keep`` (a bool per ID) holds, else of its first sample."""
        ids = self.first.copy()
        plane = None if self.first_plane is None else self.first_plane.copy()
        if not len(self.pixels):
            return ids, plane
        extra = self.extra.reshape(-1, self.more)
        key = np.where(keep[extra], self.extra_depth.reshape(-1, self.more), np.inf)
        k = np.argmin(key, axis=1)
        at = np.arange(len(k))
        first = ids[self.pixels]
        nearer = key[at, k] < np.where(keep[first], self.first_depth, np.inf)
        ids[self.pixels] = np.where(nearer, extra[at, k], first)
        if plane is not None:
            plane[self.pixels] = np.where(nearer, self.extra_plane.reshape(-1, self.more)[at, k],
                                          plane[self.pixels])
        return ids, plane


class AdaptiveRender:
    """Renders frames of a loaded Mitsuba scene (JIT variant, the ``mukade_figure`` integrator,
    a box-filtered film) adaptively: ``image``'s size, with its ``spp`` samples in a refined
    pixel (an :class:`~mukade.render.image.ImageSpec` is within the 2^32 samples a frame that
    the sample indices allow)."""

    def __init__(self, mi, mi_scene, image: ImageSpec, criteria: Criteria = CRITERIA):
        import drjit as dr
        self.mi, self.dr = mi, dr
        self.scene = mi_scene
        self.sensor = mi_scene.sensors()[0]
        self.integrator = mi_scene.integrator()
        self.width, self.height, self.spp = image.width, image.height, image.spp
        self.criteria = criteria
        # what each sample saw, for annotations (:meth:`keep_samples`)
        self._ids, self._plane = None, True
        #: the last frame's samples' IDs and view depths (:class:`SampleHits`), where
        #: :meth:`keep_samples` asks for them
        self.hits: SampleHits | None = None
        #: the flat ground in closed form (:class:`.integrator.GroundPlane`), while its mesh
        #: is out of the BVH; None: every surface is in the BVH
        self.ground = None
        self.stats = FrameStats(image.width * image.height, 0, 0)

    def keep_samples(self, ids, depth: bool) -> None:
        """Keep ``ids(si, hit)`` of each sample (None: nothing), and with ``depth`` the depth
        at its pixel's centre of the surface it met (``plane``), in :attr:`hits`."""
        self._ids, self._plane = ids, depth

    def _ray(self, pixel, index, seed):
        """The camera rays of the samples ``index`` (in pixels ``pixel``), and the pixels'
        columns and rows."""
        mi, dr = self.mi, self.dr
        y = pixel // self.width
        x = pixel - y * self.width
        position = mi.Point2f(mi.Float(x), mi.Float(y)) + stratified_position(
            mi, dr, index, self.spp, seed)
        film = position * mi.ScalarVector2f(1.0 / self.width, 1.0 / self.height)
        ray, _ = self.sensor.sample_ray_differential(self.sensor.shutter_open(), 0.0, film,
                                                     mi.Point2f(0.5))
        return ray, x, y

    def _trace(self, pixel, index, seed):
        """Radiance of the samples ``index`` (in pixels ``pixel``), what each one saw, and
        (None unless :meth:`keep_samples` asks) its ID, depth and plane (:meth:`_labels`)."""
        ray, x, y = self._ray(pixel, index, seed)
        shaded = self.integrator.shade(self.scene, ray, ground=self.ground)
        if self._ids is None:
            return (*shaded, None, None, None)
        return (*shaded, *self._labels(ray, shaded[2], shaded[1], x, y))

    def _labels(self, ray, si, hit, x, y):
        """What a sample saw, for ground truth: its ID (``ids``), its depth along the view,
        and the depth at its pixel's centre of the surface it met: where the centre's ray
        meets the plane of the sample's triangle (exact where it meets that triangle, as on
        the ground's; the sample's own depth where that plane is edge-on)."""
        mi, dr = self.mi, self.dr
        view = self.sensor.world_transform() @ mi.Vector3f(0.0, 0.0, 1.0)
        depth = dr.select(hit, si.t * dr.dot(ray.d, view), dr.inf)
        if not self._plane:
            return self._ids(si, hit), depth, None
        centre = (mi.Point2f(mi.Float(x), mi.Float(y)) + 0.5) * \
            mi.ScalarVector2f(1.0 / self.width, 1.0 / self.height)
        central, _ = self.sensor.sample_ray(self.sensor.shutter_open(), 0.0, centre,
                                            mi.Point2f(0.5))
        facing = dr.dot(central.d, si.n)
        t = dr.dot(si.p - central.o, si.n) / facing
        plane = dr.select(hit & (dr.abs(facing) > 1e-4) & (t > 0),
                          t * dr.dot(central.d, view), depth)
        return self._ids(si, hit), depth, plane

    def _neighbour(self, pixel_x, pixel_y, dx: int, dy: int):
        mi, dr = self.mi, self.dr
        qx = dr.clip(pixel_x + dx, 0, self.width - 1)
        qy = dr.clip(pixel_y + dy, 0, self.height - 1)
        return mi.UInt32(qy * self.width + qx)

    def _unsettled(self, key, distance, normal) -> np.ndarray:
        """(H, W) bool: the pixels whose first sample differs from a neighbour's, grown by
        one.

        Whether two neighbours differ does not depend on which is asked, so each pixel compares
        itself with its four neighbours ahead (right, and the three below) and keeps the four
        answers as bits (one kernel, its gathers: half the comparisons of asking all eight);
        a pixel is then unsettled if one of its own bits is set, or the bit of a neighbour
        behind it that points at it. Those two steps and the growing are shifts of whole
        rows and columns, which numpy does in place of drjit's gathers, in a third of their
        time (the same pixels)."""
        mi, dr = self.mi, self.dr
        pixel = dr.arange(mi.UInt32, self.width * self.height)
        py = mi.Int32(pixel // self.width)
        px = mi.Int32(pixel) - py * self.width
        flat_normal = dr.ravel(normal)
        bits = mi.UInt32(0)
        for k, (dx, dy) in enumerate(AHEAD):
            inside = self._inside(px + dx, py + dy)
            q = self._neighbour(px, py, dx, dy)
            differ = self._differ(key, distance, normal, dr.gather(mi.UInt32, key, q, inside),
                                  dr.gather(mi.Float, distance, q, inside),
                                  dr.gather(mi.Vector3f, flat_normal, q, inside))
            bits |= dr.select(inside & differ, mi.UInt32(1 << k), 0)
        bits = np.asarray(bits.numpy()).reshape(self.height, self.width)
        edge = bits != 0
        for k, (dx, dy) in enumerate(AHEAD):      # (x, y)'s bit k: it differs from (x+dx, y+dy)
            told = (bits & (1 << k)) != 0
            edge[shifted(dx, dy, self.width, self.height)] |= told[shifted(
                -dx, -dy, self.width, self.height)]
        if not self.criteria.grow:
            return edge
        grown = edge.copy()
        for dx, dy in GROW:
            grown[shifted(dx, dy, self.width, self.height)] |= edge[shifted(
                -dx, -dy, self.width, self.height)]
        return grown

    def _inside(self, x, y):
        return (x >= 0) & (x < self.width) & (y >= 0) & (y < self.height)

    def _hits(self, label, depth, plane, *extra) -> SampleHits:
        """What the frame's samples saw (:class:`SampleHits`)."""
        def host(a):
            return None if a is None else np.asarray(a.numpy())
        rest = [host(a) for a in extra] if extra else [
            np.zeros(0, np.uint32), np.zeros(0, np.uint32), np.zeros(0, np.float32),
            None if plane is None else np.zeros(0, np.float32)]
        return SampleHits(host(label), host(depth), host(plane), self.spp - 1, *rest)

    def refined_mask(self) -> np.ndarray:
        """(H, W) bool: the pixels the last frame refined."""
        mask = np.zeros(self.width * self.height, bool)
        if self._refined is not None and self.dr.width(self._refined):
            mask[self._refined.numpy()] = True
        return mask.reshape(self.height, self.width)

    def render(self, seed: int) -> np.ndarray:
        """(H, W, 3) float32 linear RGB of the scene as it is posed now."""
        mi, dr = self.mi, self.dr
        spp, n_pixels = self.spp, self.width * self.height
        seed = dr.opaque(mi.UInt32, int(seed))
        pixel = dr.arange(mi.UInt32, n_pixels)
        colour, hit, si, normal, lit, label, depth, plane = self._trace(pixel, pixel * spp,
                                                                        seed)
        seen = self._seen(hit, si, normal, lit)
        image = dr.ravel(colour)
        dr.eval(image, *seen, *(() if label is None else (label, depth)),
                *(() if plane is None else (plane,)))
        self._refined = (mi.UInt32(np.flatnonzero(self._unsettled(*seen)).astype(np.uint32))
                         if spp > 1 else None)
        refined = 0 if self._refined is None else dr.width(self._refined)
        traced, hits = 0, None
        if refined:
            pixels = self._pad(self._refined)
            traced = dr.width(pixels)
            first = dr.gather(mi.Color3f, image, pixels)
            total, hits = self._more(pixels, seed)
            dr.scatter(image, (first + total) / float(spp), pixels)
        dr.eval(image)
        self.stats = FrameStats(n_pixels, refined, n_pixels + traced * (spp - 1))
        if label is not None:
            # the first samples' depths only where they are compared, in the refined pixels
            self.hits = self._hits(label, dr.gather(mi.Float, depth, pixels) if traced
                                   else mi.Float(), plane, *(
                                       (pixels, *hits) if traced else ()))
        return np.array(image.numpy(), copy=True).reshape(self.height, self.width, 3)

    def _seen(self, hit, si, normal, lit):
        """What samples saw, for the refinement: (key: 0 for the sky, else the shape, from 1,
        and the sun's visibility; distance; normal, 0 for the sky)."""
        mi, dr = self.mi, self.dr
        shape = (dr.reinterpret_array(mi.UInt32, si.shape) + 1 if self.criteria.shapes
                 else mi.UInt32(1))
        sun = dr.select(lit, mi.UInt32(1), 0) if self.criteria.shadows else mi.UInt32(0)
        return (dr.select(hit, (shape << 1) | sun, 0), dr.select(hit, si.t, 0.0),
                dr.select(hit, normal, 0.0))

    def _differ(self, key, distance, normal, key_q, distance_q, normal_q):
        """Whether two samples saw different things (:class:`Criteria`): another shape or
        side of a shadow, or the same shape with normals or distances far apart."""
        dr, c = self.dr, self.criteria
        same = self.mi.Bool(False)
        if c.normal_cos is not None:
            same |= dr.dot(normal_q, normal) < c.normal_cos
        if c.depth_jump is not None:
            same |= dr.abs(distance_q - distance) > c.depth_jump * dr.minimum(distance_q,
                                                                              distance)
        return (key_q != key) | ((key != 0) & same)

    def _pad(self, items):
        """``items`` padded (repeating its last) to a multiple of PAD_TO: a handful of array
        sizes for drjit's allocation cache rather than one per frame, so memory stays flat; a
        repeated pixel is written twice with the same value."""
        mi, dr = self.mi, self.dr
        count = dr.width(items)
        last = dr.opaque(mi.UInt32, count - 1)          # a parameter, not a constant
        return dr.gather(mi.UInt32, items, dr.minimum(
            dr.arange(mi.UInt32, -(-count // PAD_TO) * PAD_TO), last))

    def _more(self, pixels, seed):
        """Samples ``1 .. spp - 1`` of each of ``pixels``: (their radiance summed a pixel,
        what they saw for the labels: IDs, depths, planes)."""
        mi, dr = self.mi, self.dr
        more = self.spp - 1
        k = dr.arange(mi.UInt32, dr.width(pixels) * more)
        which = k // more
        pixel_k = dr.gather(mi.UInt32, pixels, which)
        colour, *_, label, depth, plane = self._trace(pixel_k,
                                                      pixel_k * self.spp + (k - which * more)
                                                      + 1, seed)
        dr.eval(colour, *(() if label is None else (label, depth)),
                *(() if plane is None else (plane,)))
        return dr.block_reduce(dr.ReduceOp.Add, colour, more, mode="evaluated"), (
            label, depth, plane)
