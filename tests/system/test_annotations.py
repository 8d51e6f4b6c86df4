"""Ground truth for pose trackers (issue 23), checked on real runs: the keypoints' visibility
against the masks, the masks against the rendered frames' silhouettes, the trackers' own
readers (pycocotools, sleap-io for DeepLabCut and SLEAP) against the frames' records, and the
same run giving the same bytes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import placeless

from mukade.jobs.runner.cli import main
from mukade.render.images import read_image
from mukade.scene.keypoints import keypoint_names

#: pycocotools decodes masks through an interface numpy 2 deprecates
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

#: pure red and blue bodies (legs are darker, the same hue): the direct light is white, so a
#: model's pixels have no other channel, and the ground and its lines are near grey
ANNOTATED = ("job.duration=1.0", "body.segments=10", "render.width=480",
             "render.height=270", "render.spp=4", "models[0].colour=#ff0000",
             "models[1].colour=#0000ff", "camera.tilt_deg=35", "annotations.depth=true")


def annotate(job, out, llvm_variant, *extra):
    assert main(["run", str(job), "--out", str(out), "--variant", llvm_variant, "--annotate",
                 "-q", *extra]) == 0
    return out


@pytest.fixture(scope="module")
def annotated(module_job, tmp_path_factory, llvm_variant):
    job = module_job(*ANNOTATED)
    return annotate(job, tmp_path_factory.mktemp("annotated") / "out", llvm_variant)


def records(out):
    return [json.loads(p.read_text()) for p in sorted((out / "annotations").glob("frame_*.json"))]


def ids_image(out, kind, f):
    return (read_image(out / "masks" / f"{kind}_{f:05d}.png")[..., 0] * 65535.0 + 0.5
            ).astype(np.int64)


def test_every_frame_has_its_ground_truth(annotated):
    out = annotated
    recs = records(out)
    assert [r["frame"] for r in recs] == list(range(10))
    legend = json.loads((out / "annotations" / "legend.json").read_text())
    assert len(legend["parts"]) == 1 + 2 * 3 * 10
    for r in recs:
        assert [m["label"] for m in r["models"]] == ["A", "D"]
        for m in r["models"]:
            assert len(m["pixels"]) == len(m["visibility"]) == len(keypoint_names(10))
            assert np.array(m["stance"]).shape == (10, 2)
        assert np.array(r["camera"]["K"]).shape == (3, 3)
    depth = read_image(out / "depth" / "depth_00004.exr")
    assert depth.shape == (270, 480, 1) and depth.dtype == np.float32
    parts = ids_image(out, "part", 4)
    ground = parts == 0
    assert np.all(depth[~ground] > 0) and np.all(np.isfinite(depth[..., 0]))
    # the depth of a body pixel is its keypoints' camera z to within the body's size
    m = recs[4]["models"][0]
    z = np.array(m["camera"])[:, 2]
    inst = ids_image(out, "instance", 4)
    assert depth[inst == 1].min() > z.min() - 1.5 and depth[inst == 1].max() < z.max() + 1.5


def _on_part(out, recs):
    """For each keypoint on the picture, by kind (``tip``: the head, the tail and the feet, on
    their parts' outlines; ``inside``: joints and segments' centres), its flag, what its own
    ray found in front of it (-1 nothing) and whether the pixel it falls in shows its part."""
    legend = json.loads((out / "annotations" / "legend.json").read_text())
    ids = {(row["model"], row["part"]): row["id"] for row in legend["parts"][1:]}
    names = keypoint_names(10)
    rows = []
    for r in recs:
        parts = ids_image(out, "part", r["frame"])
        for m in r["models"]:
            for k, (xy, v, by) in enumerate(zip(m["pixels"], m["visibility"], m["hidden_by"])):
                if v == 0:
                    continue
                name = names[k]
                segment = "segment09" if name == "tail" else "segment00" if name == "head" \
                    else name[:9]
                own = set()
                if name.count("_") == 0 or name.endswith("L0"):
                    own.add(ids[(m["model"], segment)])
                if name.count("_"):
                    own.add(ids[(m["model"], "_".join(name.split("_")[:2]))])
                tip = name in ("head", "tail") or name.endswith("foot")
                rows.append(("tip" if tip else "inside", v, by,
                             parts[int(xy[1]), int(xy[0])] in own))
    return rows


def test_a_seen_keypoint_lies_on_its_part_and_a_hidden_one_does_not(annotated):
    rows = _on_part(annotated, records(annotated))
    seen = [on for _, v, _, on in rows if v == 2]
    # seen: nothing in front of it, and the picture shows its part where it lies
    assert len(seen) > 1000 and all(seen)
    # the keypoint's own ray and the frame's samples agree: where nothing lies in front of a
    # joint or a segment's centre, its pixel shows its part; a tip lies on its part's
    # outline, which a pixel's samples may miss (it is then hidden by nothing, -1)
    clear = [on for kind, _, by, on in rows if kind == "inside" and by == -1]
    assert len(clear) > 1000 and np.mean(clear) >= 0.99
    tips = [on for kind, _, by, on in rows if kind == "tip" and by == -1]
    assert len(tips) > 100 and np.mean(tips) >= 0.8
    # hidden by another part: its pixel shows something else
    hidden = [on for _, v, by, on in rows if by >= 0]
    assert len(hidden) > 100 and np.mean(hidden) <= 0.05
    assert all(v == 1 for _, v, by, _ in rows if by >= 0)


def test_the_masks_are_the_frames_silhouettes(annotated):
    out = annotated
    for f in (0, 5, 9):
        rgb = read_image(out / "frames" / f"frame_{f:05d}.png")
        inst = ids_image(out, "instance", f).astype(int)
        # a pixel tinted by a model: its channel above the others by 2 levels (the ground is
        # greener than red or blue, the lines white)
        red = rgb[..., 0] > np.maximum(rgb[..., 1], rgb[..., 2]) + 2 / 255
        blue = rgb[..., 2] > np.maximum(rgb[..., 0], rgb[..., 1]) + 2 / 255
        drawn = np.where(red, 1, np.where(blue, 2, 0))
        # a pixel is in a model's mask where any of the frame's samples saw the model: away
        # from an outline (the mask the same in a pixel's 3 x 3) the frame and the mask agree
        # everywhere; on it, a sample that grazed a model may tint a pixel by less than that
        pad = np.pad(inst, 1, mode="edge")
        flat = np.all([pad[1 + dy:1 + dy + inst.shape[0], 1 + dx:1 + dx + inst.shape[1]] == inst
                       for dy in (-1, 0, 1) for dx in (-1, 0, 1)], axis=0)
        assert np.mean(drawn[flat] == inst[flat]) >= 0.999
        assert np.mean(drawn == inst) >= 0.99
        assert (inst == 1).sum() > 500 and (inst == 2).sum() > 500


def test_coco_loads_with_pycocotools(annotated):
    from pycocotools import mask as coco_mask
    from pycocotools.coco import COCO
    out = annotated
    coco = COCO(str(out / "annotations" / "coco.json"))
    assert len(coco.getImgIds()) == 10 and len(coco.getAnnIds()) == 20
    (cat,) = coco.loadCats(coco.getCatIds())
    assert len(cat["keypoints"]) == len(keypoint_names(10)) == 2 + 9 * 10
    assert len(cat["skeleton"]) == len(cat["keypoints"]) - 1
    recs = records(out)
    for ann in coco.loadAnns(coco.getAnnIds()):
        img = coco.loadImgs(ann["image_id"])[0]
        f = img["frame"]
        assert img["file_name"] == f"frames/frame_{f:05d}.png"
        assert (out / img["file_name"]).is_file()
        m = recs[f]["models"][ann["track_id"]]
        kp = np.array(ann["keypoints"]).reshape(-1, 3)
        assert np.array_equal(kp[:, 2], m["visibility"])
        on = kp[:, 2] > 0
        assert np.allclose(kp[on, :2], np.array(m["pixels"])[on], atol=1e-9)
        assert ann["num_keypoints"] == on.sum()
        mask = coco.annToMask(ann).astype(bool)
        assert np.array_equal(mask, ids_image(out, "instance", f) == ann["track_id"] + 1)
        assert ann["area"] == mask.sum() == coco_mask.area(ann["segmentation"])
        x, y, w, h = ann["bbox"]
        rows, cols = np.nonzero(mask)
        assert (x, y, x + w - 1, y + h - 1) == (cols.min(), rows.min(), cols.max(), rows.max())


def test_the_masks_have_a_preview_a_person_can_read(annotated):
    """masks/preview.png: the part masks of a few frames, 8-bit RGB, each part in a bright
    colour of its own over a dark background (the 16-bit masks look black in a viewer)."""
    preview = read_image(annotated / "masks" / "preview.png")
    assert preview.shape[2] == 3
    pixels = (preview.reshape(-1, 3) * 255 + 0.5).astype(int)
    colours = {tuple(p) for p in pixels}
    assert len(colours) > 30                                  # many parts, many colours
    dark = np.all(pixels == 48, axis=1).mean()
    assert 0.2 < dark < 0.99                                  # the ground, and the models on it


def _evaluate(gt, detections) -> float:
    """COCOeval's keypoint AP of ``detections`` against ``gt``, category by category with
    each one's own OKS sigmas (the set-up docs/annotations.md gives); the mean over them."""
    import contextlib
    import io

    from pycocotools.cocoeval import COCOeval
    dt = gt.loadRes(detections)
    aps = []
    for cat in gt.loadCats(gt.getCatIds()):
        with contextlib.redirect_stdout(io.StringIO()):
            e = COCOeval(gt, dt, "keypoints")
            e.params.catIds = [cat["id"]]
            e.params.kpt_oks_sigmas = np.array(cat["sigmas"])
            e.evaluate()
            e.accumulate()
            e.summarize()
        aps.append(e.stats[0])
    return float(np.mean(aps))


