"""The ``mukade_figure`` integrator: noise-free shading of each camera hit, as in a figure.

A sun (one shadow ray, no sampling noise) plus a hemispheric ambient term (sky above, ground
below) with no rays at all, so the only noise left in a picture is anti-aliasing. Every value
comes from the integrator's properties in the scene dictionary::

    {"type": "mukade_figure", "sun_direction": [x, y, z], "sun_strength": s,
     "ambient_sky": a, "ambient_ground": g, "background": [r, g, b]}

Mitsuba's Python plugins derive from the classes of the variant that is set when they are
defined, so this module is imported once a JIT variant is set (``renderer.FrameRenderer`` does
that); ``VARIANT`` records which. A process renders with one JIT variant.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

VARIANT = mi.variant()
NAME = "mukade_figure"


class FigureIntegrator(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        self.sun = mi.Vector3f(*[float(c) for c in props.get("sun_direction")])
        self.sun_strength = float(props.get("sun_strength"))
        self.sky = float(props.get("ambient_sky"))
        self.ground = float(props.get("ambient_ground"))
        self.background = mi.Color3f(*[float(c) for c in props.get("background")])

    def shade(self, scene, ray, active=True, ground=None):
        """The shading of each camera ray: (radiance, hit, interaction, normal facing the
        camera, sun visible). :meth:`sample` returns its radiance; the adaptive renderer also
        reads the rest (the shape, distance and normal hit, and the shadow) to find the pixels
        that need more samples. ``ground``: a :class:`GroundPlane` that stands for the ground
        mesh (taken out of the scene's BVH), or None."""
        si = (scene.ray_intersect(ray, active) if ground is None
              else ground.intersect(scene, ray, active=active, from_eye=True))
        hit = active & si.is_valid()
        albedo = si.bsdf(ray).eval_diffuse_reflectance(si, hit)
        n = si.sh_frame.n
        # face the camera (the meshes are closed, but lines and ground are single-sided)
        n = dr.select(dr.dot(n, ray.d) > 0, -n, n)
        up = 0.5 + 0.5 * n.z
        result = albedo * (self.sky * up + self.ground * (1.0 - up))
        cos = dr.dot(n, self.sun)
        lit = hit & (cos > 0)
        shadow = si.spawn_ray(self.sun)
        visible = lit & ~(scene.ray_test(shadow, lit) if ground is None
                          else ground.occluded(scene, shadow, lit))
        result += dr.select(visible, albedo * (self.sun_strength * cos), 0.0)
        return dr.select(hit, result, self.background), hit, si, n, visible

    def sample(self, scene, sampler, ray, medium=None, active=True):
        result, hit, _, _, _ = self.shade(scene, ray, active)
        return result, hit, []

    def aov_names(self):
        return []

    def to_string(self):
        return "FigureIntegrator[]"


class GroundPlane:
    """The level rectangle ``x0 <= x <= x1, y0 <= y <= y1`` at height ``z`` of the ground
    mesh ``shape``, met in closed form rather than through the BVH.

    The flat ground is two huge triangles that every camera and shadow ray passes over, so
    with it in the BVH every ray also walks their nodes. While it is met here, the renderer
    keeps the mesh far below (:data:`.renderer.OUT_OF_SIGHT`), and each ray that meets the
    rectangle is cut short where it does, so the BVH is searched only in front of the ground:
    a frame's camera and shadow rays cost about a fifth less. The interaction is the ground's
    own (its shape, so its material, its ID in the refinement's key and its part for the
    annotations), with the plane's normal; it differs from the mesh's hit only in the last
    bits."""

    def __init__(self, shape, z: float, x0: float, x1: float, y0: float, y1: float,
                 sun=None):
        self.shape = mi.ShapePtr(shape)
        self.z, self.x0, self.x1, self.y0, self.y1 = z, x0, x1, y0, y1
        #: the direction towards the sun (the shadow rays'), or None: no shadow ray is spared
        self.sun = None if sun is None else np.asarray(sun, np.float64)
        #: where on the ground plane a ray from the eye, and a ray towards the sun, can meet
        #: something else (:meth:`enclose`): rectangles [x0, x1, y0, y1] as kernel parameters;
        #: empty: every ray goes to the BVH
        self.seen: list[tuple] = []
        self.sunlit: list[tuple] = []
        self.above = True

    def enclose(self, lower, upper, eye) -> None:
        """Everything in the BVH but the ground lies in the boxes ``lower[k] .. upper[k]``
        ((K, 3) each; K the same every frame, so a new frame compiles nothing), and the
        camera is at ``eye``.

        A camera ray's line passes through the eye, a shadow ray's runs towards the sun; such
        a line can meet a box only where it crosses the ground plane inside the box's shadow
        on that plane, cast from the eye or by the sun (a convex polygon, here its bounding
        rectangle). So the ray's point on the plane, which the closed form has already, tells
        whether Embree needs to see it: about nine rays in ten of a figure's frame do not,
        and their answers are the same (four comparisons a box against Embree's few hundred
        instructions for a ray, even one that meets nothing)."""
        lower, upper = np.asarray(lower, np.float64), np.asarray(upper, np.float64)
        corners = _corners(lower, upper)                             # (K, 8, 3)
        eye = np.asarray(eye, np.float64)
        below = corners[..., 2] < eye[2] - 1e-6                     # (K, 8)
        self.above = not below.all()
        with np.errstate(divide="ignore", invalid="ignore"):
            k = (self.z - eye[2]) / (corners[..., 2] - eye[2])
            seen = eye[:2] + k[..., None] * (corners[..., :2] - eye[:2])
        self.seen = _rectangles(seen, ~below.all(axis=1))
        if self.sun is not None and self.sun[2] > 0:
            lifted = (corners[..., 2] - self.z) / self.sun[2]
            self.sunlit = _rectangles(corners[..., :2] - lifted[..., None] * self.sun[:2],
                                      np.zeros(len(corners), bool))

    @staticmethod
    def _meets(rectangles, x, y):
        """Whether the point (x, y) of the ground plane is in one of ``rectangles`` (a NaN
        is in every one: each comparison that would rule it out fails)."""
        meets = mi.Bool(False)
        for x0, x1, y0, y1 in rectangles:
            meets |= ~((x < x0) | (x > x1) | (y < y0) | (y > y1))
        return meets

    def seen_from_eye(self, ray, p, active=True):
        """Which of ``ray``, whose lines pass through the eye and meet the ground plane at
        ``p``, can meet something besides the ground (all of them, before :meth:`enclose`)."""
        if not self.seen:
            return active
        down = self._meets(self.seen, p.x, p.y)
        if self.above:                     # a box reaches the eye's height: rays up may meet it
            return active & dr.select(ray.d.z < 0, down, True)
        return active & (ray.d.z < 0) & down

    def towards_sun(self, ray, active=True):
        """Which of the rays ``ray`` towards the sun can meet something (all of them, before
        :meth:`enclose`)."""
        if not self.sunlit:
            return active
        lifted = (ray.o.z - self.z) / float(self.sun[2])
        return active & self._meets(self.sunlit, ray.o.x - lifted * float(self.sun[0]),
                                    ray.o.y - lifted * float(self.sun[1]))

    def occluded(self, scene, ray, active=True):
        """Whether each shadow ray ``ray`` (towards the sun) meets something; never the
        ground, which the sun is above."""
        return scene.ray_test(ray, self.towards_sun(ray, active))

    def intersect(self, scene, ray, flags=mi.RayFlags.All, active=True, from_eye=False):
        """The nearest surface of each of ``ray``: in front of the ground, from the BVH;
        else the ground, where the ray meets its rectangle. ``from_eye``: the rays' lines
        pass through the camera's eye (a camera's rays), so those that can meet nothing else
        are not traced (:meth:`enclose`)."""
        t = (self.z - ray.o.z) / ray.d.z
        p = ray(t)
        ground = (active & (t > 0) & (t < ray.maxt) & (p.x >= self.x0) & (p.x <= self.x1)
                  & (p.y >= self.y0) & (p.y <= self.y1))
        cut = mi.Ray3f(ray)
        cut.maxt = dr.select(ground, t, ray.maxt)
        traced = self.seen_from_eye(ray, p, active) if from_eye else active
        si = scene.ray_intersect(cut, flags, False, traced)
        up = mi.Normal3f(0.0, 0.0, 1.0)
        g = dr.zeros(mi.SurfaceInteraction3f, dr.width(t))
        g.t, g.p, g.n, g.sh_frame = t, p, up, mi.Frame3f(up)
        g.shape, g.prim_index = self.shape, mi.UInt32(0)
        g.time, g.wavelengths = ray.time, ray.wavelengths
        g.wi = g.sh_frame.to_local(-ray.d)
        return dr.select(ground & ~si.is_valid(), g, si)


def _corners(lower, upper):
    """(K, 8, 3): the corners of each box ``lower[k] .. upper[k]``."""
    pick = np.array([[(c >> a) & 1 for a in range(3)] for c in range(8)], bool)   # (8, 3)
    return np.where(pick[None], upper[:, None, :], lower[:, None, :])


#: a rectangle on the ground plane grows by this much plus a hundred-thousandth of its
#: coordinates, m: past float32's rounding of a ray's point on the plane
RECTANGLE_MARGIN = 1e-3


def _rectangles(points, everywhere):
    """Kernel parameters (x0, x1, y0, y1) of the bounding rectangle of each box's projected
    corners ``points`` (K, 8, 2), grown by :data:`RECTANGLE_MARGIN`; a box whose projection
    is not bounded (``everywhere``) gets the whole plane."""
    lo, hi = points.min(axis=1), points.max(axis=1)
    grow = RECTANGLE_MARGIN + 1e-5 * np.maximum(np.abs(lo), np.abs(hi))
    lo, hi = lo - grow, hi + grow
    lo[everywhere], hi[everywhere] = -np.inf, np.inf
    return [tuple(dr.opaque(mi.Float, float(v)) for v in (a[0], b[0], a[1], b[1]))
            for a, b in zip(lo, hi)]


mi.register_integrator(NAME, lambda props: FigureIntegrator(props))


def properties(light) -> dict:
    """The scene-dictionary entry of the integrator for a ``mukade.scene.style.Light``."""
    return {"type": NAME, "sun_direction": list(light.sun_direction),
            "sun_strength": float(light.sun_strength), "ambient_sky": float(light.ambient_sky),
            "ambient_ground": float(light.ambient_ground),
            "background": list(light.background)}
