"""Who does the work: this process, a pool of local worker processes, or Ray actors.

An executor runs workers of any type it is given, over chunks of work items, and yields each
chunk's results back *in order*, so the caller can write or encode them as they arrive. A
worker type is a class whose instances are built once per process (or actor) from one setup
value and then called for chunk after chunk::

    class Worker:
        def __init__(self, setup): ...                 # e.g. build one Mitsuba scene
        def run(self, items: list) -> list: ...        # one result per item, in order
        @staticmethod
        def on_stop() -> None: ...                     # optional: the process is told to stop

The worker type is passed in (pickled by reference), never imported here, so this module
depends on nothing that uses it. At most ``2 * workers`` chunks are in flight, so memory stays
bounded. Results do not depend on the executor or the worker count as long as each item's
result depends only on the item (frames: one seed each, one render thread per worker).
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import multiprocessing.reduction
import os
import pickle
import signal
import socket
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field

from mukade.errors import MukadeError, bad_input

from . import faults
from .overlap import OVERLAP, overlap_depth

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class RunOptions:
    """How to run the work of a job: executor ('local' or 'ray'), worker count (None: one per
    core), Ray address (None: a local Ray instance), and whether to render every frame again
    (``force``)."""

    executor: str = "local"
    workers: int | None = None
    address: str | None = None
    force: bool = False
    #: items a worker finishes behind the one it works on (:class:`.overlap.Behind`): the
    #: environment's MUKADE_OVERLAP, read (and checked) when the options are made
    overlap: int = field(default_factory=lambda: overlap_depth(OVERLAP))


def usable_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


def chunked(items: Sequence, workers: int, most: int) -> list[list]:
    """Contiguous chunks, about four per worker, of at most ``most`` items."""
    if not items:
        return []
    size = max(1, min(most, math.ceil(len(items) / (4 * workers))))
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def failed_twice(name: str, why: str, first: str = "") -> MukadeError:
    return MukadeError(f"{name} failed twice: {why}" +
                       (f" (the first time: {first})" if first and first != why else ""))


def _describe(exc: BaseException) -> str:
    if isinstance(exc, BrokenProcessPool):
        return "its worker process died (killed, out of memory, or crashed)"
    if isinstance(exc, MukadeError):
        return str(exc)
    if isinstance(exc, OSError) and exc.filename:
        return f"{exc.filename}: {exc.strerror or exc}"
    return f"{type(exc).__name__}: {exc}"


# --- this process ---------------------------------------------------------------------------

def run_items(worker, items) -> list:
    """``worker.run(items)``, after the engine's hook for each item (:mod:`.faults`: the
    tests' injected faults; nothing otherwise). Every executor runs a chunk through here."""
    for item in items:
        faults.before_item(item)
    return worker.run(items)


def run_inline(worker_type, setup, chunks) -> Iterator[list]:
    """Everything in this process, one worker (for small work; no process start-up)."""
    worker = worker_type(setup)
    for chunk in chunks:
        yield run_items(worker, chunk)


# --- local processes ------------------------------------------------------------------------

_worker = None


def die_with_parent(parent: int) -> None:
    """Make this worker process end when its parent, the process ``parent`` that started it,
    does, even if the parent is killed (Linux: PR_SET_PDEATHSIG; elsewhere a watchdog
    thread). A parent killed while the worker was still starting (its imports take a second
    or more) ends it here: its parent is then already another process, which its own
    ``getppid()`` cannot tell, and an orphan would render its frames into a folder that a
    new run may hold by then."""
    if os.getppid() != parent:
        os._exit(1)
    try:
        import ctypes
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        if libc.prctl(1, signal.SIGKILL, 0, 0, 0) == 0:      # PR_SET_PDEATHSIG = 1
            if os.getppid() != parent:                          # died in between
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass

    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


#: the signals a worker process is started with blocked (see :func:`_signals_blocked`)
STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def _signals_blocked():
    """Start worker processes with Ctrl-C and SIGTERM held back. A new process inherits the
    blocked mask, so a Ctrl-C while it is still importing stays pending instead of printing a
    traceback from the middle of an import (:func:`_init_worker` then ignores SIGINT for
    good: the parent stops the workers). In this process a Ctrl-C or SIGTERM that arrives
    meanwhile is noted and acted on once the process is started: raised in the middle, it
    would leave the new process half set up, and it would say so with a traceback."""
    main = threading.current_thread() is threading.main_thread()
    noted: list[int] = []
    previous = {}
    if main:
        for sig in STOP_SIGNALS:
            previous[sig] = signal.signal(sig, lambda signum, frame: noted.append(signum))
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for sig in noted[:1]:
            handler = previous[sig]
            if callable(handler):
                handler(sig, None)           # Python's Ctrl-C handler raises KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), sig)