def test_cocoeval_scores_the_ground_truth_one_and_jittered_points_less(annotated):
    """COCOeval runs on the file as written: AP 1.0 for the ground truth against itself,
    below 1 with every keypoint moved 10 px; the sigmas come from each part's size, the flip
    pairs swap left and right, the image root and the pixel convention are stated."""
    from pycocotools.coco import COCO
    coco_file = annotated / "annotations" / "coco.json"
    gt = COCO(str(coco_file))
    (cat,) = gt.loadCats(gt.getCatIds())
    names = cat["keypoints"]
    assert len(cat["sigmas"]) == len(names) and all(0 < s < 0.1 for s in cat["sigmas"])
    assert cat["sigmas"][names.index("segment03")] > cat["sigmas"][
        names.index("segment03_left_foot")]                   # a foot is smaller than a body
    for a, b in cat["flip_pairs"]:
        assert names[a].replace("_left_", "_right_") == names[b]
    assert len(cat["flip_pairs"]) == 10 * 4
    info = json.loads(coco_file.read_text())["info"]
    image = gt.loadImgs(gt.getImgIds()[0])[0]
    assert (coco_file.parent / info["image_root"] / image["file_name"]).is_file()
    assert "top left corner" in info["pixels"]
    same = [{**ann, "score": 1.0} for ann in gt.loadAnns(gt.getAnnIds())]
    assert _evaluate(gt, same) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    moved = []
    for ann in same:
        kp = np.array(ann["keypoints"], dtype=np.float64).reshape(-1, 3)
        angle = rng.uniform(0, 2 * np.pi, len(kp))
        kp[:, 0] += 10 * np.cos(angle)
        kp[:, 1] += 10 * np.sin(angle)
        moved.append({**ann, "keypoints": kp.ravel().tolist()})
    assert _evaluate(gt, moved) < 0.9


