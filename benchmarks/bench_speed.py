"""Speed II (issue 24): every figure of the issue's table, for this checkout and, in the same
run on the same machine, for a baseline commit.

Figures (verification 1, frame 150, 960x540, the default preset 'preview': adaptive, 9 spp):
  1. frame: the adaptive render's time (all threads, median of interleaved repeats) and its
     linear RMSE against the renderer's own 1024-spp uniform render (sRGB RMSE beside it);
     the pixels refined, and the oracle's bound: the pixels whose first sample alone is more
     than 2/255 (sRGB, any channel) from the 1024-spp render;
  2. run: `mukade run jobs/paper/verification1.toml` end to end (301 frames, 2 workers), its
     per-frame stage timings from the manifest (sums over both workers / 301), and the CPU
     time of every process it started (main, frame workers, ffmpeg: where the cores went);
  3. first frame: a worker's first frame (scene built, then posed and rendered) with drjit's
     kernel cache empty (a fresh HOME) and warm, two workers at once as a run starts them;
     and a three-frame `mukade run` end to end, cold and warm.
The GPU path (cuda_ad_rgb) is measured only where a GPU works here.

Each figure runs in its own process. With ``--baseline REV`` the same measurements also run
on commit REV (a git worktree under a temporary folder, imported ahead of this checkout), the
two in turn for ``--rounds`` rounds, so both see the same machine; each figure is the median
of its rounds, and the ratio (baseline / this) the median of the rounds' own ratios.

    python benchmarks/bench_speed.py [--baseline REV] [--rounds 2] [--repeats 7] [--skip-run]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from checks import report

ROOT = Path(__file__).resolve().parents[1]

#: verification 1 simulated and its adaptive frame pipeline, in a script below
PIPELINE = r"""from mukade.jobs.runner.run import simulate_job
job = load_job(resolve_job_path("paper/verification1"))
traj = simulate_job(job)
try:                        # the image as one value (a baseline from before it: three)
    from mukade.render.image import ImageSpec
    image = job.render.image().but(sampling="adaptive")
    w, h, spp = image.size + (image.spp,)
    def adaptive_pipeline(threads):
        return job_pipeline(job, traj, "llvm_ad_rgb", image, threads=threads)
except ImportError:
    w, h, spp = job.render.resolved()
    def adaptive_pipeline(threads):
        return job_pipeline(job, traj, "llvm_ad_rgb", w, h, spp, threads=threads,
                            sampling="adaptive")
"""

#: one figure's measurement, run in a fresh process by the code under test
FRAME = r"""
import json, statistics, sys, time
import numpy as np
from mukade.jobs.format.loader import load_job, resolve_job_path
from mukade.jobs.runner.pictures import job_pipeline
from mukade.scene.style import to_srgb8
repeats = int(sys.argv[1])
{PIPELINE}pipeline = adaptive_pipeline(None)
r, f = pipeline.renderer, 150
r.update(pipeline.scene.frame(f))
ref = r.render(12345, 1024, "uniform")
image = r.render(job.render.seed + f, spp, "adaptive")
stats = r.stats
first = r.render(job.render.seed + f, 1, "adaptive")
times = []
for _ in range(repeats):
    t0 = time.perf_counter()
    r.render(job.render.seed + f, spp, "adaptive")
    times.append(time.perf_counter() - t0)
srgb = lambda a: to_srgb8(a).astype(int)
print(json.dumps({
    "time_s": statistics.median(times),
    "rmse_linear": float(np.sqrt(np.mean((image - ref) ** 2))),
    "rmse_srgb": float(np.sqrt(np.mean((srgb(image) / 255 - srgb(ref) / 255) ** 2))),
    "refined": stats.refined / stats.pixels, "samples": stats.samples,
    "oracle": float((np.abs(srgb(first) - srgb(ref)).max(axis=2) > 2).mean())}))