def _init_worker(setup_file: _Setup, parent: int) -> None:
    """A worker process's start: ``setup_file`` holds its worker type and setup, pickled
    (:class:`_Setup`); ``parent`` is the pid of the run that starts it."""
    global _worker
    die_with_parent(parent)
    # a Ctrl-C at the terminal goes to the parent only, which then stops the workers (Mitsuba
    # answers SIGINT by cutting a render short, which must never pass for a finished frame)
    os.setpgrp()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    worker_type, setup = setup_file.load()     # their imports, with stops held back
    os.close(setup_file.fd)
    on_stop = getattr(worker_type, "on_stop", None)

    def terminated(*_):                  # the parent stops the pool: clean up, then end
        if on_stop is not None:
            on_stop()
        os._exit(1)
    signal.signal(signal.SIGTERM, terminated)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    _worker = worker_type(setup)


def _run_chunk(items):
    return run_items(_worker, items)


#: worker processes are one core each: numpy's BLAS in them gets one thread too (threads that
#: spin after a call would take the core of a neighbouring worker)
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class _Setup:
    """A worker type and its setup, pickled into an open file that each worker process gets
    as a descriptor of its own when it is started (passed like the pool's pipes are).

    They go in a file rather than with the process's start: Python writes what a new process
    starts with into a pipe and waits until the process has read it all, so a worker that
    died before it had (a frame's setup holds the whole trajectory, megabytes: an import that
    crashes, the OOM killer, a kill -9) left the run waiting for ever. The file has no name
    where the system allows (Linux), so not even a killed run leaves it behind."""

    def __init__(self, fd: int):
        self.fd = fd

    def __reduce__(self):
        # while a process starts: its own copy of the descriptor, passed as the pool's pipes
        return _passed_setup, (multiprocessing.reduction.DupFd(self.fd),)

    def load(self):
        """(worker type, setup), read whole whatever the descriptor's offset (the parent's
        and every worker's descriptors share it)."""
        size, data = os.fstat(self.fd).st_size, bytearray()
        while len(data) < size:
            part = os.pread(self.fd, size - len(data), len(data))
            if not part:
                break
            data += part
        return pickle.loads(data)


def _passed_setup(dup) -> _Setup:
    return _Setup(dup.detach())