def _seen_points(recs):
    return {(r["frame"], m["label"]): np.where(np.array(m["visibility"])[:, None] == 2,
                                               np.array(m["pixels"]), np.nan)
            for r in recs for m in r["models"]}


def test_deeplabcut_and_sleap_give_back_the_coordinates(annotated):
    import sleap_io as sio
    out = annotated
    expected = _seen_points(records(out))
    dlc = sio.load_dlc_project(out / "dlc" / "config.yaml")
    import yaml
    config = yaml.safe_load((out / "dlc" / "config.yaml").read_text())
    assert config["Task"] == "Tiny"                 # DeepLabCut names folders after it
    slp = sio.load_slp(str(out / "annotations" / "labels.slp"), open_videos=False)
    pairs = {frozenset(n.name for n in s.nodes) for s in slp.skeletons[0].symmetries}
    assert len(pairs) == 10 * 4 and frozenset({"segment04_left_L2", "segment04_right_L2"}) in pairs
    for labels in (dlc, slp):
        assert len(labels.labeled_frames) == 10
        assert len(labels.skeletons[0].nodes) == len(keypoint_names(10))
        got = 0
        order = [keypoint_names(10).index(n) for n in labels.skeletons[0].node_names]
        for lf in labels.labeled_frames:
            for inst in lf.instances:
                want = expected[(lf.frame_idx, inst.track.name)][order]
                pts = inst.numpy()
                assert np.array_equal(np.isnan(pts), np.isnan(want))
                assert np.nanmax(np.abs(pts - want)) < 0.01
                got += 1
        assert got == 20
    assert len(slp.skeletons[0].edges) == len(keypoint_names(10)) - 1
    assert {e.source.name for e in dlc.skeletons[0].edges} >= {"head", "segment00"}


