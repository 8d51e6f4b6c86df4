"""A run's ground truth in the formats pose trackers read: COCO keypoints, a DeepLabCut
project and SLEAP labels, each a view of the frames' own records
(:mod:`mukade.render.annotate`: ``annotations/frame_NNNNN.json``).

The models of one body plan (their segment count) share a skeleton: a COCO category, a SLEAP
skeleton. DeepLabCut's multi-animal projects want one set of body parts for every animal,
and a SLEAP file holds few skeletons: both take the largest body plan's, and a smaller model
leaves the rest empty. Pixel
coordinates are continuous, (0, 0) the top left corner of the top left pixel. COCO keeps every
keypoint on the picture with its flag (2 seen, 1 hidden); DeepLabCut and SLEAP have no flag for
a hidden point, so they hold the seen ones only (a hidden one is left empty, NaN). Nothing here
holds a date or an absolute path, but DeepLabCut's ``config.yaml``: its ``project_path`` is the
project's folder, as DeepLabCut itself keeps it (its ``read_config`` rewrites the file where it
is another); every other byte is the same in any folder.
"""

from __future__ import annotations

import io
import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mukade.errors import MukadeError
from mukade.files import json_safe
from mukade.names import frame_path
from mukade.scene.keypoints import (
    flip_pairs,
    keypoint_names,
    keypoint_subset,
    segments_of,
    skeleton,
    subset_edges,
)

#: the scorer's name in DeepLabCut's files
SCORER = "mukade"
#: the folder under ``dlc/labeled-data/`` (DeepLabCut names it after the video's stem)
DLC_VIDEO = "video"
#: a DeepLabCut project's own files, under ``dlc/`` (its images are the run's frames): the
#: labels as DeepLabCut's training reads them (.h5, pandas' table under ``df_with_missing``)
#: and as its GUI and a person read them (.csv)
DLC_FILES = ("config.yaml", f"labeled-data/{DLC_VIDEO}/CollectedData_{SCORER}.h5",
             f"labeled-data/{DLC_VIDEO}/CollectedData_{SCORER}.csv")
#: the key of DeepLabCut's labels in their .h5
DLC_KEY = "df_with_missing"


def plans(records: list[dict]) -> list[int]:
    """The body plans (segment counts) of the run's models, in order of first appearance."""
    out: list[int] = []
    for model in records[0]["models"]:
        n = segments_of(len(model["visibility"]))
        if n not in out:
            out.append(n)
    return out


def annotated(model: dict) -> bool:
    """Whether a model's record on a frame makes an annotation (it is seen on the frame, or
    some keypoint of it falls on the picture)."""
    return model["area"] != 0 or bool(np.any(np.asarray(model["visibility"])))


def counts(records: list[dict]) -> dict[str, int]:
    """What a run's ground truth holds, as its COCO file does: images (frames), annotations
    (a model on a frame) and keypoints by COCO's flag (seen 2, hidden 1, off the picture 0)."""
    flags = np.concatenate([np.asarray(m["visibility"], dtype=np.int64) for rec in records
                            for m in rec["models"] if annotated(m)] or [np.zeros(0, np.int64)])
    return {"images": len(records),
            "annotations": sum(annotated(m) for rec in records for m in rec["models"]),
            "seen": int(np.count_nonzero(flags == 2)), "hidden": int(np.count_nonzero(flags == 1)),
            "outside": int(np.count_nonzero(flags == 0))}


#: how COCO's file names its images and places its pixels (its ``info``)
IMAGE_ROOT = ".."
PIXELS = ("continuous: (0, 0) is the top left corner of the top left pixel, pixel (i, j)'s "
          "centre is (i + 0.5, j + 0.5); tools that put pixel centres at integers (detectron2) "
          "read x - 0.5, y - 0.5")


