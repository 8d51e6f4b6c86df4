"""Adaptive anti-aliasing: Mitsuba's sample positions, refined pixels equal to the uniform
renderer's, edges refined, the same bits every time, and no kernel compiled per frame."""

import numpy as np
import pytest
from helpers import build

from mukade.render.adaptive import Criteria, stratified_position
from mukade.render.image import ImageSpec
from mukade.scene.ground import LINE_WIDTH, START_WIDTH
from mukade.scene.style import to_srgb8

W, H, SPP, FRAME = 320, 180, 9, 150
#: criteria that refine nothing: the picture of pass 1 alone
NOTHING = Criteria(shapes=False, shadows=False, normal_cos=None, depth_jump=None, grow=False)


@pytest.fixture(scope="module")
def v1(llvm_variant):
    traj = build.trajectory("verification1")
    pipeline = build.pipeline(traj, llvm_variant, ImageSpec(W, H, SPP, "adaptive"), threads=1)
    adaptive = pipeline.linear(FRAME)
    mask = pipeline.renderer.last_adaptive.refined_mask()
    return traj, pipeline, adaptive, mask


@pytest.mark.parametrize("spp, seed", [(4, 0), (9, 7), (16, 123456)])
def test_sample_positions_are_those_of_mitsubas_stratified_sampler(llvm_variant, spp, seed):
    import drjit as dr

    from mukade.render.backend import load_mitsuba
    mi = load_mitsuba(llvm_variant)
    n = 13 * 7 * spp
    sampler = mi.load_dict({"type": "stratified", "sample_count": spp})
    sampler.set_samples_per_wavefront(spp)
    sampler.seed(seed, n)
    want = sampler.next_2d()
    got = stratified_position(mi, dr, dr.arange(mi.UInt32, n), spp, mi.UInt32(seed))
    assert np.array_equal(got.x.numpy(), want.x.numpy())
    assert np.array_equal(got.y.numpy(), want.y.numpy())


def test_refined_pixels_equal_the_uniform_render_and_the_rest_hold_sample_zero(v1):
    traj, pipeline, adaptive, mask = v1
    assert 0.01 < mask.mean() < 0.4
    uniform = pipeline.linear(FRAME, sampling="uniform")
    # the same up to float rounding, but for the odd sample on a shadow's or a foot's edge on
    # the ground, which the adaptive renderer meets in closed form (the last bits differ)
    same = np.isclose(adaptive[mask], uniform[mask], rtol=1e-5, atol=1e-6).all(axis=1)
    assert same.mean() >= 0.999
    assert np.abs(adaptive[mask] - uniform[mask]).max() <= 1.0 / SPP
    renderer = pipeline.renderer
    alone = renderer.render(pipeline.seed + FRAME, SPP, "adaptive", NOTHING)
    assert not renderer.last_adaptive.refined_mask().any()
    assert np.array_equal(adaptive[~mask], alone[~mask])
    # sample 0 alone is the uniform render's first sample: far from its mean at edges only
    assert not np.allclose(alone[mask], uniform[mask], atol=0.01)


def test_what_a_pixel_needs_is_refined(v1):
    """Pixels where nine samples differ visibly from the first one are nearly all refined."""
    traj, pipeline, adaptive, mask = v1
    uniform = to_srgb8(pipeline.linear(FRAME, sampling="uniform")).astype(int)
    renderer = pipeline.renderer
    alone = to_srgb8(renderer.render(pipeline.seed + FRAME, SPP, "adaptive", NOTHING)
                     ).astype(int)
    unsettled = np.abs(uniform - alone).max(axis=2) > 8
    assert unsettled.sum() > 100
    assert mask[unsettled].mean() > 0.97
    # and the error left is small: a fraction of the uniform render's own noise
    left = np.abs(to_srgb8(adaptive).astype(int) - uniform)[~mask]
    assert left.mean() < 0.05 and np.percentile(left, 99.9) <= 8