"""

FIRST = r"""
import json, time
t0 = time.perf_counter()
from mukade.jobs.format.loader import load_job, resolve_job_path
from mukade.jobs.runner.pictures import job_pipeline
{PIPELINE}pipeline = adaptive_pipeline(1)
t1 = time.perf_counter()
pipeline.linear(150)
t2 = time.perf_counter()
print(json.dumps({"setup_s": t1 - t0, "first_s": t2 - t1}))
"""
FRAME, FIRST = (s.replace("{PIPELINE}", PIPELINE) for s in (FRAME, FIRST))


def checkout(rev: str | None, tmp: Path) -> dict[str, str]:
    """The environment that imports ``rev``'s mukade (this checkout's for None)."""
    env = dict(os.environ)
    if rev is None:
        return env
    tree = tmp / "baseline"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tree),
                    rev], check=True, capture_output=True)
    (tmp / "path").mkdir()
    (tmp / "path" / "mukade").symlink_to(tree)
    env["PYTHONPATH"] = str(tmp / "path") + os.pathsep + env.get("PYTHONPATH", "")
    return env


def python(code: str, env: dict, *args: str) -> dict:
    res = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True,
                         text=True, cwd=ROOT)
    if res.returncode != 0:
        sys.exit(f"a measurement failed:\n{res.stderr[-3000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


#: the command line of the checkout that ``env`` imports (``python -m mukade``: the installed
#: ``mukade`` program is this checkout's entry point, which an older commit may not have)
MUKADE_MODULE = [sys.executable, "-m", "mukade"]


def mukade_run(env: dict, job: str, out: Path) -> tuple[float, dict]:
    return cpu_run(env, job, out)[:2]


def _tree_cpu(root: int) -> dict[int, tuple[str, float]]:
    """{pid: (role, CPU seconds so far)} of ``root`` and every process under it (Linux)."""
    tick = os.sysconf("SC_CLK_TCK")
    out, todo = {}, [root]
    while todo:
        pid = todo.pop()
        try:
            with open(f"/proc/{pid}/stat") as f:
                stat = f.read()
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
            for task in os.listdir(f"/proc/{pid}/task"):
                with open(f"/proc/{pid}/task/{task}/children") as f:
                    todo += [int(c) for c in f.read().split()]
        except OSError:                                  # it ended meanwhile
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        role = ("main" if pid == root else "ffmpeg" if "ffmpeg" in cmd else
                "workers" if "spawn_main" in cmd else "other")
        out[pid] = role, (int(fields[11]) + int(fields[12])) / tick
    return out


def cpu_run(env: dict, job: str, out: Path) -> tuple[float, dict, dict]:
    """(wall seconds, manifest, CPU seconds by process role) of a ``mukade run``: the main
    process (simulation, plots, collecting, the video's frames), its frame workers and
    ffmpeg. The total is the kernel's count for every process the run started; the roles,
    sampled every 0.1 s, miss at most that much of each process's end."""
    args = ["run", job, "--out", str(out), "--force", "-q"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as err:           # read at the end: never a full pipe
        proc = subprocess.Popen([*MUKADE_MODULE, *args], env=env, stdout=subprocess.DEVNULL,
                                stderr=err, text=True, cwd=ROOT)
        last: dict[int, tuple[str, float]] = {}
        while proc.poll() is None:
            last.update(_tree_cpu(proc.pid))
            time.sleep(0.1)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            err.seek(0)
            sys.exit(f"mukade {' '.join(args)} failed:\n{err.read()[-2000:]}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = {role: 0.0 for role in ("main", "workers", "ffmpeg", "other")}
    for role, seconds in last.values():
        cpu[role] += seconds
    cpu["total"] = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    cpu["cores_busy"] = cpu["total"] / wall
    return wall, json.loads((out / "manifest.json").read_text()), cpu


def first_frames(env: dict, home: Path) -> dict:
    """Two workers' first frames at once (the larger of the two), in ``home``."""
    env = dict(env, HOME=str(home))
    env.pop("XDG_CACHE_HOME", None)
    procs = [subprocess.Popen([sys.executable, "-c", FIRST], env=env, cwd=ROOT, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    got = []
    for p in procs:
        out, err = p.communicate()
        if p.returncode != 0:
            sys.exit(f"a first frame failed:\n{err[-3000:]}")
        got.append(json.loads(out.strip().splitlines()[-1]))
    return {k: max(g[k] for g in got) for k in got[0]}


def short_job(tmp: Path) -> str:
    job = tmp / "three.toml"
    text = (ROOT / "jobs/paper/verification1.toml").read_text()
    text = re.sub(r"\ntimes = \[[^\]]*\][^\n]*", "\ntimes = []\ncontact_sheet = 0", text)
    job.write_text(text.replace("duration = 10.0", "duration = 0.1") +
                   "\n[video]\nenabled = false\n[plots]\nenabled = false\n")
    return str(job)


def measure(env: dict, tmp: Path, name: str, args) -> dict:
    """Every figure for one checkout (``env``), its files under ``tmp``."""
    tmp.mkdir(parents=True)
    got = {"frame": python(FRAME, env, str(args.repeats))}
    if not args.skip_run:
        wall, manifest, cpu = cpu_run(env, "paper/verification1", tmp / f"run-{name}")
        frames = manifest["render"]["frames_rendered"]
        got["run"] = {"wall_s": wall, **{k: v / frames for k, v in
                                          manifest["render"]["timings"].items()
                                          if k in ("render_s", "update_s", "write_s",
                                                   "composite_s", "pose_s")},
                      "plots_s": manifest["timings"].get("plots_s", 0.0)}
        got["cpu"] = cpu
    home = tmp / f"home-{name}"
    home.mkdir()
    got["first_cold"] = first_frames(env, home)
    got["first_warm"] = first_frames(env, home)
    job = short_job(tmp)
    cold_home = tmp / f"home-run-{name}"
    cold_home.mkdir()
    run_env = dict(env, HOME=str(cold_home))
    run_env.pop("XDG_CACHE_HOME", None)
    got["short_cold_s"] = mukade_run(run_env, job, tmp / f"short-cold-{name}")[0]
    got["short_warm_s"] = mukade_run(run_env, job, tmp / f"short-warm-{name}")[0]
    return got


def median_of(got: list[dict]) -> dict:
    """The median of each figure over the rounds."""
    out = {}
    for key, value in got[0].items():
        if isinstance(value, dict):
            out[key] = median_of([g[key] for g in got])
        else:
            out[key] = statistics.median(g[key] for g in got)
    return out


def paired(rounds: dict[str, list[dict]]) -> dict:
    """(part, key) -> the median over the rounds of baseline / this."""
    base, this = rounds.values()
    out = {}
    for part, value in this[0].items():
        keys = [(part, k) for k in value] if isinstance(value, dict) else [(None, part)]
        for where, key in keys:
            got = [(b[where][key], t[where][key]) if where else (b[key], t[key])
                   for b, t in zip(base, this)]
            pairs = [b / t for b, t in got if t]
            if pairs:
                out[where, key] = statistics.median(pairs)
    return out


def show(results: dict[str, dict], ratios: dict) -> None:
    names = list(results)
    rows = [("adaptive frame, all threads", "frame", "time_s", "{:.3f} s"),
            ("  linear RMSE vs 1024 spp", "frame", "rmse_linear", "{:.5f}"),
            ("  sRGB RMSE vs 1024 spp", "frame", "rmse_srgb", "{:.5f}"),
            ("  pixels refined", "frame", "refined", "{:.2%}"),
            ("  oracle: 1 spp differs (> 2/255)", "frame", "oracle", "{:.2%}"),
            ("  camera samples", "frame", "samples", "{:,.0f}"),
            ("main job end to end (301 frames)", "run", "wall_s", "{:.1f} s"),
            ("  render / frame / worker", "run", "render_s", "{:.3f} s"),
            ("  update", "run", "update_s", "{:.3f} s"),
            ("  composite", "run", "composite_s", "{:.3f} s"),
            ("  write", "run", "write_s", "{:.3f} s"),
            ("  plots (beside the frames)", "run", "plots_s", "{:.1f} s"),
            ("  CPU, every process", "cpu", "total", "{:.1f} s"),
            ("    main: plots, collect, video", "cpu", "main", "{:.1f} s"),
            ("    frame workers", "cpu", "workers", "{:.1f} s"),
            ("    ffmpeg", "cpu", "ffmpeg", "{:.1f} s"),
            ("    cores busy (CPU / wall)", "cpu", "cores_busy", "{:.2f}"),
            ("first frame, cold cache (2 at once)", "first_cold", "first_s", "{:.2f} s"),
            ("  worker set-up before it", "first_cold", "setup_s", "{:.2f} s"),
            ("first frame, warm cache", "first_warm", "first_s", "{:.2f} s"),
            ("3-frame run, fresh HOME", None, "short_cold_s", "{:.2f} s"),
            ("3-frame run, warm", None, "short_warm_s", "{:.2f} s")]
    print(f"  {'figure':<38}" + "".join(f"{n:>14}" for n in names) +
          ("   ratio" if len(names) == 2 else ""))
    for label, part, key, fmt in rows:
        values = [(r.get(part) or {}).get(key) if part else r.get(key)
                  for r in results.values()]
        if any(v is None for v in values):
            continue
        line = f"  {label:<38}" + "".join(f"{fmt.format(v):>14}" for v in values)
        ratio = ratios.get((part, key))
        if ratio is not None and isinstance(values[0], float):
            line += f"   {ratio:.2f}"
        print(line)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", help="a commit to measure beside this checkout")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--rounds", type=int, default=2,
                        help="rounds of every measurement, baseline and this in turn")
    parser.add_argument("--skip-run", action="store_true", help="leave out the main job")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mukade-speed-") as folder:
        tmp = Path(folder)
        envs = {}
        if args.baseline:
            envs[f"{args.baseline[:10]}"] = checkout(args.baseline, tmp)
        envs["this"] = checkout(None, tmp)
        rounds: dict[str, list[dict]] = {name: [] for name in envs}
        for r in range(args.rounds):                    # A B A B ...: the same machine
            for name, env in envs.items():
                rounds[name].append(measure(env, tmp / f"{name}-{r}", name, args))
        results = {name: median_of(got) for name, got in rounds.items()}
        ratios = paired(rounds) if args.baseline else {}
        if args.baseline:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tmp / "baseline")], capture_output=True)
            shutil.rmtree(tmp / "baseline", ignore_errors=True)
    print("Speed II: verification 1, frame 150, 960x540, preview (adaptive, 9 spp); "
          f"{os.cpu_count()} cores, llvm_ad_rgb; medians of {args.rounds} rounds, the ratio "
          "(baseline / this) the median of the rounds' own")
    show(results, ratios)
    this = results["this"]
    print("  cuda_ad_rgb: " + ("measured elsewhere" if shutil.which("nvidia-smi") else
                               "not measured (no GPU here)"))
    checks = {"adaptive frame <= 0.073 s": this["frame"]["time_s"] <= 0.073,
              "linear RMSE <= 0.0052": this["frame"]["rmse_linear"] <= 0.0052,
              "first frame cold <= 3 s": this["first_cold"]["first_s"] <= 3.0,
              "first frame warm <= 0.5 s": this["first_warm"]["first_s"] <= 0.5}
    if "run" in this:
        checks["main job <= 30 s"] = this["run"]["wall_s"] <= 30.0
    if args.baseline:
        base = results[next(iter(results))]
        checks["RMSE at or below the baseline's"] = (this["frame"]["rmse_linear"]
                                                     <= base["frame"]["rmse_linear"] * 1.001)
    print()
    return report(checks)


if __name__ == "__main__":
    sys.exit(main())