def coco(records: list[dict], title: str, legend: dict, every: int | None = None) -> dict:
    """The run as a COCO keypoints dataset: an image per frame, an annotation per model seen
    on it (keypoints [x, y, v], box, area, RLE mask), a category per body plan with its
    skeleton, its per-keypoint OKS ``sigmas`` and its left/right ``flip_pairs`` (0-based
    keypoint indices), from the run's ``legend`` (:func:`mukade.render.annotate.truth_legend`).
    ``file_name`` is relative to the run's folder, the file's ``info.image_root``. With
    ``every``, the keypoints are the reduced set
    (:func:`mukade.scene.keypoints.keypoint_subset`)."""
    cats = plans(records)
    keep = {n: keypoint_subset(n, every) for n in cats}
    categories = [{"id": i + 1, "name": f"myriapod_{n}_segments", "supercategory": "myriapod",
                   "keypoints": [keypoint_names(n)[k] for k in keep[n]],
                   "skeleton": [[a + 1, b + 1] for a, b in subset_edges(n, every, skeleton(n))],
                   "sigmas": [legend["sigmas"][str(n)][k] for k in keep[n]],
                   "flip_pairs": [list(p) for p in subset_edges(n, every, flip_pairs(n))]}
                  for i, n in enumerate(cats)]
    images, annotations = [], []
    for rec in records:
        image_id = rec["frame"] + 1
        images.append({"id": image_id, "file_name": frame_path(rec["frame"]),
                       "width": rec["width"], "height": rec["height"], "frame": rec["frame"],
                       "time_s": rec["time_s"]})
        for model in rec["models"]:
            if not annotated(model):
                continue
            n = segments_of(len(model["visibility"]))
            v = np.asarray(model["visibility"])[keep[n]]
            xy = np.array(model["pixels"], dtype=np.float64)[keep[n]]
            flat = np.column_stack([np.where(v[:, None] > 0, xy, 0.0), v]).ravel()
            annotations.append({
                "id": len(annotations) + 1, "image_id": image_id,
                "category_id": cats.index(n) + 1,
                "keypoints": [float(x) if i % 3 < 2 else int(x) for i, x in enumerate(flat)],
                "num_keypoints": int(np.count_nonzero(v)),
                "bbox": model["bbox"] or [0, 0, 0, 0], "area": model["area"],
                "segmentation": model["segmentation"] or {"size": [rec["height"],
                                                                   rec["width"]],
                                                          "counts": ""},
                "iscrowd": 0, "track_id": model["model"], "label": model["label"]})
    return {"info": {"description": title, "version": "1.0", "contributor": "mukade",
                     "image_root": IMAGE_ROOT, "pixels": PIXELS,
                     "evaluate": "COCOeval per category, with params.catIds = [id] and "
                                 "params.kpt_oks_sigmas = numpy.array(category['sigmas'])"},
            "licenses": [], "images": images, "annotations": annotations,
            "categories": categories}


def coco_bytes(records: list[dict], title: str, legend: dict, every: int | None = None
               ) -> bytes:
    return (json.dumps(coco(records, title, legend, every), separators=(",", ":"))
            + "\n").encode()


def _seen(model: dict) -> np.ndarray:
    """(K, 2) a model's keypoints in pixels, NaN where not seen."""
    xy = np.array(model["pixels"], dtype=np.float64)
    xy[np.asarray(model["visibility"]) != 2] = np.nan
    return xy


def _on_largest(records: list[dict], every: int | None = None):
    """(the largest body plan, its keypoint names (the reduced set's, with ``every``), and a
    function that lays a model's seen keypoints on them: (K, 2) pixels, NaN where the model
    has no such keypoint or does not see it)."""
    largest = max(plans(records))
    names = [keypoint_names(largest)[k] for k in keypoint_subset(largest, every)]
    column = {name: k for k, name in enumerate(names)}
    where = {}
    for n in plans(records):
        own = keypoint_names(n)
        pairs = [(column[own[k]], k) for k in keypoint_subset(n, every) if own[k] in column]
        where[n] = ([c for c, _ in pairs], [k for _, k in pairs])

    def laid(model: dict) -> np.ndarray:
        points = np.full((len(names), 2), np.nan)
        to, of = where[segments_of(len(model["visibility"]))]
        points[to] = _seen(model)[of]
        return points
    return largest, names, laid


def folder_safe(task: str) -> str:
    """A run's title as DeepLabCut's task, which names its folders (``dlc-models/...``):
    letters and digits, every other run of characters one '-'."""
    return re.sub(r"[^A-Za-z0-9]+", "-", task).strip("-") or SCORER


