"""Rendered pictures: reference thumbnails, and checks that catch a wrong picture even where a
reference drifts (lines where the camera puts them, lane colours, travel downwards, labels)."""

from pathlib import Path

import numpy as np
import pytest
from helpers import DATA, build

from mukade.render.image import ImageSpec
from mukade.render.images import read_image, write_image
from mukade.scene.ground import LINE_WIDTH, START_WIDTH
from mukade.scene.style import to_srgb8

pytestmark = pytest.mark.slow                # every test here renders

THUMBS = DATA / "thumbnails"
THUMB_W, THUMB_H, THUMB_SPP = 160, 90, 4
#: (job, frames): t = 0, 5 and 10 s of the paper's verification runs
REFERENCES = [("verification1", (0, 150, 300)), ("verification2", (150,))]
#: per channel, sRGB in [0, 1] (idiff-style). A mean error of 0.01 catches a model moved by a
#: pixel or recoloured (its body alone covers a few percent of the picture); the max error
#: (or under 0.5 % of the values over 0.1) lets an edge pixel fall to the other side, as
#: another CPU's LLVM code or numpy's rounding of the poses may make it
MEAN_ERROR, MAX_ERROR = 0.01, 0.35


W, H = 640, 360


@pytest.fixture(scope="module")
def v1_small(llvm_variant):
    """Verification 1 at 640x360, camera fixed over the whole stretch, 4 spp."""
    traj = build.trajectory("verification1")
    pipeline = build.pipeline(traj, llvm_variant, ImageSpec(W, H, 4), threads=None,
                              camera_mode="fixed")
    return traj, pipeline.scene, pipeline


def keep_mismatch(folder: Path, name: str, image: np.ndarray, ref: Path) -> Path:
    """Write the rendered image, the reference and their difference (x4) for a look."""
    folder.mkdir(parents=True, exist_ok=True)
    want = (read_image(ref)[..., :3] * 255.0 + 0.5).astype(np.uint8)
    write_image(folder / f"{name}_rendered.png", image)
    write_image(folder / f"{name}_reference.png", want)
    diff = np.clip(np.abs(image.astype(int) - want.astype(int)) * 4, 0, 255).astype(np.uint8)
    write_image(folder / f"{name}_difference.png", diff)
    return folder


@pytest.mark.reference
@pytest.mark.parametrize("sampling", ["adaptive", "uniform"])
@pytest.mark.parametrize("name, frames", REFERENCES)
def test_reference_thumbnails(name, frames, sampling, llvm_variant, regen_thumbnails, tmp_path):
    """Reference (a pixel metric): thumbnails of the paper runs against the stored PNGs in
    tests/data/thumbnails. The uniform references are those of the renderer before adaptive
    sampling."""
    import OpenImageIO as oiio
    traj = build.trajectory(name)
    image = ImageSpec(THUMB_W, THUMB_H, THUMB_SPP, sampling)
    # one thread: the same bits each time
    pipeline = build.pipeline(traj, llvm_variant, image, threads=1, first=frames[0])
    for f in frames:
        image = to_srgb8(pipeline.linear(f))
        ref = THUMBS / sampling / f"{name}_{f:05d}.png"
        if regen_thumbnails or not ref.exists():
            if not regen_thumbnails:
                pytest.fail(f"no reference {ref}; run pytest --regen-thumbnails")
            write_image(ref, image)
            continue
        got = oiio.ImageBuf(np.ascontiguousarray(image.astype(np.float32) / 255.0))
        want = oiio.ImageBuf(str(ref))
        cmp = oiio.ImageBufAlgo.compare(got, want, 0.1, 0.1)
        close = cmp.meanerror <= MEAN_ERROR and (
            cmp.maxerror <= MAX_ERROR or cmp.nfail < 0.005 * THUMB_W * THUMB_H * 3)
        if not close:
            where = keep_mismatch(tmp_path / "thumbnail-mismatch", f"{sampling}_{ref.stem}",
                                  image, ref)
            pytest.fail(f"{ref.name} differs from its reference: mean error "
                        f"{cmp.meanerror:.4f} (at most {MEAN_ERROR}), max {cmp.maxerror:.3f}, "
                        f"{cmp.nfail} values over 0.1; rendered, reference and difference "
                        f"images are in {where}")


def test_lines_appear_where_the_camera_projects_them(v1_small):
    traj, scene, pipeline = v1_small
    f = 150
    img = to_srgb8(pipeline.linear(f)).astype(float) / 255.0
    cam = scene.cameras[f]
    seen = 0
    x = scene.track.x_max - 0.3            # just inside the lines' left end (+x is image left)
    for y in scene.track.lines:
        half = (START_WIDTH if y == 0 else LINE_WIDTH) / 2
        (px, _), depth = cam.project(np.array([x, y, 0.0]))
        (_, near), _ = cam.project(np.array([x, y - half, 0.0]))
        (_, far), _ = cam.project(np.array([x, y + half, 0.0]))
        col = int(px)
        above, below = int(np.floor(min(near, far))) - 3, int(np.ceil(max(near, far))) + 3
        if depth <= 0 or not (0 <= above and below < H and 0 <= col < W):
            continue
        on = img[above + 2:below - 1, col].mean(axis=1).max()        # the line's rows
        off = img[[above, below], col].mean(axis=1).max()            # ground beside it
        assert on > 0.7 and on - off > 0.2, (y, on, off)
        seen += 1
    assert seen >= 4