#: the keys of DeepLabCut 3.0.2's project config (its ProjectConfig's fields): its read_config
#: refuses a file with any other ("Extra inputs are not permitted")
DLC3_CONFIG_KEYS = {
    "SuperAnimalConversionTables", "Task", "TrainingFraction", "alphavalue", "batch_size",
    "bodyparts", "colormap", "config_version", "corner2move2", "croppedtraining", "cropping",
    "date", "default_augmenter", "default_net_type", "default_track_method",
    "detector_batch_size", "detector_snapshotindex", "dotsize", "engine", "identity",
    "individuals", "iteration", "move2corner", "multianimalbodyparts", "multianimalproject",
    "numframes2pick", "pcutoff", "pose_config_path", "project_path", "resnet", "scorer",
    "skeleton", "skeleton_color", "snapshotindex", "start", "stop", "uniquebodyparts",
    "video_sets", "x1", "x2", "y1", "y2"}


def test_the_deeplabcut_project_trains_as_written(annotated):
    """The labels' .h5 is what DeepLabCut's training reads (pandas' table with DeepLabCut's
    four-level header), the CSV's numbers; the config is one that DeepLabCut 3's read_config
    leaves alone (its engine set, project_path the config's own resolved folder, no key it
    does not know), and paf_graph="config" makes of its skeleton a tree over every part."""
    import pandas as pd
    import yaml
    out = annotated / "dlc"
    labels = out / "labeled-data" / "video"
    table = pd.read_hdf(labels / "CollectedData_mukade.h5", "df_with_missing")
    assert table.columns.names == ["scorer", "individuals", "bodyparts", "coords"]
    assert table.shape == (10, 2 * len(keypoint_names(10)) * 2)
    assert set(table.columns.get_level_values("individuals")) == {"A", "D"}
    assert table.index[0] == ("labeled-data", "video", "frame_00000.png")
    csv = pd.read_csv(labels / "CollectedData_mukade.csv", header=[0, 1, 2, 3],
                      index_col=[0, 1, 2])
    assert np.array_equal(table.to_numpy(), csv.to_numpy(), equal_nan=True)
    assert np.isfinite(table.to_numpy()).mean() > 0.3
    for image in table.index.get_level_values(2):
        assert (labels / image).is_file()
    config_file = out / "config.yaml"
    config = yaml.safe_load(config_file.read_text())
    assert config["engine"] == "pytorch"
    assert config["project_path"] == str(config_file.parent.resolve())
    assert set(config) <= DLC3_CONFIG_KEYS
    # paf_graph="config": DeepLabCut's graph is the skeleton's edges as index pairs, here a
    # tree over every body part (n - 1 edges that reach them all)
    parts = config["multianimalbodyparts"]
    graph = [sorted((parts.index(a), parts.index(b))) for a, b in config["skeleton"]]
    assert len(graph) == len(parts) - 1
    reached, frontier = {0}, [0]
    while frontier:
        k = frontier.pop()
        for a, b in graph:
            for x, y in ((a, b), (b, a)):
                if x == k and y not in reached:
                    reached.add(y)
                    frontier.append(y)
    assert reached == set(range(len(parts)))