def dlc_files(records: list[dict], task: str, project: Path, every: int | None = None
              ) -> dict[str, bytes]:
    """A multi-animal DeepLabCut project's own files (:data:`DLC_FILES`): ``config.yaml`` and
    the labels, ``labeled-data/video/CollectedData_mukade.h5`` and ``.csv`` (its images are
    the frames, named as the rows). ``project``: the project's folder (``dlc/`` of the run),
    which the config names as DeepLabCut does (absolute, links resolved)."""
    import pandas as pd
    import yaml

    from .hdf5 import pandas_hdf_bytes
    largest, parts, laid = _on_largest(records, every)
    individuals = [m["label"] for m in records[0]["models"]]
    columns = pd.MultiIndex.from_tuples(
        [(SCORER, ind, part, c) for ind in individuals for part in parts for c in ("x", "y")],
        names=["scorer", "individuals", "bodyparts", "coords"])
    rows = np.stack([np.stack([laid(model) for model in rec["models"]]) for rec in records])
    rows = rows.reshape(len(records), -1)
    index = pd.MultiIndex.from_tuples(
        [("labeled-data", DLC_VIDEO, Path(frame_path(rec["frame"])).name) for rec in records])
    table = pd.DataFrame(rows, index=index, columns=columns)
    text = io.StringIO()
    table.to_csv(text)
    edges = subset_edges(largest, every, skeleton(largest))
    width, height = records[0]["width"], records[0]["height"]
    # DeepLabCut 3's own keys for a PyTorch multi-animal project, and only those (its
    # read_config refuses any other, and rewrites the file where ``engine`` is missing or
    # ``project_path`` is not the file's folder); its part-affinity graph is the skeleton's,
    # with paf_graph="config" (docs/annotations.md)
    config = {
        "Task": folder_safe(task), "scorer": SCORER, "date": "", "multianimalproject": True,
        "identity": True, "project_path": str(Path(project).resolve()), "engine": "pytorch",
        "video_sets": {f"../{DLC_VIDEO}.mp4": {"crop": f"0, {width}, 0, {height}"}},
        "individuals": individuals, "uniquebodyparts": [], "multianimalbodyparts": parts,
        "bodyparts": "MULTI!", "skeleton": [[parts[a], parts[b]] for a, b in edges],
        "skeleton_color": "black",
        "start": 0, "stop": 1, "numframes2pick": len(records), "pcutoff": 0.6,
        "dotsize": 4, "alphavalue": 0.7, "colormap": "rainbow", "TrainingFraction": [0.95],
        "iteration": 0, "default_net_type": "resnet_50", "default_augmenter": "albumentations",
        "default_track_method": "ellipse", "snapshotindex": -1, "detector_snapshotindex": -1,
        "batch_size": 8, "detector_batch_size": 1, "cropping": False,
        "x1": 0, "x2": width, "y1": 0, "y2": height, "corner2move2": [50, 50],
        "move2corner": True}
    return dict(zip(DLC_FILES, (yaml.safe_dump(config, sort_keys=False).encode(),
                                pandas_hdf_bytes(table, DLC_KEY),
                                text.getvalue().encode())))


def dlc_images(records: list[dict]) -> dict[str, str]:
    """{the DeepLabCut project's image (under ``dlc/``): the run's frame it is}."""
    return {f"labeled-data/{DLC_VIDEO}/{Path(frame_path(rec['frame'])).name}":
            frame_path(rec["frame"]) for rec in records}


class _Pair(set):
    """A set of two that iterates in the order it was given (the same bytes every run)."""

    def __init__(self, first, second):
        super().__init__((first, second))
        self.order = (first, second)

    def __iter__(self):
        return iter(self.order)

    def __reduce__(self):                  # copies and pickles keep the order too
        return type(self), self.order


