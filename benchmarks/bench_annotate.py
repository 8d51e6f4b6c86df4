"""What ground truth for pose trackers costs the main job: its frame time with annotations
against without.

Runs the README's main job (verification 1, 301 frames at 960x540, 2 workers) in turn without
annotations (the overlay off, as annotations need) and with ``--annotate`` (keypoints, masks,
records, COCO, DeepLabCut, SLEAP), and with depth too, each ``--runs`` times, alternating, in
fresh folders. Prints each run's frame time (the render loop's seconds a frame, from its
manifest) and the run's wall time, the medians, and the median of the pair-by-pair ratios
(the machine's speed drifts; pairs keep the ratio fair). Target: annotations add at most 20 %
to the frame time.

    python benchmarks/bench_annotate.py [--runs 3] [--no-depth]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from checks import report

MUKADE = Path(sys.executable).with_name("mukade")
JOB = "jobs/paper/verification1.toml"
MODES = {"plain": ["--set", "render.labels=false"], "annotated": ["--annotate"],
         "annotated with depth": ["--annotate", "--set", "annotations.depth=true"]}


def run(mode: str, folder: Path) -> tuple[float, float]:
    """(frame time in seconds, wall seconds) of one run of the main job in ``mode``."""
    out = folder / mode.replace(" ", "_")
    start = time.perf_counter()
    res = subprocess.run([str(MUKADE), "run", JOB, "--out", str(out), "--workers", "2", "-q",
                          *MODES[mode]], capture_output=True, text=True)
    wall = time.perf_counter() - start
    if res.returncode != 0:
        sys.exit(f"mukade run ({mode}) failed:\n{res.stderr[-2000:]}")
    render = json.loads((out / "manifest.json").read_text())["render"]
    subprocess.run(["rm", "-rf", str(out)], check=True)
    return render["timings"]["frames_s"] / render["frames_rendered"], wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--no-depth", action="store_true", help="leave out the depth runs")
    args = parser.parse_args()
    modes = [m for m in MODES if not (args.no_depth and "depth" in m)]
    times: dict[str, list[tuple[float, float]]] = {m: [] for m in modes}
    with tempfile.TemporaryDirectory(prefix="bench-annotate-") as tmp:
        for i in range(args.runs):
            for mode in modes:
                frame, wall = run(mode, Path(tmp))
                times[mode].append((frame, wall))
                print(f"run {i + 1} {mode:22s} {frame * 1000:6.1f} ms a frame, {wall:5.1f} s",
                      flush=True)
    print("\nmedians (frame time, wall time) and the median ratio to plain, pair by pair:")
    checks = {}
    for mode in modes:
        frame = statistics.median(t[0] for t in times[mode])
        wall = statistics.median(t[1] for t in times[mode])
        ratio = statistics.median(a[0] / b[0] for a, b in zip(times[mode], times["plain"]))
        print(f"  {mode:22s} {frame * 1000:6.1f} ms a frame, {wall:5.1f} s, x{ratio:.3f}")
        if mode == "annotated":
            checks["annotations add at most 20 % to the frame time"] = ratio <= 1.20
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
