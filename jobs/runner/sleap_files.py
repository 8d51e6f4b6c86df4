"""SLEAP labels as a run writes them: linked to the run's frames (``../frames/...``, which
sleap-io resolves from ``annotations/``), or with the frames embedded, a package that opens
from any folder. sleap-io writes a package with the absolute paths of the file it wrote and of
the frames it read; they are made relative again, so that the same run gives the same bytes in
any folder."""

from __future__ import annotations

import json
from pathlib import Path

#: a run's frames up to this many pixels in all are embedded by ``annotations.sleap_frames =
#: "auto"`` (the tests' runs; the main job's 301 frames at 960x540 are 156 Mpx: linked)
EMBED_PIXELS = 50_000_000


def embeds(setting: str, frames: int, width: int, height: int) -> bool:
    """Whether the labels carry their frames (``annotations.sleap_frames``)."""
    return setting == "embedded" or (setting == "auto" and frames * width * height
                                     <= EMBED_PIXELS)


def save(labels, path: Path, folder: Path | None) -> None:
    """Write ``labels`` (:func:`mukade.report.trackers.sleap_labels`) at ``path``; with the
    run's ``folder``, its frames embedded."""
    import sleap_io as sio
    if folder is None:
        sio.save_slp(labels, str(path), verbose=False)
        return
    video = labels.videos[0]
    relative = list(video.filename)
    where = Path(folder) / "annotations"
    absolute = [str((where / name).resolve()) for name in relative]
    opened = sio.Video(filename=absolute, open_backend=True)
    for frame in labels.labeled_frames:
        frame.video = opened
    labels.videos = [opened]
    sio.save_slp(labels, str(path), embed="user", verbose=False)
    _relative_paths(path, dict(zip(absolute, relative, strict=True)) | {str(path): "."})


def _relative(value, names: dict[str, str]):
    """``value`` (JSON) with every string that ``names`` maps replaced by its image."""
    if isinstance(value, str):
        return names.get(value, value)
    if isinstance(value, list):
        return [_relative(v, names) for v in value]
    if isinstance(value, dict):
        return {k: _relative(v, names) for k, v in value.items()}
    return value


def _relative_paths(path: Path, names: dict[str, str]) -> None:
    """Every absolute path sleap-io wrote into the package at ``path`` as ``names`` maps it
    (the package itself as ``.``, sleap-io's self-reference; the frames relative to
    ``annotations/``), in its videos' JSON and their sources'; then the file written anew,
    so that no byte of the old strings stays in its free space."""
    import h5py

    def fixed(text) -> str:
        text = text.decode() if isinstance(text, bytes) else str(text)
        return json.dumps(_relative(json.loads(text), names), separators=(",", ":"))
    with h5py.File(path, "r+") as f:
        videos = f["videos_json"]
        for i in range(len(videos)):
            videos[i] = fixed(videos[i]).encode()
        for name in [k for k in f if k.startswith("video") and "source_video" in f[k]]:
            source = f[name]["source_video"]
            if "json" in source.attrs:
                source.attrs["json"] = fixed(source.attrs["json"])
            if "json" in source:
                text = fixed(source["json"][()])
                del source["json"]
                source.create_dataset("json", data=text)
    packed = path.with_name(path.name + ".packed")
    with h5py.File(path, "r") as old, h5py.File(packed, "w") as new:
        for key, value in old.attrs.items():
            new.attrs[key] = value
        for key in old:
            old.copy(old[key], new, name=key)
    packed.replace(path)