def sleap_labels(records: list[dict], every: int | None = None):
    """The run as SLEAP labels (a ``sleap_io.Labels``, for ``sleap_io.save_slp``): one
    skeleton, the largest body plan's (a smaller model leaves the rest empty, as in
    DeepLabCut), a track per model, one video of the frames (named relative to the labels
    file's folder, ``annotations/``)."""
    import sleap_io as sio
    largest, names, laid = _on_largest(records, every)
    edges = subset_edges(largest, every, skeleton(largest))
    mirror = subset_edges(largest, every, flip_pairs(largest))
    plan = sio.Skeleton(nodes=names, edges=[(names[a], names[b]) for a, b in edges],
                        symmetries=[(names[a], names[b]) for a, b in mirror],
                        name=f"myriapod_{largest}_segments")
    for symmetry in plan.symmetries:
        # a symmetry's nodes are a set of objects hashed by their address: written in that
        # order, the file would differ from run to run; the left node goes first
        pair = sorted(symmetry.nodes, key=lambda node: "_left_" not in node.name)
        object.__setattr__(symmetry, "nodes", _Pair(*pair))
    tracks = [sio.Track(m["label"]) for m in records[0]["models"]]
    files = [f"../{frame_path(rec['frame'])}" for rec in records]
    width, height = records[0]["width"], records[0]["height"]
    video = sio.Video(filename=files, open_backend=False, backend_metadata={
        "type": "ImageVideo", "shape": [len(files), height, width, 3], "filename": files[0],
        "filenames": files, "grayscale": False})
    frames = []
    for i, rec in enumerate(records):
        instances = []
        for m in rec["models"]:
            if np.any(np.asarray(m["visibility"]) == 2):
                instances.append(sio.Instance.from_numpy(laid(m), skeleton=plan,
                                                         track=tracks[m["model"]]))
        frames.append(sio.LabeledFrame(video=video, frame_idx=i, instances=instances))
    return sio.Labels(labeled_frames=frames, videos=[video], skeletons=[plan], tracks=tracks)


def sleap_problem(exc: ValueError, labels) -> MukadeError:
    """The error of ``labels`` (:func:`sleap_labels`) that SLEAP's file cannot hold (its
    skeleton's keypoints, the reduced set's where it is one)."""
    return MukadeError(f"SLEAP labels cannot hold {len(labels.skeletons[0].nodes)} keypoints a "
                       f"model ({str(exc).splitlines()[0][:120]}); expected "
                       "annotations.sleap = false for bodies this long")


#: where each tracker's files go in a run's folder
LEGEND, COCO, SLEAP = ("annotations/legend.json", "annotations/coco.json",
                       "annotations/labels.slp")


def tracker_names(settings, frames: int) -> list[str]:
    """Every file of the trackers' formats that ``settings`` (the job's ``[annotations]``) ask
    for, for a run of ``frames`` frames, in the run's folder."""
    names = [LEGEND] + ([COCO] if settings.coco else []) + ([SLEAP] if settings.sleap else [])
    if settings.dlc:
        names += [f"dlc/{name}" for name in DLC_FILES]
        names += [f"dlc/labeled-data/{DLC_VIDEO}/{Path(frame_path(f)).name}"
                  for f in range(frames)]
    return names


@dataclass
class TrackerFiles:
    """A run's ground truth in the trackers' formats, for the runner to write: ``files``
    {path in the run: bytes}, ``sleap`` the SLEAP labels to save at :data:`SLEAP` (or None),
    ``images`` {path in the run: the run's frame it is} (DeepLabCut's images are the frames)."""

    files: dict[str, bytes]
    sleap: object | None
    images: dict[str, str]


def tracker_files(records: list[dict], legend: dict, settings, title: str, folder: Path
                  ) -> TrackerFiles:
    """The trackers' formats that ``settings`` (the job's ``[annotations]``) ask for, from the
    frames' own ``records`` and the run's ``legend``
    (:func:`mukade.render.annotate.truth_legend`), for the run in ``folder``."""
    every = settings.every if settings.keypoints == "reduced" else None
    files = {LEGEND: (json.dumps(json_safe(legend), indent=2, allow_nan=False) + "\n").encode()}
    if settings.coco:
        files[COCO] = coco_bytes(records, title, legend, every)
    images = {}
    if settings.dlc:
        files.update({f"dlc/{name}": data
                      for name, data in dlc_files(records, title, Path(folder) / "dlc",
                                                  every).items()})
        images = {f"dlc/{name}": frame for name, frame in dlc_images(records).items()}
    return TrackerFiles(files, sleap_labels(records, every) if settings.sleap else None, images)
