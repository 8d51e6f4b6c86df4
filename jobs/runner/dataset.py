"""`mukade run` of a dataset job: its clips, each a run of its own in ``clips/``, one after
another (each clip's frames on the run's executor and workers), then the card. A clip that an
earlier run finished (its manifest there, for the same clip job) is kept as it is, so a killed
dataset resumes where it stopped."""

from __future__ import annotations

import json
import time

from mukade.errors import MukadeError
from mukade.files import sha256_file
from mukade.jobs.format.dataset import clip_job, clip_name
from mukade.report.dataset import card, summary


def _finished(folder, clip) -> list | None:
    """The outputs of the clip's run in ``folder`` if that run finished this very clip."""
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    same = manifest.get("job") == json.loads(json.dumps(clip.to_dict()))   # tuples as lists
    return manifest.get("outputs") if same else None


def _counts(folder) -> dict:
    coco = json.loads((folder / "annotations" / "coco.json").read_text())
    flags = [v for a in coco["annotations"] for v in a["keypoints"][2::3]]
    return {"images": len(coco["images"]), "annotations": len(coco["annotations"]),
            "seen": flags.count(2), "hidden": flags.count(1), "outside": flags.count(0)}


def make_dataset(run, pictures: bool, execute) -> tuple[dict, dict]:
    """Make the clips of ``run``'s dataset job (with ``execute``, a run's own), the card and
    the manifest; returns (timings, the card's figures)."""
    job, out = run.job, run.out
    if not pictures:
        raise MukadeError("a dataset is made of rendered, annotated clips; expected `mukade "
                          "run`, not `mukade simulate`")
    t0 = time.perf_counter()
    clips, counts, contents, kept = [], [], {}, 0
    for i in range(job.dataset.clips):
        clip, folder = clip_job(job, i), out.root / "clips" / clip_name(i)
        outputs = _finished(folder, clip)
        if outputs is None:
            print(f"clip {i + 1} of {job.dataset.clips}: {clip.name}", file=run.log)
            sub = execute(clip, folder, command=run.command, overrides=run.overrides,
                          pictures=True, log=run.log, options=run.options, confine=out.root)
            outputs = sub.out.written
        else:
            kept += 1
        manifest = folder / "manifest.json"
        outputs = outputs + [{"path": "manifest.json", "bytes": manifest.stat().st_size,
                              "sha256": sha256_file(manifest)}]
        for entry in outputs:
            for e in entry.get("contents", [entry]):
                if "sha256" in e:
                    contents[f"clips/{clip_name(i)}/{e['path']}"] = (e["bytes"], e["sha256"])
        clips.append(clip)
        counts.append(_counts(folder))
    out.record_group("clips/", "the dataset's clips, each a run of its own", contents)
    data = summary(job, clips, counts)
    data["kept"] = kept
    out.write_json("dataset.json", data)
    out.write_text("dataset.md", card(job, data))
    timings = {"clips_s": time.perf_counter() - t0}
    run.manifest(timings, dataset={"clips": len(clips), "kept": kept, **data["totals"]})
    return timings, data
