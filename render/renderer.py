"""Mitsuba renders a run's frames: a scene built once with a fixed set of meshes, re-posed
every frame.

Frames update the meshes' ``vertex_positions`` (and the sensor's transform) through
``mi.traverse`` and ``params.update()``; the number of shapes never changes, so after the first
frames every kernel comes from drjit's cache.

Lighting is noise-free by construction: with a JIT variant the ``mukade_figure`` integrator
(:mod:`.integrator`) shades each camera hit directly. The ``scalar_rgb`` fallback (a Python
integrator would run per ray there) uses Mitsuba's ``direct`` integrator with a directional
sun and a constant sky instead.

Sampling is ``adaptive`` (:mod:`.adaptive`: one sample a pixel, then the full pattern only
where the first pass shows an edge) or ``uniform`` (``mi.render``: every pixel the same
stratified pattern). ``scalar_rgb`` always renders uniform.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from mukade.errors import MukadeError

from .adaptive import CRITERIA, AdaptiveRender, Criteria, FrameStats
from .backend import load_mitsuba
from .image import ImageSpec

if TYPE_CHECKING:
    from mukade.scene.camera import Camera
    from mukade.scene.frames import Frame, Scene

#: pixel filter: the box filter costs a third of the gaussian's splatting here and, at the same
#: time per frame, allows more samples (less noise) than the gaussian at 4 spp
RFILTER = "box"
#: how far below the flat ground its mesh is kept while the ground is met in closed form, m
OUT_OF_SIGHT = 1e4


def level_rectangle(vertices, faces, tolerance: float = 1e-6):
    """(z, x0, x1, y0, y1) if a mesh is a level rectangle, exactly covered by its faces (the
    flat ground); else None."""
    v = np.asarray(vertices, np.float32).astype(np.float64)     # as the mesh holds them
    if len(v) < 3 or np.ptp(v[:, 2]) != 0.0:
        return None
    lo, hi = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    a, b, c = (v[np.asarray(faces)[:, k], :2] for k in range(3))
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]).sum()
    box = float(np.prod(hi - lo))
    if box <= 0.0 or abs(area - box) > tolerance * box:
        return None
    return float(v[0, 2]), float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


#: a mesh that never moves is enclosed part by part (each connected part its own box: the 10 m
#: lines, thin strips across the ground) if it has at most this many parts, else whole
STATIC_PARTS = 32
#: a box grows by this much plus a millionth of its coordinates, m: well past float32's
#: rounding in the slab test, so that no ray that Embree would find a hit for is ruled out
BOX_MARGIN = 1e-3


def mesh_parts(faces, n_vertices: int) -> np.ndarray:
    """The connected part of each of a mesh's vertices (labels from 0): the least vertex
    index of each face spread to its corners, with pointer jumping, until nothing changes."""
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    label = np.arange(n_vertices)
    while True:
        new = label.copy()
        np.minimum.at(new, faces.ravel(), np.repeat(label[faces].min(axis=1), 3))
        new = new[new]
        if np.array_equal(new, label):
            return np.unique(label, return_inverse=True)[1]
        label = new


def boxes_of(vertices, parts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners, (K, 3) each, of the vertices of each part (labels 0 .. K-1;
    None: one box), grown by :data:`BOX_MARGIN`."""
    v = np.asarray(vertices, np.float64)
    if parts is None:
        lo, hi = v.min(axis=0, keepdims=True), v.max(axis=0, keepdims=True)
    else:
        k = int(parts.max()) + 1
        lo, hi = np.full((k, 3), np.inf), np.full((k, 3), -np.inf)
        np.minimum.at(lo, parts, v)
        np.maximum.at(hi, parts, v)
    grow = BOX_MARGIN + 1e-6 * np.maximum(np.abs(lo), np.abs(hi))
    return lo - grow, hi + grow


def mesh_id(name: str) -> str:
    return "mesh_" + name.replace(".", "_")