@contextlib.contextmanager
def _setup_file(worker_type, setup) -> Iterator[_Setup]:
    with tempfile.TemporaryFile(prefix="mukade-workers-") as f:
        pickle.dump((worker_type, setup), f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        yield _Setup(f.fileno())


#: what multiprocessing's resource tracker says when the run it serves was killed (kill -9)
#: and it frees the pool's semaphores in its place: the cleaning is right, the words are not
#: the user's to act on
TRACKER_WARNING = "ignore:resource_tracker:UserWarning"


def _quiet_tracker() -> None:
    """Start multiprocessing's resource tracker (once a process) with its warning of leaked
    semaphores turned off: it outlives a killed run, cleans up after it and would print a
    raw ``UserWarning`` where the run's own words were."""
    from multiprocessing import resource_tracker
    saved = list(sys.warnoptions)
    sys.warnoptions.append(TRACKER_WARNING)    # the tracker's command line is made from them
    try:
        resource_tracker.ensure_running()
    finally:
        sys.warnoptions[:] = saved


def _new_pool(setup_file: _Setup, workers: int) -> ProcessPoolExecutor:
    for var, value in ONE_THREAD.items():     # read by numpy when a spawned worker loads it
        os.environ.setdefault(var, value)
    _quiet_tracker()
    return ProcessPoolExecutor(max_workers=max(1, workers),
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(setup_file, os.getpid()))


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's processes now (they remove what they were writing, see on_stop)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.join(timeout=10)
    # a worker stopped while it sent a result leaves half a message in the result pipe; once
    # no process holds its writing end (the workers are gone, this one lets go of its own),
    # the pool's manager thread reads the end of the pipe instead of waiting for the rest
    with contextlib.suppress(Exception):
        pool._result_queue._writer.close()
    # wait for the pool's manager thread to see its workers gone and close its pipes: left
    # running, it races Python's exit handler, which then writes to a closed pipe (EBADF)
    pool.shutdown(wait=True, cancel_futures=True)


def run_local(worker_type, setup, chunks, workers: int,
              name: Callable[[object], str] = str) -> Iterator[list]:
    """``workers`` local processes (spawned, so no drjit state is inherited). Even one worker
    is a process of its own: this process never does the work, so a Ctrl-C here cannot cut an
    item short.

    A chunk that fails (its worker died, or raised) is retried once in a fresh pool, an item
    at a time, so that an item failing again is named in the error ("frame 13 failed twice:
    ...", with ``name(item)``) while its neighbours still get done."""
    with _setup_file(worker_type, setup) as setup_file:
        yield from _run_pools(setup_file, chunks, workers, name)


def _run_pools(setup_file: _Setup, chunks, workers: int, name) -> Iterator[list]:
    pending: deque = deque(chunks)
    inflight: deque = deque()
    pool = _new_pool(setup_file, workers)
    try:
        while pending or inflight:
            while pending and len(inflight) < 2 * workers:
                try:
                    with _signals_blocked():           # a submit may start a process
                        future = pool.submit(_run_chunk, pending[0])
                except BrokenProcessPool:
                    if inflight:
                        break                   # the failure shows in a chunk in flight
                    _stop(pool)                 # broken between chunks: start afresh
                    pool = _new_pool(setup_file, workers)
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
                pool = _new_pool(setup_file, workers)
                result = []
                for item in chunk:
                    try:
                        with _signals_blocked():
                            future = pool.submit(_run_chunk, [item])
                        result += future.result()
                    except Exception as again:
                        raise failed_twice(name(item), _describe(again), first) from None
            yield result
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown(wait=True)


# --- Ray ------------------------------------------------------------------------------------

def _ray():
    try:
        import ray
    except ImportError:
        raise MukadeError("the Ray executor needs Ray: pip install 'mukade[ray]' "
                          "(or pip install 'ray>=2.9')") from None
    return ray


def _by_name(address: str) -> bool:
    """An address Ray resolves itself (``auto``, ``local``, ``ray://...``), not host:port."""
    return address in ("auto", "local") or address.startswith("ray://")


#: how long joining a Ray cluster may take: the connection, then the head's first answer
CONNECT_TIMEOUT_S = 10.0
#: HTTP/2's connection preface and an empty SETTINGS frame: a Ray head's control store (GCS)
#: is a gRPC server, which answers with a SETTINGS frame of its own
_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"


def _reachable(address: str, timeout: float = CONNECT_TIMEOUT_S) -> str | None:
    """Why a Ray head at host:port cannot be joined, or None if it answers as one: the port
    must accept a connection and speak gRPC (HTTP/2), each within ``timeout`` seconds. Ray's
    own client would otherwise retry a port where something else listens for many minutes."""
    if _by_name(address):
        return None
    host, _, port = address.rpartition(":")
    try:
        s = socket.create_connection((host or "127.0.0.1", int(port)), timeout=timeout)
    except TimeoutError:
        return f"no connection within {timeout:g} s (is the host up, and the port open?)"
    except OSError as exc:
        return exc.strerror or str(exc)
    try:
        with s:
            s.settimeout(timeout)
            s.sendall(_HTTP2_PREFACE)
            head = b""
            while len(head) < 9:
                got = s.recv(9 - len(head))
                if not got:
                    break
                head += got
    except TimeoutError:
        return (f"no answer within {timeout:g} s (is it a Ray head node? something that "
                "accepts connections there says nothing)")
    except OSError as exc:
        return exc.strerror or str(exc)
    if len(head) < 9 or head[3] != 0x04:
        return "something answers there, but not a Ray head node (it does not speak gRPC)"
    return None


def check_address(address: str | None) -> None:
    """A bad-input MukadeError if ``address`` is not a Ray address one could join: host:port
    (a port in 1..65535), ``auto``, ``local`` or ``ray://...``."""
    if address is None or _by_name(address):
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise bad_input(f"--address {address}: not host:port with a port in 1..65535; "
                        "expected the address of a Ray head node, e.g. 10.0.0.5:6379 (or "
                        "auto)")


def connect_ray(address: str | None = None) -> bool:
    """Join the Ray cluster at ``address`` (None: start a local instance, unless this process
    is already connected). Returns whether this call started the connection."""
    ray = _ray()
    if ray.is_initialized():
        return False
    check_address(address)
    if address is not None:
        why = _reachable(address)
        if why:
            raise MukadeError(f"cannot connect to Ray at {address}: {why}; expected the "
                              "address of a running head node (ray start --head)")
    main = threading.current_thread() is threading.main_thread()
    ours = signal.getsignal(signal.SIGTERM) if main else None
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 logging_level=logging.WARNING)            # mukade says what it does itself
    except Exception as exc:
        raise MukadeError(f"cannot connect to Ray at {address or 'a new local instance'}: "
                          f"{exc}") from None
    finally:
        if main and ours is not None:
            # Ray puts its own SIGTERM handler in place (it exits with status 15 on the
            # spot); a run stopped by SIGTERM stops as without Ray: cleanly, status 143
            signal.signal(signal.SIGTERM, ours)
    return True


@contextlib.contextmanager
def session(options: RunOptions):
    """The executor's connection for a whole run: a run on Ray joins (or starts) it once, for
    its simulations and its frames alike, and leaves at the end if it joined."""
    if options.executor != "ray":
        yield
        return
    started = connect_ray(options.address)
    try:
        yield
    finally:
        if started:
            _ray().shutdown()