def test_the_same_run_gives_the_same_bytes(annotated, module_job, tmp_path, llvm_variant):
    again = annotate(module_job(*ANNOTATED), tmp_path / "again", llvm_variant)
    names = [p.relative_to(annotated).as_posix() for folder in
             ("annotations", "masks", "depth", "dlc") for p in (annotated / folder).rglob("*")
             if p.is_file()]
    assert len(names) > 4 * 10
    for name in names:
        assert placeless(name, (again / name).read_bytes()) == \
            placeless(name, (annotated / name).read_bytes()), name
    assert f"project_path: {(again / 'dlc').resolve()}\n" in \
        (again / "dlc" / "config.yaml").read_text()


def test_annotations_need_clean_kept_frames(tiny_job, capsys):
    job = tiny_job("annotations.enabled=true")
    assert main(["validate", str(job)]) != 0
    assert "render.labels" in capsys.readouterr().err
    job = tiny_job("annotations.enabled=true", "render.labels=false", "render.frames=false")
    assert main(["validate", str(job)]) != 0
    assert "render.frames" in capsys.readouterr().err


DATASET = ("job.duration=0.5", "render.width=160", "render.height=90", "render.labels=false",
           "stills.times=[]", "stills.contact_sheet=0")


def _dataset_job(module_job, clips=2):
    import tomllib

    import tomli_w
    path = module_job(*DATASET, name="dataset.toml")
    raw = tomllib.loads(path.read_text())
    raw.pop("models")
    raw["dataset"] = {"clips": clips, "seed": 11, "models": [1, 2], "segments": [5, 8],
                      "rough": 0.5}
    path.write_bytes(tomli_w.dumps(raw).encode())
    return path


def test_a_dataset_is_the_same_for_the_same_seed_and_resumes(module_job, tmp_path,
                                                             llvm_variant):
    job = _dataset_job(module_job)
    first, second = tmp_path / "first", tmp_path / "second"
    for out in (first, second):
        assert main(["run", str(job), "--out", str(out), "--variant", llvm_variant, "-q"]) == 0
    card = json.loads((first / "dataset.json").read_text())
    assert card["clips"] == 2 and "kept" not in card
    assert json.loads((first / "manifest.json").read_text())["dataset"]["kept"] == 0
    clips = sorted(p.name for p in (first / "clips").iterdir())
    assert clips == ["clip_0000", "clip_0001"]
    models = 0
    for clip in clips:
        coco = json.loads((first / "clips" / clip / "annotations" / "coco.json").read_text())
        assert len(coco["images"]) == 5
        models += len(json.loads((first / "clips" / clip / "annotations" / "frame_00000.json"
                                  ).read_text())["models"])
        for p in (first / "clips" / clip).rglob("*"):
            rel = p.relative_to(first)
            if p.is_file() and ".mukade" not in rel.parts and p.name != "manifest.json":
                assert placeless(rel.as_posix(), (second / rel).read_bytes()) == \
                    placeless(rel.as_posix(), p.read_bytes()), rel
    assert card["totals"]["images"] == 10 and card["totals"]["annotations"] == 5 * models
    assert card["drawn"]["models in a clip"]["count"] == 2
    assert "A dataset of 2 clips" in (first / "dataset.md").read_text()
    page = (first / "index.html").read_text()
    assert "A dataset of 2 clips" in page
    for clip in clips:
        assert f'href="clips/{clip}/index.html"' in page
    # a run again keeps the finished clips; one clip removed is made again
    import shutil
    shutil.rmtree(second / "clips" / "clip_0001")
    assert main(["run", str(job), "--out", str(second), "--variant", llvm_variant, "-q"]) == 0
    assert json.loads((second / "manifest.json").read_text())["dataset"]["kept"] == 1
    assert (second / "dataset.json").read_bytes() == (first / "dataset.json").read_bytes()
    assert (second / "clips" / "clip_0001" / "annotations" / "coco.json").read_bytes() == \
        (first / "clips" / "clip_0001" / "annotations" / "coco.json").read_bytes()


