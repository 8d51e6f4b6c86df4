"""The flat ground met in closed form by the adaptive renderer (issue 24): found only where
the ground mesh is a level rectangle, the mesh put back for a uniform render (its bits as
before), and a sloped ground left to the BVH."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import build

from mukade.render.image import ImageSpec
from mukade.render.renderer import level_rectangle, mesh_parts
from mukade.scene.ground import Track, ground_mesh

W, H, SPP = 160, 90, 4


def test_a_level_rectangle_is_found_and_nothing_else():
    track = Track.covering(np.array([0.0, 2.0]), 2.0, 60.0)
    vertices, faces = ground_mesh(track)
    z, x0, x1, y0, y1 = level_rectangle(vertices, faces)
    assert z == 0.0
    assert (x0, x1, y0, y1) == (vertices[:, 0].min(), vertices[:, 0].max(),
                                vertices[:, 1].min(), vertices[:, 1].max())
    tilted = vertices.copy()
    tilted[2, 2] = 0.01
    assert level_rectangle(tilted, faces) is None
    assert level_rectangle(vertices, faces[:1]) is None          # half of it: a triangle


def pipeline_of(llvm_variant, sampling, **ground):
    """The tests' tiny run (on a ground of ``ground``'s settings)."""
    world = build.ground(**ground) if ground else build.TRACK
    return build.pipeline(build.trajectory("tiny", world=world), llvm_variant,
                          ImageSpec(W, H, SPP, sampling))


def test_the_uniform_render_meets_the_mesh_as_before(llvm_variant):
    mixed = pipeline_of(llvm_variant, "adaptive")
    assert mixed.renderer.plane is not None
    mixed.linear(5)
    assert mixed.renderer._ground_out                      # out of the BVH while adaptive
    uniform = mixed.linear(5, sampling="uniform")
    assert not mixed.renderer._ground_out
    alone = pipeline_of(llvm_variant, "uniform")
    assert np.array_equal(uniform, alone.linear(5))
    # and back: the adaptive frame is the same as before the uniform one
    assert np.array_equal(mixed.linear(5), mixed.linear(5, sampling="adaptive"))


def test_a_sloped_ground_stays_a_mesh(llvm_variant):
    pipeline = pipeline_of(llvm_variant, "adaptive", kind="slope", angle_deg=5.0)
    assert pipeline.renderer.plane is None
    image = pipeline.linear(5)
    assert not pipeline.renderer._ground_out
    assert np.isfinite(image).all() and image.mean() > 0.05


def test_the_lines_are_boxed_line_by_line_and_the_centipedes_mesh_by_mesh(llvm_variant):
    pipeline = pipeline_of(llvm_variant, "adaptive")
    r, scene = pipeline.renderer, pipeline.scene
    frame = scene.frame(7)
    lines = next(m for m in scene.meshes if m.name == "lines")
    moving = [m for m in scene.meshes if m.vertices is None]
    assert mesh_parts(lines.faces, len(lines.vertices)).max() + 1 == len(lines.faces) // 2
    lower, upper = r.boxes(frame.vertices)
    assert len(lower) == len(upper) == len(lines.faces) // 2 + len(moving)
    r.update(frame)
    assert len(r.plane.seen) == len(r.plane.sunlit) == len(lower)
    for mesh, vertices in scene.vertices(frame):
        if mesh.name == "ground":
            continue
        inside = ((vertices[:, None] >= lower) & (vertices[:, None] <= upper)).all(axis=2)
        assert inside.any(axis=1).all(), mesh.name          # every vertex in some box


def test_the_rays_the_boxes_rule_out_meet_nothing_else(llvm_variant):
    """The boxes only spare Embree work: frames, and what each pixel's first ray meets (the
    annotations' rays), are the same bits with them and without them; and they do spare it,
    most of a frame's camera rays and shadow rays."""
    pipeline = pipeline_of(llvm_variant, "adaptive")
    r = pipeline.renderer
    mi, dr = r.mi, r.dr
    frames = (0, 5, len(pipeline.scene.cameras) - 1)
    pipeline.linear(5)
    adaptive = r.last_adaptive
    pixel = dr.arange(mi.UInt32, W * H)

    def first_rays(f):
        return adaptive._ray(pixel, pixel * adaptive.spp, mi.UInt32(f))[0]

    ray = first_rays(5)
    p = ray((r.plane.z - ray.o.z) / ray.d.z)
    assert dr.count(r.plane.seen_from_eye(ray, p))[0] < 0.5 * W * H
    up = mi.Ray3f(p + 1e-3 * mi.Vector3f(0, 0, 1), mi.Vector3f(*map(float, r.plane.sun)))
    assert dr.count(r.plane.towards_sun(up))[0] < 0.5 * W * H

    def production():
        images, shapes = [], []
        for f in frames:
            images.append(pipeline.linear(f))
            si = r.plane.intersect(r.mi_scene, first_rays(f), from_eye=True)
            shapes.append((dr.reinterpret_array(mi.UInt32, si.shape).numpy(), si.t.numpy()))
        return images, shapes

    with_boxes = production()
    r.plane.enclose = lambda *args: None
    r.plane.seen, r.plane.sunlit = [], []
    without = production()
    for a, b in zip(with_boxes[0], without[0]):
        assert np.array_equal(a, b)
    for (shape_a, t_a), (shape_b, t_b) in zip(with_boxes[1], without[1]):
        assert np.array_equal(shape_a, shape_b) and np.array_equal(t_a, t_b)