class _Actor:
    """A Ray actor holding one worker of the given type, built on its first chunk (so an actor
    that Ray restarts builds it again). The setup comes as a reference in a list: the driver
    keeps it alive, and the actor fetches it once."""

    def __init__(self):
        self.worker = None

    def run(self, worker_type, setup_ref: list, items):
        if self.worker is None:
            import ray
            self.worker = worker_type(ray.get(setup_ref[0]))
        return run_items(self.worker, items)


def _in_order(submit, chunks, window: int) -> Iterator:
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


#: how often a chunk is handed to another actor when the one it ran on was lost
RAY_RESUBMITS = 4


def _first_line(exc: BaseException) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0][:300]


def run_ray(worker_type, setup, chunks, workers: int, address: str | None = None,
            started_here: bool = False, name: Callable[[object], str] = str) -> Iterator[list]:
    """Ray actors, one per worker, each with one CPU. Ray retries a chunk whose actor it can
    restart (``max_restarts``, ``max_task_retries``). A chunk whose actor is lost (its node
    left the cluster, say) goes to another actor, up to :data:`RAY_RESUBMITS` times, and the
    lost actor gets no more chunks (a restart that finds no room would otherwise hold them
    forever). A chunk whose work itself fails is an error at once."""
    ray = _ray()
    actor = ray.remote(num_cpus=1, max_restarts=2, max_task_retries=2)(_Actor)
    setup_ref = ray.put(setup)
    # an actor that Ray has no CPU for never starts, and the chunks dealt to it would wait
    # for ever: no more actors than the cluster has CPUs
    cpus = int(ray.cluster_resources().get("CPU", 0))
    if cpus < 1:
        raise MukadeError("the Ray cluster has no CPUs for mukade's actors; expected a "
                          "cluster with at least one worker CPU")
    if workers > cpus:
        print(f"warning: --workers {workers}: the Ray cluster has {cpus} CPU(s); using "
              f"{cpus} actor(s)", file=sys.stderr)
        workers = cpus
    actors = [actor.remote() for _ in range(max(1, workers))]
    alive = list(range(len(actors)))
    turn = iter(range(1 << 62))
    lost = (ray.exceptions.RayActorError, ray.exceptions.WorkerCrashedError,
            ray.exceptions.ObjectLostError, ray.exceptions.NodeDiedError, OSError)
    submitted = {}

    def submit(chunk):
        which = alive[next(turn) % len(alive)]
        ref = actors[which].run.remote(worker_type, [setup_ref], chunk)
        submitted[ref] = (chunk, which)
        return ref
    try:
        for ref in _in_order(submit, chunks, 2 * len(actors)):
            chunk, which = submitted.pop(ref)
            where = f"{name(chunk[0])} to {name(chunk[-1])}"
            for tries in range(1, RAY_RESUBMITS + 2):
                try:
                    result = ray.get(ref)
                    break
                except ray.exceptions.RayTaskError as exc:      # the work itself failed
                    cause = getattr(exc, "cause", None) or exc
                    if isinstance(cause, MukadeError):
                        raise MukadeError(cause.lines, cause.status) from None
                    raise MukadeError(f"{where} failed on Ray: {_first_line(cause)}") from None
                except lost as exc:                              # its actor was lost
                    if which in alive and len(alive) > 1:
                        alive.remove(which)
                    if tries > RAY_RESUBMITS:
                        raise MukadeError(f"{where} failed on Ray: its actor was lost "
                                          f"{tries} times ({_first_line(exc)})") from None
                    ref = submit(chunk)                          # another actor
                    chunk, which = submitted.pop(ref)
            yield result
    finally:
        for a in actors:
            ray.kill(a)
        if started_here and address is None:
            ray.shutdown()


def run_chunks(worker_type, setup, items: Sequence, options: RunOptions, *, most: int,
               name: Callable[[object], str] = str, inline: bool = False) -> Iterator[list]:
    """The results of ``worker_type(setup).run`` over ``items`` in chunks of at most ``most``,
    chunk by chunk, in order. ``options`` chooses the executor and the worker count;
    ``inline`` lets a local run with one worker (or one chunk) stay in this process; ``name``
    names an item in errors ('frame 13')."""
    workers = options.workers or usable_cores()
    chunks = chunked(items, workers, most)
    if options.executor == "ray":
        started = connect_ray(options.address)        # fail now, before any file is opened
        return run_ray(worker_type, setup, chunks, workers, options.address, started, name)
    if options.executor != "local":
        raise MukadeError(f"executor {options.executor!r}; expected one of "
                          f"{', '.join(EXECUTORS)}")
    if inline and (workers <= 1 or len(chunks) <= 1):
        return run_inline(worker_type, setup, chunks)
    return run_local(worker_type, setup, chunks, workers, name)
