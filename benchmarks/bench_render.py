"""Per-frame cost of the pictures, and adaptive against uniform sampling at equal noise.

1. **Stages** of the default preset ('preview', adaptive) over frames of verification 1: pose,
   scene update, render, composite (sRGB + labels), PNG write and H.264 encode; how many
   kernels were compiled (not found in drjit's cache) after the second frame, although the
   number of refined pixels changes from frame to frame; the resident memory over the run.
2. **Sampling**: for the presets 'preview' (960x540, 9 spp) and 'final' (1920x1080, 16 spp),
   uniform and adaptive side by side on the same frame: camera rays per frame (each sample
   is one camera ray, plus one shadow ray where its hit faces the sun), time per frame
   (median of interleaved repeats), the fraction of pixels refined, and the RMSE of the sRGB
   image (values in [0, 1]) against a 1024-spp uniform render of the same frame.
3. With ``--criteria``: which refinement criteria buy what (preview, adaptive), one added at
   a time.

Targets (2 cores, llvm_ad_rgb, all threads): preview adaptive at RMSE <= 0.005 in at most a
third of uniform's time; final adaptive at RMSE <= 0.0035 in at most 0.6 s; posing <= 2 ms;
scene update <= 30 ms; no kernel compiles after the second frame; memory bounded: drjit's
allocation cache keeps one set of buffers per padded size of the refined list, so memory rises
over the first frames and then levels off. The heap moves by 10 % or so from frame to frame
(whole images are allocated and freed), so the check is on the peaks: the last third's is at
most 5 % above the middle third's. Over the default 60 frames that catches a steady leak of
about 0.6 MB a frame or more (5 % of some 250 MB over the 20 frames between the thirds).

    python benchmarks/bench_render.py [--frames 60] [--repeats 5] [--criteria]
                                      [--variant llvm_ad_rgb] [--reference-spp 1024]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from checks import report

from mukade.jobs.format.loader import load_job, resolve_job_path
from mukade.jobs.format.spec import QUALITY
from mukade.jobs.runner.pictures import job_pipeline
from mukade.jobs.runner.run import simulate_job
from mukade.render import backend, composite
from mukade.render.adaptive import CRITERIA, Criteria
from mukade.render.image import ImageSpec
from mukade.render.images import write_image
from mukade.render.video import VideoWriter
from mukade.scene.style import to_srgb8


def rss_mb() -> float:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def rmse(image: np.ndarray, reference: np.ndarray) -> float:
    return float(np.sqrt(np.mean((to_srgb8(image) / 255.0 - reference) ** 2)))


def stages(job, traj, variant, n_frames) -> dict:
    """Part 1: per-stage medians over frames 3.., kernels compiled late, memory."""
    import drjit as dr
    image = job.render.image()
    width, height = image.size
    pipeline = job_pipeline(job, traj, variant, image, threads=None)
    scene, renderer = pipeline.scene, pipeline.renderer
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    frames = np.linspace(0, job.info.frames - 1, n_frames).round().astype(int)
    times = {k: [] for k in ("pose", "update", "render", "composite", "write", "encode",
                             "frame")}
    compiled_late, memory, refined = 0, [], []
    with tempfile.TemporaryDirectory() as tmp:
        video = VideoWriter(Path(tmp) / "v.mp4", width, height, job.info.fps)
        for i, f in enumerate(frames):
            t0 = time.perf_counter()
            frame = scene.frame(f)
            t1 = time.perf_counter()
            renderer.update(frame)
            dr.eval()
            t2 = time.perf_counter()
            linear = renderer.render(job.render.seed + f)
            t3 = time.perf_counter()
            display = composite.display_image(
                linear, scene.overlay_items(frame, composite.text_box))
            t4 = time.perf_counter()
            write_image(Path(tmp) / "frame.png", display)
            t5 = time.perf_counter()
            video.write(display)
            t6 = time.perf_counter()
            fresh = sum(1 for h in dr.kernel_history() if h.get("type") == dr.KernelType.JIT
                        and not h.get("cache_hit") and not h.get("cache_disk"))
            refined.append(renderer.stats.refined_fraction)
            if i >= 2:
                compiled_late += fresh
                for key, dt in zip(times, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4,
                                           t6 - t5, t6 - t0)):
                    times[key].append(dt)
            memory.append(rss_mb())
        video.close()
    dr.set_flag(dr.JitFlag.KernelHistory, False)
    print(f"1. stages: verification1 at {width}x{height}, {renderer.sampling} {renderer.spp} "
          f"spp, {variant}, {os.cpu_count()} cores; {len(frames)} frames (medians over frames "
          f"3..); refined {100 * min(refined):.1f}-{100 * max(refined):.1f}% of pixels")
    for key, values in times.items():
        print(f"  {key:<10} {statistics.median(values) * 1e3:8.1f} ms"
              f"   (max {max(values) * 1e3:.1f})")
    print(f"  kernels compiled after the second frame: {compiled_late}")
    third = len(memory) // 3
    middle, last = max(memory[third:2 * third]), max(memory[2 * third:])
    print(f"  resident memory: {memory[2]:.0f} MB at frame 3; peak {max(memory[:third]):.0f} MB "
          f"over the first third of the frames, {middle:.0f} MB over the middle third, "
          f"{last:.0f} MB over the last")
    return {"pose <= 2 ms": statistics.median(times["pose"]) <= 0.002,
            "update <= 30 ms": statistics.median(times["update"]) <= 0.030,
            "no compiles after frame 2": compiled_late == 0,
            "memory levels off (last third's peak <= 1.05 x the middle third's)":
                last <= 1.05 * middle}


def timed(render, repeats: int) -> float:
    render()                                   # warm: kernels compiled or loaded
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        render()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def sampling(job, traj, variant, repeats, reference_spp) -> dict:
    """Part 2: uniform and adaptive per preset, on the middle frame."""
    checks = {}
    f = job.info.frames // 2
    seed = job.render.seed + f
    print(f"\n2. sampling: verification1 frame {f}, {variant}, all threads; time = median of "
          f"{repeats} interleaved repeats; RMSE of sRGB in [0, 1] against {reference_spp} spp")
    print(f"  {'preset':<8} {'sampling':<9} {'spp':>4} {'camera rays':>12} {'time':>9} "
          f"{'refined':>8} {'RMSE':>8}")
    for preset in ("preview", "final"):
        width, height, spp = QUALITY[preset]
        pipeline = job_pipeline(job, traj, variant, ImageSpec(width, height, spp), threads=None)
        renderer = pipeline.renderer
        renderer.update(pipeline.scene.frame(f))
        reference = to_srgb8(renderer.render(12345, reference_spp, "uniform")) / 255.0
        rows = {}
        for mode in ("uniform", "adaptive"):
            image = renderer.render(seed, spp, mode)
            stats = renderer.stats
            rows[mode] = {"rays": stats.samples, "refined": stats.refined_fraction,
                          "rmse": rmse(image, reference), "times": []}
        for _ in range(repeats):                  # interleaved: both see the same machine
            for mode in ("uniform", "adaptive"):
                t0 = time.perf_counter()
                renderer.render(seed, spp, mode)
                rows[mode]["times"].append(time.perf_counter() - t0)
        for mode, row in rows.items():
            row["time"] = statistics.median(row["times"])
            print(f"  {preset:<8} {mode:<9} {spp:>4} {row['rays']:>12,} {row['time']:>8.3f}s "
                  f"{100 * row['refined']:>7.1f}% {row['rmse']:>8.5f}")
        ratio = rows["adaptive"]["time"] / rows["uniform"]["time"]
        print(f"  {preset:<8} adaptive takes {ratio:.2f} of uniform's time, "
              f"{rows['adaptive']['rays'] / rows['uniform']['rays']:.2f} of its rays; RMSE "
              f"{rows['adaptive']['rmse'] / rows['uniform']['rmse']:.3f} of uniform's")
        if preset == "preview":
            checks["preview adaptive RMSE <= 0.005"] = rows["adaptive"]["rmse"] <= 0.005
            checks["preview adaptive <= 1/3 of uniform's time"] = ratio <= 1 / 3
        else:
            checks["final adaptive RMSE <= 0.0035"] = rows["adaptive"]["rmse"] <= 0.0035
            checks["final adaptive <= 0.6 s"] = rows["adaptive"]["time"] <= 0.6
        del renderer, pipeline
    return checks


def criteria(job, traj, variant, repeats, reference_spp) -> None:
    """Part 3: the refinement criteria one at a time (preview, adaptive)."""
    f = job.info.frames // 2
    width, height, spp = QUALITY["preview"]
    pipeline = job_pipeline(job, traj, variant, ImageSpec(width, height, spp), threads=None)
    renderer = pipeline.renderer
    renderer.update(pipeline.scene.frame(f))
    reference = to_srgb8(renderer.render(12345, reference_spp, "uniform")) / 255.0
    uniform = rmse(renderer.render(job.render.seed + f, spp, "uniform"), reference)
    steps = [("shapes", Criteria(shadows=False, normal_cos=None, depth_jump=None, grow=False)),
             ("+ shadows", Criteria(normal_cos=None, depth_jump=None, grow=False)),
             ("+ normals", Criteria(depth_jump=None, grow=False)),
             ("+ depth", Criteria(grow=False)),
             ("+ grow (default)", CRITERIA)]
    print(f"\n3. criteria: preview, frame {f}, {spp} spp in a refined pixel "
          f"(uniform {spp} spp: RMSE {uniform:.5f})")
    for name, crit in steps:
        def frame(crit=crit):
            return renderer.render(job.render.seed + f, spp, "adaptive", crit)
        seconds = timed(frame, repeats)
        image = frame()
        print(f"  {name:<18} refined {100 * renderer.stats.refined_fraction:5.2f}%  "
              f"RMSE {rmse(image, reference):.5f}  {seconds * 1e3:6.1f} ms")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60,
                        help="frames of the stages part (at least 9: the memory check compares "
                        "thirds)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--variant", default="auto")
    parser.add_argument("--reference-spp", type=int, default=1024)
    parser.add_argument("--criteria", action="store_true",
                        help="also measure the refinement criteria one at a time")
    args = parser.parse_args()
    if args.frames < 9:
        parser.error(f"--frames {args.frames}: expected at least 9")

    job = load_job(resolve_job_path("paper/verification1"))
    variant = backend.choose_variant(args.variant, warn=print)
    traj = simulate_job(job)
    checks = stages(job, traj, variant, args.frames)
    checks.update(sampling(job, traj, variant, args.repeats, args.reference_spp))
    if args.criteria:
        criteria(job, traj, variant, args.repeats, args.reference_spp)
    print()
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