def segment_meets_boxes(o, d, maxt, lower, upper):
    """float64: does each segment o + t d, 0 <= t <= maxt, meet one of the boxes?"""
    meets = np.zeros(len(o), bool)
    for lo, hi in zip(lower, upper):
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (lo - o) / d, (hi - o) / d
        inside = (o >= lo) & (o <= hi)
        t0 = np.where(d == 0, np.where(inside, -np.inf, np.inf), t0)
        t1 = np.where(d == 0, np.inf, t1)
        near = np.minimum(t0, t1).max(axis=1)
        far = np.maximum(t0, t1).min(axis=1)
        meets |= (near <= far) & (far >= 0) & (near <= maxt)
    return meets


@pytest.mark.parametrize("eye_z", [6.0, 1.2])        # above every box; below some of them
def test_no_ray_that_meets_a_box_is_ruled_out(llvm_variant, eye_z):
    """Random boxes over a ground plane, random camera rays from an eye (starting a little
    way along their lines, as Mitsuba's near clip has them) and random shadow rays towards a
    sun: every ray whose segment meets a box (float64, exactly the box) is traced, and most
    of those that meet none are not."""
    from mukade.render.backend import load_mitsuba
    mi = load_mitsuba(llvm_variant)
    import drjit as dr

    from mukade.render.integrator import GroundPlane
    rng = np.random.default_rng(3)
    n, k = 40000, 8
    lower = np.column_stack([rng.uniform(-4, 3, (k, 2)), rng.uniform(0.0, 1.0, k)])
    upper = lower + rng.uniform(0.02, 1.0, (k, 3))
    sun = np.array([0.3, -0.4, 0.8]) / np.linalg.norm([0.3, -0.4, 0.8])
    plane = GroundPlane(mi.load_dict({"type": "rectangle"}), 0.0, -50, 50, -50, 50, sun=sun)
    eye = np.array([0.5, -6.0, eye_z])
    plane.enclose(lower, upper, eye)
    assert plane.above == (eye_z < upper[:, 2].max())
    target = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-0.5, 2.5, n)])
    d = target - eye
    d[: n // 10, 2] = 0.0                                          # level with the eye
    d = (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)
    o = (eye + 0.01 * d).astype(np.float32)
    ray = mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T))
    p = ray((plane.z - ray.o.z) / ray.d.z)
    traced = plane.seen_from_eye(ray, p).numpy()
    o64, d64 = o.astype(np.float64), d.astype(np.float64)
    with np.errstate(divide="ignore"):
        to_ground = np.where(d64[:, 2] < 0, (plane.z - o64[:, 2]) / d64[:, 2], np.inf)
    meets = segment_meets_boxes(o64, d64, to_ground, lower, upper)
    assert meets.sum() > 1000 and not (meets & ~traced).any()
    if not plane.above:               # else every ray down may meet the box over the eye
        assert (traced & ~meets).sum() < 0.5 * (~meets).sum()
    # shadow rays, from points on the ground and above it
    start = np.column_stack([rng.uniform(-5, 4, (n, 2)), rng.choice([0.0, 0.3, 1.2], n)])
    start = start.astype(np.float32)
    toward = np.broadcast_to(sun.astype(np.float32), start.shape)
    shadow = mi.Ray3f(mi.Point3f(*start.T), mi.Vector3f(*np.ascontiguousarray(toward).T))
    traced = plane.towards_sun(shadow).numpy()
    meets = segment_meets_boxes(start.astype(np.float64), np.asarray(toward, np.float64),
                                np.full(n, np.inf), lower, upper)
    assert meets.sum() > 1000 and not (meets & ~traced).any()
    assert (traced & ~meets).sum() < 0.5 * (~meets).sum()
    assert dr.width(p) == n
