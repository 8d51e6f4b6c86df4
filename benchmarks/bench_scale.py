"""Throughput of the executors, the main job's wall time, its peak memory, and sweep speed.

Prints, on the verification-1 scene at 960x540 with the default preset:
  - frames per second with 1 and 2 local workers (target: 2 workers >= 1.7x one), steady
    (from the difference of a short and a long run) and with the workers' start-up,
  - the same through a local Ray instance with 2 workers (target: >= 0.8x the local figure),
  - the end-to-end wall time of the README's main job (target: <= 3 minutes on 2 cores), with
    uniform and adaptive sampling one after the other (target: adaptive >= 2x faster), and
    the peak resident memory of its processes,
  - sweep throughput: simulations per second of jobs/paper/sweep.toml.
Every figure is measured with `mukade` runs in fresh output folders (`--force`, no resume).

    python benchmarks/bench_scale.py [--frames 120] [--skip-ray] [--skip-main]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from checks import report

MUKADE = Path(sys.executable).with_name("mukade")


def run(args: list[str], env: dict | None = None) -> tuple[float, dict]:
    """Run mukade (in ``env``, default this process's), return (wall seconds, manifest)."""
    start = time.perf_counter()
    res = subprocess.run([str(MUKADE), *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if res.returncode != 0:
        sys.exit(f"mukade {' '.join(args)} failed:\n{res.stderr[-2000:]}")
    out = Path(args[args.index("--out") + 1])
    return wall, json.loads((out / "manifest.json").read_text())


def _frames_time(tmp: Path, name: str, frames: int, extra: list[str]) -> tuple[int, float]:
    out = tmp / name
    _, manifest = run(["run", "paper/verification1", "--out", str(out),
                       "--force", "--set", f"job.duration={frames / 30:g}", "--set",
                       "stills.times=[]", "--set", "stills.contact_sheet=0", *extra])
    return manifest["render"]["frames_rendered"], manifest["render"]["timings"]["frames_s"]


def frames_per_second(tmp: Path, name: str, frames: int, extra: list[str]) -> tuple[float, float]:
    """(steady frames/s, frames/s with start-up): the steady figure is the difference of a
    short and a long run, so the workers' fixed start-up (spawn, scene, first kernels) cancels."""
    n1, t1 = _frames_time(tmp, name + "-short", frames // 4, extra)
    n2, t2 = _frames_time(tmp, name, frames, extra)
    return (n2 - n1) / (t2 - t1), n2 / t2


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--skip-ray", action="store_true")
    parser.add_argument("--skip-main", action="store_true")
    args = parser.parse_args()
    checks = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        one, one_all = frames_per_second(tmp, "w1", args.frames, ["--workers", "1"])
        two, two_all = frames_per_second(tmp, "w2", args.frames, ["--workers", "2"])
        print(f"local, 1 worker:  {one:.2f} frames/s steady ({one_all:.2f} with start-up)")
        print(f"local, 2 workers: {two:.2f} frames/s steady ({two_all:.2f} with start-up), "
              f"{two / one:.2f}x one worker")
        checks["2 workers >= 1.7x one"] = two >= 1.7 * one
        if not args.skip_ray:
            if importlib.util.find_spec("ray") is None:
                print("ray: not installed (pip install 'mukade[ray]'), skipped")
            else:
                ray_fps, ray_all = frames_per_second(tmp, "ray", args.frames,
                                                     ["--executor", "ray", "--workers", "2"])
                print(f"ray (local instance), 2 workers: {ray_fps:.2f} frames/s steady "
                      f"({ray_all:.2f} with start-up), {ray_fps / two:.2f}x local")
                checks["ray >= 0.8x local"] = ray_fps >= 0.8 * two
        if not args.skip_main:
            before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            walls = {}
            for sampling in ("uniform", "adaptive"):      # uniform: the renderer before adaptive
                wall, manifest = run(["run", "paper/verification1", "--out",
                                      str(tmp / f"main-{sampling}"), "--force",
                                      "--set", f"render.sampling={sampling}"])
                walls[sampling] = wall
                render, timings = manifest["render"], manifest["timings"]
                print(f"main job (README: mukade run jobs/paper/verification1.toml), "
                      f"{sampling}: {wall:.1f} s wall ({timings['pictures_s']:.1f} s pictures, "
                      f"{timings.get('plots_s', 0):.1f} s plots), {render['frames_rendered']} "
                      f"frames at {render['width']}x{render['height']}, {render['spp']} spp, "
                      f"{render['samples_per_frame']:,} camera rays a frame")
            peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
            speedup = walls["uniform"] / walls["adaptive"]
            print(f"main job: adaptive is {speedup:.2f}x faster end to end than uniform")
            print(f"peak memory of one process (the largest of the runs so far): "
                  f"{max(peak, before) / 1024:.0f} MB")
            checks["main job <= 3 minutes"] = walls["adaptive"] <= 180
            checks["main job adaptive >= 2x uniform"] = speedup >= 2.0
        wall, manifest = run(["simulate", "paper/sweep",
                              "--out", str(tmp / "sweep")])
        sweep = manifest["sweep"]
        print(f"sweep: {sweep['combinations']} simulations (10 s each) on {sweep['workers']} "
              f"workers in {sweep['simulate_s']:.1f} s: {sweep['simulations_per_s']:.0f} "
              f"simulations/s ({wall:.1f} s wall for the command)")
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
