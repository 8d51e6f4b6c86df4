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
              else ground.intersect(scene, ray, active=active))
        hit = active & si.is_valid()
        albedo = si.bsdf(ray).eval_diffuse_reflectance(si, hit)
        n = si.sh_frame.n
        # face the camera (the meshes are closed, but lines and ground are single-sided)
        n = dr.select(dr.dot(n, ray.d) > 0, -n, n)
        up = 0.5 + 0.5 * n.z
        result = albedo * (self.sky * up + self.ground * (1.0 - up))
        cos = dr.dot(n, self.sun)
        lit = hit & (cos > 0)
        visible = lit & ~scene.ray_test(si.spawn_ray(self.sun), lit)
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

    def __init__(self, shape, z: float, x0: float, x1: float, y0: float, y1: float):
        self.shape = mi.ShapePtr(shape)
        self.z, self.x0, self.x1, self.y0, self.y1 = z, x0, x1, y0, y1

    def intersect(self, scene, ray, flags=mi.RayFlags.All, active=True):
        """The nearest surface of each of ``ray``: in front of the ground, from the BVH;
        else the ground, where the ray meets its rectangle."""
        t = (self.z - ray.o.z) / ray.d.z
        p = ray(t)
        ground = (active & (t > 0) & (t < ray.maxt) & (p.x >= self.x0) & (p.x <= self.x1)
                  & (p.y >= self.y0) & (p.y <= self.y1))
        cut = mi.Ray3f(ray)
        cut.maxt = dr.select(ground, t, ray.maxt)
        si = scene.ray_intersect(cut, flags, False, active)
        up = mi.Normal3f(0.0, 0.0, 1.0)
        g = dr.zeros(mi.SurfaceInteraction3f, dr.width(t))
        g.t, g.p, g.n, g.sh_frame = t, p, up, mi.Frame3f(up)
        g.shape, g.prim_index = self.shape, mi.UInt32(0)
        g.time, g.wavelengths = si.time, si.wavelengths
        g.wi = g.sh_frame.to_local(-ray.d)
        return dr.select(ground & ~si.is_valid(), g, si)


mi.register_integrator(NAME, lambda props: FigureIntegrator(props))


def properties(light) -> dict:
    """The scene-dictionary entry of the integrator for a ``mukade.scene.style.Light``."""
    return {"type": NAME, "sun_direction": list(light.sun_direction),
            "sun_strength": float(light.sun_strength), "ambient_sky": float(light.ambient_sky),
            "ambient_ground": float(light.ambient_ground),
            "background": list(light.background)}
