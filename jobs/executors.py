"""Who renders the frames: this process, a pool of local worker processes, or Ray actors.

Every executor runs long-lived workers, each owning one Mitsuba scene built once (a
:class:`~jobs.pictures.FrameWorker` with one render thread), hands them contiguous chunks of
frames, and yields the finished chunks back *in order*, so the caller can composite and encode
as the frames arrive. At most ``2 * workers`` chunks are in flight, so memory stays bounded.

Frames are identical whichever executor and however many workers render them: each frame has its
own seed and each worker renders with a single thread (drjit's multi-threaded accumulation can
change the last bits of a pixel from run to run).
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import socket
from collections import deque
from dataclasses import dataclass
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Iterator

EXECUTORS = ("local", "ray")


@dataclass
class RunOptions:
    """How to render: executor ('local' or 'ray'), worker count (None: one per core), Ray
    address, and whether to render every frame again (``force``)."""

    executor: str = "local"
    workers: int | None = None
    address: str | None = None
    force: bool = False


class Interrupted(Exception):
    """The run was stopped (Ctrl-C); finished frames are kept for a resume."""

    def __init__(self, done: int, total: int):
        self.done, self.total = done, total
        super().__init__(f"interrupted after {done} of {total} frames")


class ExecutorError(RuntimeError):
    pass


def usable_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


def chunked(samples: list[int], workers: int, most: int = 12) -> list[list[int]]:
    """Contiguous chunks, a few per worker, of at most ``most`` frames."""
    if not samples:
        return []
    size = max(1, min(most, math.ceil(len(samples) / (4 * workers))))
    return [samples[i:i + size] for i in range(0, len(samples), size)]


# --- local processes --------------------------------------------------------------------

_worker = None


def die_with_parent() -> None:
    """Make this worker process end when its parent does, even if the parent is killed
    (Linux: PR_SET_DEATHSIG; elsewhere a watchdog thread)."""
    parent = os.getppid()
    try:
        import ctypes
        import signal
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        if libc.prctl(1, signal.SIGKILL, 0, 0, 0) == 0:      # PR_SET_PDEATHSIG = 1
            if os.getppid() != parent:                          # died in between
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass
    import threading
    import time

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


def _terminated(*_) -> None:
    from render.images import remove_partial
    remove_partial()
    os._exit(1)


def _init_worker(plan) -> None:
    global _worker
    die_with_parent()
    # a Ctrl-C at the terminal goes to the parent only, which then stops the workers: Mitsuba
    # answers SIGINT by cutting a render short, which must never pass for a finished frame
    os.setpgrp()
    # when the parent stops the pool, remove the file being written (if any), then end
    signal.signal(signal.SIGTERM, _terminated)
    from .pictures import FrameWorker
    _worker = FrameWorker(plan)


def _render_chunk(frames):
    return _worker.render(frames)


def _in_order(submit, chunks, window: int) -> Iterator[list]:
    pending: deque = deque()
    todo = iter(chunks)
    for chunk in todo:
        pending.append(submit(chunk))
        if len(pending) >= window:
            break
    while pending:
        yield pending.popleft()
        for chunk in todo:
            pending.append(submit(chunk))
            break


class FrameFailed(RuntimeError):
    """A frame could not be rendered, even on its retry."""

    def __init__(self, frame: int, why: str, first: str = "", message: str | None = None):
        self.frame = frame
        self.why = why
        super().__init__(message or (f"frame {frame} failed twice: {why}" +
                                     (f" (the first time: {first})" if first != why else "")))


def _describe(exc: BaseException) -> str:
    if isinstance(exc, BrokenProcessPool):
        return "its worker process died (killed, out of memory, or crashed)"
    if isinstance(exc, OSError) and exc.filename:
        return f"cannot write {exc.filename}: {exc.strerror or exc}"
    return f"{type(exc).__name__}: {exc}"


def _new_pool(plan, workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=max(1, workers),
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(plan,))


def _stop(pool: ProcessPoolExecutor) -> None:
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def run_local(plan, chunks, workers: int) -> Iterator[list]:
    """``workers`` local processes (spawned, so no drjit state is inherited). Even one worker
    is a process of its own: this process never renders, so a Ctrl-C here cannot cut a frame
    short.

    A chunk that fails (its worker died, or raised) is retried once in a fresh pool, a frame at
    a time, so that a frame failing again is named in the error (:class:`FrameFailed`) while
    its neighbours still get rendered."""
    pending: deque = deque(chunks)
    inflight: deque = deque()
    pool = _new_pool(plan, workers)
    try:
        while pending or inflight:
            while pending and len(inflight) < 2 * workers:
                try:
                    future = pool.submit(_render_chunk, pending[0])
                except BrokenProcessPool:
                    if inflight:
                        break                   # the failure shows in a chunk in flight
                    _stop(pool)                 # broken between chunks: start afresh
                    pool = _new_pool(plan, workers)
                    continue
                inflight.append((pending.popleft(), future))
            chunk, future = inflight.popleft()
            try:
                result = future.result()
            except Exception as exc:
                first = _describe(exc)
                # start afresh; the chunks still in flight go back to the queue, in order
                pending.extendleft(reversed([c for c, _ in inflight]))
                inflight.clear()
                _stop(pool)
                pool = _new_pool(plan, workers)
                result = []
                for frame in chunk:
                    try:
                        result += pool.submit(_render_chunk, [frame]).result()
                    except Exception as again:
                        raise FrameFailed(frame, _describe(again), first) from None
            yield result
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


# --- Ray ----------------------------------------------------------------------------------

def _ray():
    try:
        import ray
    except ImportError:
        raise ExecutorError("the Ray executor needs Ray: pip install 'mukade[ray]' "
                            "(or pip install 'ray>=2.9')") from None
    return ray


def _reachable(address: str, timeout: float = 5.0) -> str | None:
    """Why a Ray head at host:port cannot be reached, or None if it answers."""
    if address in ("auto", "local") or address.startswith("ray://"):
        return None
    host, _, port = address.rpartition(":")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout):
            return None
    except ValueError:
        return f"{address!r} is not host:port"
    except OSError as exc:
        return exc.strerror or str(exc)


def connect_ray(address: str | None = None) -> bool:
    """Join the Ray cluster at ``address`` (None: start a local instance, unless this process
    is already connected). Returns whether this call started the connection."""
    ray = _ray()
    if ray.is_initialized():
        return False
    if address is not None:
        why = _reachable(address)
        if why:
            raise ExecutorError(f"cannot connect to Ray at {address}: {why}; expected the "
                                "address of a running head node (ray start --head)")
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    except Exception as exc:
        raise ExecutorError(f"cannot connect to Ray at {address or 'a new local instance'}: "
                            f"{exc}") from None
    return True


def run_ray(plan, chunks, workers: int, address: str | None = None,
            started_here: bool = False) -> Iterator[list]:
    """Ray actors, one per worker, each with one CPU; Ray restarts a lost actor and retries
    its chunk (``max_restarts``, ``max_task_retries``)."""
    ray = _ray()

    @ray.remote(num_cpus=1, max_restarts=2, max_task_retries=2)
    class RenderActor:
        def __init__(self, plan_ref):
            from jobs.pictures import FrameWorker
            self.worker = FrameWorker(plan_ref)

        def render(self, frames):
            return self.worker.render(frames)

    plan_ref = ray.put(plan)
    actors = [RenderActor.remote(plan_ref) for _ in range(max(1, workers))]
    turn = iter(range(1 << 62))
    submitted = {}

    def submit(chunk):
        ref = actors[next(turn) % len(actors)].render.remote(chunk)
        submitted[ref] = chunk
        return ref
    try:
        for ref in _in_order(submit, chunks, 2 * len(actors)):
            try:
                yield ray.get(ref)
            except (ray.exceptions.RayError, OSError) as exc:
                chunk = submitted[ref]
                raise FrameFailed(chunk[0], str(exc), message=(
                    f"frames {chunk[0]} to {chunk[-1]} failed on Ray after its retries: "
                    f"{exc}")) from None
            del submitted[ref]
    finally:
        for actor in actors:
            ray.kill(actor)
        if started_here and address is None:
            ray.shutdown()


def frame_stream(plan, samples: list[int], executor: str = "local", workers: int | None = None,
                 address: str | None = None) -> Iterator[list]:
    """Chunks of rendered frames, in order: each a list of (sample, sRGB image, timings)."""
    workers = workers or usable_cores()
    chunks = chunked(samples, workers)
    if executor == "ray":
        started = connect_ray(address)                 # fail now, before any file is opened
        return run_ray(plan, chunks, workers, address, started)
    if executor == "local":
        return run_local(plan, chunks, workers)
    raise ExecutorError(f"executor {executor!r}; expected one of {', '.join(EXECUTORS)}")