def test_a_body_too_long_for_sleap_is_refused_up_front(tiny_job, capsys):
    job = tiny_job("annotations.enabled=true", "render.labels=false", "body.segments=60")
    assert main(["validate", str(job)]) != 0
    assert "annotations.sleap" in capsys.readouterr().err
    job = tiny_job("annotations.enabled=true", "render.labels=false", "body.segments=60",
                   "annotations.sleap=false")
    assert main(["validate", str(job)]) == 0


def test_a_reduced_keypoint_set_in_every_trackers_file(module_job, tmp_path, llvm_variant):
    """annotations.keypoints = "reduced": the head, the tail, every 3rd segment's centre (and
    the last's) and their feet, in COCO (with its sigmas, flip pairs and skeleton), DeepLabCut
    and SLEAP alike; COCOeval still scores the ground truth 1.0; the frames' records keep all."""
    import sleap_io as sio
    from pycocotools.coco import COCO
    out = annotate(module_job(*ANNOTATED[:5], name="reduced.toml"), tmp_path / "out",
                   llvm_variant, "--set", 'annotations.keypoints="reduced"')
    want = ["head", "tail", "segment00", "segment03", "segment06", "segment09"]
    want += [f"segment{i:02d}_{s}_foot" for i in (0, 3, 6, 9) for s in ("left", "right")]
    gt = COCO(str(out / "annotations" / "coco.json"))
    (cat,) = gt.loadCats(gt.getCatIds())
    assert cat["keypoints"] == want and len(cat["sigmas"]) == len(want)
    assert len(cat["skeleton"]) == len(want) - 1 and len(cat["flip_pairs"]) == 4
    assert all(len(a["keypoints"]) == 3 * len(want) for a in gt.loadAnns(gt.getAnnIds()))
    same = [{**a, "score": 1.0} for a in gt.loadAnns(gt.getAnnIds())]
    assert _evaluate(gt, same) == pytest.approx(1.0)
    slp = sio.load_slp(str(out / "annotations" / "labels.slp"), open_videos=False)
    assert slp.skeletons[0].node_names == want and len(slp.skeletons[0].symmetries) == 4
    dlc = sio.load_dlc_project(out / "dlc" / "config.yaml")
    assert sorted(dlc.skeletons[0].node_names) == sorted(want)     # its own order
    assert len(records(out)[0]["models"][0]["pixels"]) == len(keypoint_names(10))


def test_the_sleap_labels_open_from_any_folder(annotated, tmp_path, monkeypatch):
    """A small run's SLEAP labels carry their frames (annotations.sleap_frames = "auto"):
    sleap-io opens them from another folder, each frame the run's own, and no byte of the
    file names the folder it was written in."""
    import sleap_io as sio
    monkeypatch.chdir(tmp_path)
    path = annotated / "annotations" / "labels.slp"
    labels = sio.load_slp(str(path))
    assert len(labels.labeled_frames) == 10
    first = labels.labeled_frames[0]
    frame = read_image(annotated / "frames" / f"frame_{first.frame_idx:05d}.png")[..., :3]
    got = np.asarray(labels.video[first.frame_idx])[..., :3]
    assert np.array_equal(got, (frame * 255 + 0.5).astype(np.uint8))
    assert str(annotated).encode() not in path.read_bytes()