class FrameRenderer:
    """Renders the frames of one :class:`~mukade.scene.frames.Scene`: its meshes and light are
    loaded once (posed as in ``first``), then each :meth:`update` moves them to a frame."""

    def __init__(self, variant: str, scene: Scene, first: Frame, image: ImageSpec,
                 threads: int | None = None):
        """image : the frames' size (the scene's camera's), their samples and sampling, as
        :class:`~mukade.render.image.ImageSpec` rules them (``scalar_rgb`` renders uniform).
        threads : render threads of a CPU variant (None: drjit's default, all cores). One
        thread renders bit for bit the same image every time; with more, a uniform render may
        differ in the last bits, as the order of accumulation varies."""
        camera = first.camera
        if (camera.width, camera.height) != image.size:
            raise MukadeError(f"an image of {image.width}x{image.height} for a camera of "
                              f"{camera.width}x{camera.height}; expected the camera's size")
        #: the image this renderer makes, as its variant renders it
        self.image = image.on(variant)
        self.variant = variant
        self.mi = mi = load_mitsuba(variant)
        self.dr = __import__("drjit")
        if threads is not None and variant.startswith("llvm"):
            self.dr.set_thread_count(threads)
        self.jit = not variant.startswith("scalar")
        desc: dict = {"type": "scene", **self._lighting(scene.light)}
        self._sun = scene.light.sun_direction
        desc["sensor"] = {
            "type": "perspective", "fov": camera.fov_x_deg, "fov_axis": "x",
            "to_world": self._transform(camera, scalar=True),
            "film": {"type": "hdrfilm", "width": self.width, "height": self.height,
                     "rfilter": {"type": RFILTER}, "pixel_format": "rgb",
                     "component_format": "float32"},
            "sampler": {"type": "stratified", "sample_count": self.spp}}
        ground, moving = self._meshes(desc, scene, first)
        self.mi_scene = mi.load_dict(desc)
        self.params = mi.traverse(self.mi_scene)
        #: the flat ground in closed form (:class:`.integrator.GroundPlane`) for adaptive
        #: renders, with the ground mesh out of sight meanwhile; None: a mesh ground
        self.plane = self._flat_ground(ground)
        self._enclose(moving, camera)
        self._ground_out = False
        self._adaptive: dict[tuple[int, Criteria], AdaptiveRender] = {}
        #: the adaptive renderer of the last adaptive frame (its refined pixels)
        self.last_adaptive: AdaptiveRender | None = None
        #: what the last frame cost (samples traced, pixels refined)
        self.stats = FrameStats(self.width * self.height, 0, 0)
        # what each camera sample saw, for annotations (:meth:`keep_samples`)
        self._sample_ids, self._sample_depth = None, True
        #: the last adaptive frame's samples' IDs and depths, where :meth:`keep_samples` asks
        #: for them (:class:`.adaptive.SampleHits`); else None
        self.hits = None

    @property
    def width(self) -> int:
        return self.image.width

    @property
    def height(self) -> int:
        return self.image.height

    @property
    def spp(self) -> int:
        """samples in every pixel (uniform) or in a refined pixel (adaptive)"""
        return self.image.spp

    @property
    def sampling(self) -> str:
        """``adaptive`` or ``uniform``, as this renderer's variant renders it"""
        return self.image.sampling

    def keep_samples(self, ids, depth: bool) -> None:
        """Keep what each camera sample of an adaptive frame saw, for annotations: ``ids(si,
        hit)`` an ID per sample (of its interaction and whether it hit), and with ``depth``
        its depth at the pixel's centre too; each frame's are then :attr:`hits`."""
        self._sample_ids, self._sample_depth = ids, depth

    def _meshes(self, desc: dict, scene: Scene, first: Frame):
        """Every mesh of ``scene`` into the scene dictionary ``desc``, posed as in ``first``,
        and the boxes of those that never move; returns (the ground's faces and vertices or
        None, {moving mesh: its vertices in ``first``})."""
        self.ids = {}
        ground, static_boxes, moving = None, [], {}
        for mesh, vertices in scene.vertices(first):
            ident = mesh_id(mesh.name)
            self.ids[mesh.name] = ident
            desc[ident] = self._mesh(ident, mesh.faces, vertices, mesh.colour)
            if mesh.name == "ground":
                ground = (mesh.faces, vertices)
            elif mesh.vertices is None:
                moving[mesh.name] = vertices
            else:
                parts = mesh_parts(mesh.faces, len(vertices))
                static_boxes.append(boxes_of(vertices, parts if parts.max() < STATIC_PARTS
                                             else None))
        #: the boxes of what never moves, and the meshes that are boxed anew every frame
        self._static_boxes, self._moving = static_boxes, list(moving)
        return ground, moving

    def _lighting(self, light) -> dict:
        """The scene dictionary's integrator (and emitters, for ``scalar_rgb``)."""
        if self.jit:
            from . import integrator
            if integrator.VARIANT != self.variant:
                raise MukadeError(f"the figure integrator was loaded for {integrator.VARIANT}; "
                                  "expected one JIT variant per process, not also "
                                  f"{self.variant}")
            return {"integrator": integrator.properties(light)}
        sun = np.asarray(light.sun_direction, dtype=np.float64)
        return {"integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1},
                "sun": {"type": "directional", "direction": (-sun).tolist(),
                        "irradiance": {"type": "rgb",
                                       "value": [math.pi * light.sun_strength] * 3}},
                "sky": {"type": "constant",
                        "radiance": {"type": "rgb", "value": [light.ambient_sky] * 3}}}

    def _flat_ground(self, ground):
        """The ground (its faces and vertices, or None) as a :class:`.integrator.GroundPlane`
        if it is a level rectangle (and the variant a JIT one), else None."""
        rectangle = level_rectangle(ground[1], ground[0]) if self.jit and ground else None
        if rectangle is None:
            return None
        from .integrator import GroundPlane
        faces, vertices = ground
        self._ground_vertices = np.ascontiguousarray(vertices, np.float32)
        shape = next(s for s in self.mi_scene.shapes() if s.id() == self.ids["ground"])
        return GroundPlane(shape, *rectangle, sun=self._sun)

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
        props["bsdf"] = mi.load_dict({"type": "diffuse", "reflectance": {"type": "rgb",
                                                                         "value": list(colour)}})
        return props

    def update(self, frame: Frame) -> None:
        """Move the meshes and the camera to ``frame``."""
        for name, v in frame.vertices.items():
            self.params[f"{self.ids[name]}.vertex_positions"] = self._float(
                np.ascontiguousarray(v, np.float32).ravel())
        self.params["sensor.to_world"] = self._transform(frame.camera, scalar=not self.jit)
        self._ground(self.sampling == "adaptive")
        self.params.update()
        self._enclose(frame.vertices, frame.camera)

    def _enclose(self, vertices: dict, camera: Camera) -> None:
        """Give the flat ground (if any) the boxes of everything else, the moving meshes
        posed with ``vertices`` (name -> (N, 3)), and the camera's eye."""
        if self.plane is not None and (self._static_boxes or self._moving):
            self.plane.enclose(*self.boxes(vertices), np.asarray(camera.origin, np.float64))

    def boxes(self, vertices: dict) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) corners, (K, 3) each, of boxes that hold every mesh but the ground:
        the parts of the static meshes (:data:`STATIC_PARTS`) and each moving mesh as posed
        with ``vertices`` (name -> (N, 3))."""
        boxes = self._static_boxes + [boxes_of(vertices[n]) for n in self._moving]
        return (np.concatenate([lo for lo, _ in boxes]),
                np.concatenate([hi for _, hi in boxes]))

    def _ground(self, analytic: bool) -> bool:
        """Put the flat ground's mesh in the BVH (``analytic`` False: a uniform render, the
        scene as it was) or take it out (True: the adaptive renderer meets the ground in closed
        form, :attr:`plane`); whether that changed anything (then ``params.update()``)."""
        analytic = analytic and self.plane is not None
        if analytic == self._ground_out:
            return False
        v = self._ground_vertices
        if analytic:
            # out of sight rather than collapsed: with the scene's bounds as large as with the
            # ground, Embree's builder splits as little as before (collapsed to a point, the
            # BVH build takes 2.5 times as long); the rays are cut short at the plane
            v = v - np.array([0.0, 0.0, OUT_OF_SIGHT], np.float32)
        self.params[f"{self.ids['ground']}.vertex_positions"] = self._float(
            np.ascontiguousarray(v).ravel())
        self._ground_out = analytic
        return True

    def intersect(self, ray, flags=None):
        """The nearest surface each of ``ray`` meets in the scene as posed now (the ground's
        closed form folded in while the ground is out of the BVH)."""
        flags = self.mi.RayFlags.All if flags is None else flags
        if self._ground_out:
            return self.plane.intersect(self.mi_scene, ray, flags)
        return self.mi_scene.ray_intersect(ray, flags, False)

    def render(self, seed: int, spp: int | None = None, sampling: str | None = None,
               criteria: Criteria = CRITERIA) -> np.ndarray:
        """(H, W, 3) float32 linear RGB, with ``spp`` samples (default: the renderer's) and
        ``sampling`` (default: the renderer's; ``scalar_rgb``: always uniform); an adaptive
        render refines where ``criteria`` say (:class:`.adaptive.Criteria`)."""
        image = self.image.but(spp, sampling).on(self.variant)
        spp, refine = image.spp, image.sampling == "adaptive"
        if self._ground(refine):
            self.params.update()
        if refine:
            if (spp, criteria) not in self._adaptive:
                self._adaptive[spp, criteria] = AdaptiveRender(
                    self.mi, self.mi_scene, image, criteria)
            adaptive = self.last_adaptive = self._adaptive[spp, criteria]
            adaptive.keep_samples(self._sample_ids, self._sample_depth)
            adaptive.ground = self.plane if self._ground_out else None
            pixels = adaptive.render(seed)
            self.stats = adaptive.stats
            self.hits = adaptive.hits if self._sample_ids is not None else None
            return pixels
        self.hits = None
        img = self.mi.render(self.mi_scene, seed=int(seed), spp=spp)
        n_pixels = self.width * self.height
        self.stats = FrameStats(n_pixels, n_pixels if spp > 1 else 0, n_pixels * spp)
        return np.array(img, dtype=np.float32, copy=True)