def test_the_lines_and_the_feet_are_refined(v1):
    traj, pipeline, adaptive, mask = v1
    scene = pipeline.scene
    cam = scene.cameras[FRAME]
    edges = 0
    for y in scene.track.lines:
        half = (START_WIDTH if y == 0 else LINE_WIDTH) / 2
        for x in np.linspace(scene.track.x_min + 1, scene.track.x_max - 1, 15):
            for edge in (y - half, y + half):
                (px, py), depth = cam.project(np.array([x, edge, 0.0]))
                col, row = int(px), int(py)
                if depth > 0 and 1 <= col < W - 1 and 1 <= row < H - 1:
                    assert mask[row - 1:row + 2, col].any(), (y, x, edge)
                    edges += 1
    assert edges > 20
    feet = traj.foot_position[:, FRAME].reshape(-1, 3)
    (px, py), depth = cam.project(feet)[0].T, cam.project(feet)[1]
    inside = (depth > 0) & (px >= 0) & (px < W) & (py >= 0) & (py < H)
    assert inside.sum() > 50
    hits = mask[py[inside].astype(int), px[inside].astype(int)]
    assert hits.mean() > 0.9


def test_a_frame_has_the_same_bits_every_time_and_compiles_nothing_new(v1):
    """Determinism on this machine: a frame rendered twice has the same bits."""
    import drjit as dr
    traj, pipeline, adaptive, mask = v1
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        fractions = []
        for i, f in enumerate((40, 41, 220, 300)):
            pipeline.linear(f)
            fractions.append(pipeline.renderer.stats.refined)
            fresh = [h for h in dr.kernel_history() if h.get("type") == dr.KernelType.JIT
                     and not h.get("cache_hit")]
            if i >= 1:
                assert not fresh, f"frame {f} compiled {len(fresh)} kernels"
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert len(set(fractions)) > 1                  # the refined count did change
    assert np.array_equal(pipeline.linear(FRAME), adaptive)


def test_each_pair_compared_once_finds_what_eight_neighbours_find(v1):
    """The refinement asks each pair of neighbours once; the pixels it finds are those that
    comparing each pixel with all eight of its neighbours finds (numpy, borders clamped)."""
    from mukade.render.adaptive import NEIGHBOURS, AdaptiveRender
    renderer = v1[1].renderer
    mi = renderer.mi
    rng = np.random.default_rng(5)
    key = rng.integers(0, 3, (H, W)).astype(np.uint32)
    key[rng.random((H, W)) < 0.99] = 1                     # mostly one shape, some edges
    distance = rng.uniform(1.0, 1.02, (H, W)).astype(np.float32)
    distance[rng.random((H, W)) < 0.005] *= 2
    normal = np.zeros((H, W, 3), np.float32)
    normal[..., 2] = 1
    turned = rng.random((H, W)) < 0.005
    normal[turned] = (0.6, 0.0, 0.8)
    def padded(a):
        return np.pad(a, [(1, 1), (1, 1)] + [(0, 0)] * (a.ndim - 2), mode="edge")

    for crit in (Criteria(grow=False), Criteria()):
        adaptive = AdaptiveRender(mi, renderer.mi_scene, ImageSpec(W, H, SPP), crit)
        got = adaptive._unsettled(mi.UInt32(key.ravel()), mi.Float(distance.ravel()),
                                  mi.Vector3f(*normal.reshape(-1, 3).T))
        k, d, n = padded(key), padded(distance), padded(normal)
        want = np.zeros((H, W), bool)
        for dx, dy in NEIGHBOURS:
            kq, dq, nq = (a[1 + dy:1 + dy + H, 1 + dx:1 + dx + W] for a in (k, d, n))
            same = ((nq * normal).sum(axis=2) < crit.normal_cos) | (
                np.abs(dq - distance) > crit.depth_jump * np.minimum(dq, distance))
            want |= (kq != key) | ((key != 0) & same)
        if crit.grow:
            e = padded(want)
            want = want | e[:-2, 1:-1] | e[2:, 1:-1] | e[1:-1, :-2] | e[1:-1, 2:]
        assert 100 < want.sum() < want.size / 2
        assert np.array_equal(got, want), np.argwhere(got != want)[:5]