def test_each_lane_shows_its_model_colour(v1_small):
    traj, scene, pipeline = v1_small
    f = 150
    img = pipeline.linear(f)
    cam = scene.cameras[f]
    for m in range(traj.models):
        colour = np.asarray(scene.colours[m])
        (px, py), _ = cam.project(traj.body_position[m, f, 3])     # a segment behind the head
        x, y = int(px), int(py)
        patch = img[max(y - 4, 0):y + 5, max(x - 4, 0):x + 5].reshape(-1, 3)
        chroma = patch / np.maximum(patch.sum(axis=1, keepdims=True), 1e-6)
        target = colour / colour.sum()
        best = np.linalg.norm(chroma - target, axis=1).min()
        others = [np.linalg.norm(chroma - c / np.sum(c), axis=1).min()
                  for i, c in enumerate(map(np.asarray, scene.colours[:traj.models])) if i != m]
        assert best < 0.05 and best < min(others), (m, best, others)


def test_moving_heads_are_lower_at_ten_seconds(v1_small):
    traj, scene, pipeline = v1_small
    rows = {}
    for f in (150, 300):
        img = pipeline.linear(f)
        for m in range(traj.models):
            colour = np.asarray(scene.colours[m])
            chroma = img / np.maximum(img.sum(axis=2, keepdims=True), 1e-6)
            mask = np.linalg.norm(chroma - colour / colour.sum(), axis=2) < 0.04
            (px, _), _ = scene.cameras[f].project(np.array([traj.lane_x[m], 0.0, 0.0]))
            lane = mask[:, max(int(px) - 25, 0):int(px) + 25]
            rows[f, m] = np.flatnonzero(lane.any(axis=1)).max()      # lowest coloured row
    for m in range(traj.models):
        assert rows[300, m] > rows[150, m] + 5, (m, rows[150, m], rows[300, m])


def test_labels_are_drawn(v1_small):
    traj, scene, pipeline = v1_small
    linear = pipeline.linear(150)
    raw = to_srgb8(linear)
    labelled = pipeline.display(150, linear)
    header = scene.overlay.header
    assert np.abs(labelled[:header].astype(int) - raw[:header]).mean() > 20    # shaded band
    white = (labelled[:header] > 230).all(axis=2)
    cam = scene.cameras[150]
    px, _ = cam.project(np.stack([traj.lane_x, np.full(traj.models, cam.target[1]),
                                  np.zeros(traj.models)], axis=-1))
    for x in px[:, 0]:
        assert white[:, max(int(x) - 10, 0):int(x) + 10].sum() > 10          # a label per lane
    bottom = (labelled[-20:, :60] > 230).all(axis=2)
    assert bottom.sum() > 10                                                  # the time


def test_scalar_fallback_renders_the_same_scene(scalar_variant, v1_small):
    traj, scene, _ = v1_small
    pipeline = build.pipeline(traj, scalar_variant, ImageSpec(96, 54, 4, "adaptive"),
                              threads=None, first=150, camera_mode="fixed")
    assert pipeline.renderer.sampling == "uniform"
    img = pipeline.linear(150)
    assert img.shape == (54, 96, 3) and np.isfinite(img).all()
    # the ground is dark, the lines bright, the sky (if any) light: a sane range of values
    assert 0.02 < img.mean() < 0.8


def test_the_integrator_reads_its_light_from_the_scene(llvm_variant):
    from dataclasses import replace

    from mukade.render.renderer import FrameRenderer
    from mukade.scene.frames import Scene, SceneSettings
    from mukade.scene.style import DEFAULT_LIGHT

    traj = build.trajectory("verification1", duration=1.0)

    def render(light):
        scene = Scene(traj, SceneSettings(width=64, height=36, light=light))
        frame = scene.frame(15)
        return FrameRenderer(llvm_variant, scene, frame, ImageSpec(64, 36, 1), threads=1).render(0)

    dark = render(replace(DEFAULT_LIGHT, sun_strength=0.0, ambient_sky=0.0, ambient_ground=0.0))
    assert dark.max() == 0.0                               # every pixel sees the ground
    lit = render(DEFAULT_LIGHT)
    ambient = render(replace(DEFAULT_LIGHT, sun_strength=0.0))
    assert lit.mean() > ambient.mean() > 0.0
    brighter = render(replace(DEFAULT_LIGHT, sun_strength=0.0, ambient_sky=0.8))
    # the ground faces up and sees only the sky term: twice the sky, twice as bright
    assert 1.8 * ambient.mean() < brighter.mean() <= 2.0 * ambient.mean() + 1e-6
