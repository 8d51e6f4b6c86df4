"""`mukade run` of a dataset job: its clips, each a run of its own in ``clips/``, one after
another, then the card. A clip that an earlier run finished is kept only if it proves it
(:func:`~mukade.jobs.engine.records.finished_run`); any other is made again, its own run
keeping what of it is intact, so a dataset stopped anywhere, or damaged, resumes to the same
files and card as one made in one go."""

from __future__ import annotations

import json
import time

from mukade.errors import MukadeError
from mukade.files import sha256_file
from mukade.jobs.engine.records import finished_run, listed, nested_folder
from mukade.jobs.format.dataset import clip_job, clip_name, drawn, spans
from mukade.names import DATASET_JSON, DATASET_MD, MANIFEST, truth_files
from mukade.report.dataset import Asked, Clip, card, summary
from mukade.report.trackers import counts


def make_dataset(run, pictures: bool, execute, planned) -> tuple[dict, dict]:
    """Make the clips of ``run``'s dataset job (with ``execute``, a run's own, and
    ``planned``, the files a run of a job makes), the card and the manifest; returns
    (timings, the card's figures and how many clips were kept)."""
    job, out = run.job, run.out
    if not pictures:
        raise MukadeError("a dataset is made of rendered, annotated clips; expected `mukade "
                          "run`, not `mukade simulate`")
    t0 = time.perf_counter()
    clips, tallies, contents, kept = [], [], {}, 0
    for i in range(job.dataset.clips):
        clip, folder = clip_job(job, i), nested_folder(out.root, f"clips/{clip_name(i)}")
        files = None if run.options.force else finished_run(
            folder, json.loads(json.dumps(clip.to_dict())), planned(clip, True))
        if files is None:
            print(f"clip {i + 1} of {job.dataset.clips}: {clip.name}", file=run.log)
            files = listed(execute(clip, folder, command=run.command, overrides=run.overrides,
                                   pictures=True, log=run.log, options=run.options,
                                   confine=out.root).out.written)
        else:
            kept += 1
        manifest = folder / MANIFEST
        files.append((MANIFEST, manifest.stat().st_size, sha256_file(manifest)))
        contents.update({f"clips/{clip_name(i)}/{p}": (n, h) for p, n, h in files})
        clips.append(Clip(drawn=drawn(clip), ground=clip.ground.kind,
                          segments=tuple(m.body.segments for m in clip.models)))
        tallies.append(counts([json.loads((folder / truth_files(f, False)["record"])
                                          .read_bytes()) for f in range(clip.info.frames)]))
    out.record_group("clips/", "the dataset's clips, each a run of its own", contents)
    d = job.dataset
    asked = Asked(title=job.info.title or job.name, seed=d.seed, duration=job.info.duration,
                  fps=job.info.fps, size=job.render.image().size, depth=job.annotations.depth,
                  spans=spans(job), ground_value=d.ground_value, rough=d.rough)
    data = summary(asked, clips, tallies)
    out.write_json(DATASET_JSON, data)
    out.write_text(DATASET_MD, card(asked, data))
    timings = {"clips_s": time.perf_counter() - t0}
    run.manifest(timings, dataset={"clips": len(clips), "kept": kept, **data["totals"]})
    return timings, {**data, "kept": kept}
