"""The ``mukade`` command line: validate, simulate, run and list job files."""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import traceback
from pathlib import Path

from render.backend import BackendError
from render.video import VideoError

from .executors import EXECUTORS, ExecutorError, FrameFailed, Interrupted, RunOptions
from .job import QUALITY, VARIANT_CHOICES
from .loader import JobFileError, load_job, parse_limits
from .outputs import OutputError
from .run import OUTPUT_ROOT, default_output, execute, summary_table, sweep_summary

BUNDLED = Path(__file__).resolve().parent
EXIT_INVALID = 2
EXIT_FAILED = 1


def bundled_jobs() -> list[Path]:
    return sorted(p for p in BUNDLED.rglob("*.toml"))


def resolve_job_path(text: str) -> Path:
    """A job file path; a bundled job may also be named as in `mukade list` (paper/verification1)."""
    path = Path(text)
    if path.exists():
        return path
    name = text.removesuffix(".toml").removeprefix("jobs/")
    candidate = BUNDLED / f"{name}.toml"
    return candidate if candidate.exists() else path


def cmd_validate(args) -> int:
    status = 0
    for text in args.files:
        try:
            job = load_job(resolve_job_path(text), args.set or [],
                           parse_limits(args.limit or []))
        except JobFileError as exc:
            for line in exc.lines:
                print(f"error: {line}", file=sys.stderr)
            status = EXIT_INVALID
            continue
        what = (f"a sweep of {job.sweep.count} simulations" if job.sweep is not None
                else f"{len(job.models)} model(s)")
        print(f"ok: {text}: job '{job.name}', {what}, {job.job.duration:g} s at "
              f"{job.job.fps} fps ({job.job.frames} frames)")
    return status


def _overrides(args) -> list[str]:
    extra = list(args.set or [])
    if getattr(args, "variant", None):
        extra.append(f"render.variant={args.variant}")
    if getattr(args, "quality", None):
        extra.append(f"render.quality={args.quality}")
    return extra


def _execute(args, pictures: bool) -> int:
    overrides = _overrides(args)
    job = load_job(resolve_job_path(args.file), overrides, parse_limits(args.limit or []))
    out_dir = Path(args.out) if args.out else default_output(job)
    confine = None if args.out else OUTPUT_ROOT
    started = time.perf_counter()
    options = RunOptions(workers=args.workers)
    if pictures:
        options = RunOptions(executor=args.executor, workers=args.workers, address=args.address,
                             force=args.force)
    result = execute(job, out_dir, command=sys.argv, overrides=overrides, pictures=pictures,
                     export_meshes=args.export_meshes, options=options, confine=confine)
    if job.sweep is not None:
        print(sweep_summary(result.metrics["sweep"]))
    else:
        print(summary_table(result.metrics))
    made = result.pictures
    if made is not None:
        per = made.timings["frames_s"] / max(made.rendered + made.resumed, 1)
        resumed = f", {made.resumed} kept from an earlier run" if made.resumed else ""
        print(f"rendered {made.rendered} frames{resumed} ({made.variant}, "
              f"{made.width}x{made.height}, {made.spp} spp) in {made.timings['frames_s']:.1f} s,"
              f" {per:.2f} s/frame")
    print(f"wrote {out_dir}/ in {time.perf_counter() - started:.1f} s")
    return 0


def cmd_simulate(args) -> int:
    return _execute(args, pictures=False)


def cmd_run(args) -> int:
    return _execute(args, pictures=True)


def cmd_list(args) -> int:
    from .loader import read_toml
    for path in bundled_jobs():
        try:
            title = read_toml(path).get("job", {}).get("title", "")
        except JobFileError:
            title = "(unreadable)"
        rel = path.relative_to(BUNDLED).with_suffix("")
        print(f"{str(rel):<28} {title}")
    return 0


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number >= 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mukade", description="Centipede walking with body undulation: simulate the "
        "models of a job file, render them side by side (frames, stills, figure, video), and "
        "write trajectories, metrics and the thesis' distance tables; or sweep many mixes.")
    from importlib import metadata
    try:
        version = metadata.version("mukade")
    except metadata.PackageNotFoundError:
        version = "unknown"
    parser.add_argument("--version", action="version", version=f"mukade {version}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def job_command(name, help_text, func):
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("file", metavar="FILE", help="job file (or a bundled job's name, "
                       "e.g. paper/verification1)")
        p.add_argument("--out", metavar="DIR", help="output folder (default output/<job name>/)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a job setting, e.g. --set job.duration=2 or "
                       "--set models[0].walk=0.5 (repeatable)")
        p.add_argument("--limit", action="append", metavar="NAME=N",
                       help="raise a safety limit (models, segments, frames, width, height, "
                       "sweep), e.g. --limit frames=500000")
        p.add_argument("--export-meshes", choices=("glb", "ply"), metavar="FORMAT",
                       help="also write every frame's meshes to meshes/ (glb or ply)")
        p.add_argument("--workers", type=positive_int, metavar="N",
                       help="worker processes for frames (each with one render thread) and "
                       "for sweeps (default: one per core)")
        p.set_defaults(func=func)
        return p

    p = sub.add_parser("validate", help="check job files and report every problem")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override, as for run")
    p.add_argument("--limit", action="append", metavar="NAME=N", help="raise a limit, as for run")
    p.set_defaults(func=cmd_validate)
    job_command("simulate", "simulate a job: trajectory, metrics and distance tables only",
                cmd_simulate)
    p = job_command("run", "run the whole job: simulation, frames, stills, figure, contact "
                    "sheet and video", cmd_run)
    p.add_argument("--variant", choices=VARIANT_CHOICES,
                   help="Mitsuba variant (same as --set render.variant=...)")
    p.add_argument("--quality", choices=tuple(QUALITY),
                   help="render preset (same as --set render.quality=...)")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="render on local worker processes (default) or on a Ray cluster")
    p.add_argument("--address", metavar="ADDR",
                   help="with --executor ray: the cluster to join (default: start a local "
                   "Ray instance)")
    p.add_argument("--force", action="store_true",
                   help="render every frame again, even those an earlier run finished")
    p = sub.add_parser("list", help="list the bundled job files")
    p.set_defaults(func=cmd_list)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except JobFileError as exc:
        for line in exc.lines:
            print(f"error: {line}", file=sys.stderr)
        return EXIT_INVALID
    except (BackendError, VideoError, ExecutorError, OutputError) as exc:
        print(f"mukade: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:          # a write that failed: disk full, no permission, ...
        where = f" {exc.filename}" if exc.filename else ""
        print(f"mukade: cannot write{where}: {exc.strerror or exc}; the files already "
              "complete are kept: fix the cause and run the same command again to resume",
              file=sys.stderr)
        return EXIT_FAILED
    except FrameFailed as exc:
        print(f"mukade: {exc}; the frames already finished are kept: run the same command "
              "again to resume", file=sys.stderr)
        return EXIT_FAILED
    except Interrupted as exc:
        print(f"mukade: {exc}; run the same command again to resume (finished frames are "
              "kept; --force renders them again)", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("mukade: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # an internal error: a short message, the traceback in a log
        with tempfile.NamedTemporaryFile("w", prefix="mukade-", suffix=".log",
                                         delete=False) as log:
            traceback.print_exc(file=log)
        print(f"mukade: internal error: {type(exc).__name__}: {exc} "
              f"(full traceback in {log.name})", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
