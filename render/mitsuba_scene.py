"""The Mitsuba scene of a run: built once with a fixed set of meshes, re-posed every frame.

Frames update the meshes' ``vertex_positions`` (and the sensor's transform) through
``mi.traverse`` and ``params.update()``; the number of shapes never changes, so after the first
frames every kernel comes from drjit's cache.

Lighting is noise-free by construction. With a JIT variant the ``figure`` integrator shades each
camera hit directly: a sun (one shadow ray, no sampling noise) plus a hemispheric ambient term
(sky above, ground below) with no rays at all, so the only noise left is anti-aliasing. The
``scalar_rgb`` fallback (a Python integrator would run per ray there) uses Mitsuba's ``direct``
integrator with a directional sun and a constant sky instead.
"""

from __future__ import annotations

import math

import numpy as np

from . import style
from .backend import load_mitsuba
from .camera import Camera

_registered: set[str] = set()
#: pixel filter: the box filter costs a third of the gaussian's splatting here and, at the same
#: time per frame, allows more samples (less noise) than the gaussian at 4 spp
RFILTER = "box"


def _register_figure_integrator(mi) -> None:
    variant = mi.variant()
    if variant in _registered:
        return
    dr = __import__("drjit")

    class FigureIntegrator(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.sun = mi.Vector3f(*[float(c) for c in style.SUN_DIRECTION])
            self.sun_strength = style.SUN_STRENGTH
            self.sky = style.AMBIENT_SKY
            self.ground = style.AMBIENT_GROUND
            self.background = mi.Color3f(*style.SKY)

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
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
            return dr.select(hit, result, self.background), hit, []

        def aov_names(self):
            return []

        def to_string(self):
            return "FigureIntegrator[]"

    mi.register_integrator("mukade_figure", lambda props: FigureIntegrator(props))
    _registered.add(variant)


def square_spp(spp: int) -> int:
    """The stratified sampler takes square sample counts."""
    side = max(1, int(round(math.sqrt(spp))))
    return side * side


class FrameRenderer:
    """Renders one run's frames.

    meshes : list of (name, faces (T, 3) int, first vertices (V, 3), linear RGB colour)
    """

    def __init__(self, variant: str, meshes, camera: Camera, spp: int,
                 threads: int | None = None):
        """threads : render threads of a CPU variant (None: drjit's default, all cores). One
        thread renders bit for bit the same image every time; more may differ in the last
        bits, as the order of accumulation varies."""
        self.variant = variant
        self.mi = mi = load_mitsuba(variant)
        self.dr = __import__("drjit")
        if threads is not None and variant.startswith("llvm"):
            self.dr.set_thread_count(threads)
        self.jit = not variant.startswith("scalar")
        self.width, self.height = camera.width, camera.height
        self.spp = square_spp(spp)
        scene: dict = {"type": "scene"}
        if self.jit:
            _register_figure_integrator(mi)
            scene["integrator"] = {"type": "mukade_figure"}
        else:
            scene["integrator"] = {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1}
            scene["sun"] = {"type": "directional", "direction": (-style.SUN_DIRECTION).tolist(),
                            "irradiance": {"type": "rgb",
                                           "value": [math.pi * style.SUN_STRENGTH] * 3}}
            scene["sky"] = {"type": "constant", "radiance": {"type": "rgb",
                                                             "value": [style.AMBIENT_SKY] * 3}}
        scene["sensor"] = {
            "type": "perspective", "fov": camera.fov_x_deg, "fov_axis": "x",
            "to_world": self._transform(camera, scalar=True),
            "film": {"type": "hdrfilm", "width": self.width, "height": self.height,
                     "rfilter": {"type": RFILTER}, "pixel_format": "rgb",
                     "component_format": "float32"},
            "sampler": {"type": "stratified", "sample_count": self.spp}}
        self.ids = {}
        for name, faces, vertices, colour in meshes:
            ident = "mesh_" + name.replace(".", "_")
            self.ids[name] = ident
            scene[ident] = self._mesh(ident, faces, vertices, colour)
        self.scene = mi.load_dict(scene)
        self.params = mi.traverse(self.scene)

    def _transform(self, camera: Camera, scalar: bool):
        T = self.mi.ScalarTransform4f if scalar else self.mi.Transform4f
        return T(camera.to_world().tolist())

    def _mesh(self, ident, faces, vertices, colour):
        mi = self.mi
        mesh = mi.Mesh(ident, len(vertices), len(faces), has_vertex_normals=True,
                       props=self._bsdf_props(colour))
        p = mi.traverse(mesh)
        self._float = type(p["vertex_positions"])    # mi.Float, or drjit.scalar.ArrayXf
        p["vertex_positions"] = self._float(np.ascontiguousarray(vertices, np.float32).ravel())
        p["faces"] = type(p["faces"])(np.ascontiguousarray(faces, np.uint32).ravel())
        p.update()
        return mesh

    def _bsdf_props(self, colour):
        mi = self.mi
        props = mi.Properties()
        bsdf = mi.load_dict({"type": "diffuse", "reflectance": {"type": "rgb",
                                                                 "value": list(colour)}})
        props["bsdf"] = bsdf
        return props

    def update(self, vertices: dict[str, np.ndarray], camera: Camera | None = None) -> None:
        """Move the meshes (and the camera) to a new frame."""
        for name, v in vertices.items():
            self.params[f"{self.ids[name]}.vertex_positions"] = self._float(
                np.ascontiguousarray(v, np.float32).ravel())
        if camera is not None:
            self.params["sensor.to_world"] = self._transform(camera, scalar=not self.jit)
        self.params.update()

    def render(self, seed: int) -> np.ndarray:
        """(H, W, 3) float32 linear RGB."""
        img = self.mi.render(self.scene, seed=int(seed), spp=self.spp)
        return np.array(img, dtype=np.float32, copy=True)
