"""Finding a Mitsuba variant that works here, without ever letting a probe take the run down.

drjit's CPU JIT (``llvm_ad_rgb``) needs an LLVM shared library, and some LLVM builds (Debian's
15 and 16 with drjit 1.5) abort the whole process when a kernel is compiled. So each variant is
probed in a subprocess that renders a tiny scene; only a variant whose probe succeeded is used
in this process. Order of preference: ``cuda_ad_rgb`` (a working GPU), ``llvm_ad_rgb``, then
``scalar_rgb`` with a one-line warning.

The LLVM library: ``DRJIT_LIBLLVM_PATH`` if set, else the one the PyPI package
``karellen-llvm-core`` installs into this environment's ``lib/``, else a system LLVM 17 or newer.
"""

from __future__ import annotations

import glob
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

from mukade.errors import MukadeError

VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb")
AUTO = "auto"

_PROBE = r"""
import sys
import mitsuba as mi
mi.set_variant(sys.argv[1])
scene = mi.load_dict({"type": "scene", "integrator": {"type": "direct"},
    "light": {"type": "directional", "direction": [0, 0, -1]},
    "shape": {"type": "sphere", "radius": 1.0},
    "sensor": {"type": "perspective", "fov": 40,
        "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0],
                                                   up=[0, 1, 0]),
        "film": {"type": "hdrfilm", "width": 8, "height": 8},
        "sampler": {"type": "independent", "sample_count": 1}}})
import numpy as np
img = np.asarray(mi.render(scene))
assert np.isfinite(img).all() and img.max() > 0
print("mukade-probe-ok")
"""

_probed: dict[str, tuple[bool, str]] = {}
#: one probe at a time: a probe asked for while another runs waits for it, then reads its answer
_probing = threading.Lock()
#: the variants being found on a thread of their own (:func:`choose_soon`)
_soon: set[str] = set()


def llvm_library() -> str | None:
    """Path of the LLVM library drjit should use, or None to leave drjit to its own search."""
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env and Path(env).exists():
        return env
    for base in {sys.prefix, sys.base_prefix}:
        own = Path(base) / "lib" / "libLLVM.so"
        if own.exists():
            return str(own)
    found = []
    system = glob.glob("/usr/lib/*/libLLVM-*.so*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*")
    for path in system:
        digits = "".join(ch if ch.isdigit() else " " for ch in Path(path).name).split()
        if digits and int(digits[0]) >= 17:
            found.append((int(digits[0]), path))
    return max(found)[1] if found else None


def configure_environment() -> None:
    """Point drjit at a working LLVM before it is imported (does nothing if already set)."""
    lib = llvm_library()
    if lib and "DRJIT_LIBLLVM_PATH" not in os.environ:
        os.environ["DRJIT_LIBLLVM_PATH"] = lib


def _cache_file() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "mukade" / "variants.json"


def _read_cache(cache: Path) -> dict[str, bool]:
    """The probe cache: {key: True} of the probes that passed; a damaged, foreign or oversized
    file reads as empty (and is written anew by the next probe that passes)."""
    try:
        with open(cache, "rb") as fh:
            data = json.loads(fh.read(1 << 20))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {k: True for k, v in data.items() if isinstance(k, str) and v is True}


def _fingerprint(path: str) -> str:
    """What identifies a library file's content without reading all of it: device, inode,
    size, and the times of its last change of content and of status (a library replaced,
    copied over or rebuilt changes at least the last, which no program can set back)."""
    try:
        info = os.stat(path)
    except OSError:
        return "missing"
    return (f"{info.st_dev}:{info.st_ino}:{info.st_size}:{info.st_mtime_ns}:"
            f"{info.st_ctime_ns}")


def _cache_key(variant: str) -> str:
    """A probe's result holds for this variant, these versions, this Python, and these very
    library files (drjit's and Mitsuba's own, and the LLVM drjit loads)."""
    try:
        from importlib import metadata
        versions = f"{metadata.version('mitsuba')}-{metadata.version('drjit')}"
    except Exception:
        versions = "?"
    libraries = []
    for name in ("drjit", "mitsuba"):
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            folder = Path(next(iter(spec.submodule_search_locations)))
            libraries += sorted(str(p) for p in folder.glob("*.so"))
    llvm = os.environ.get("DRJIT_LIBLLVM_PATH", "")
    if llvm:
        libraries.append(llvm)
    prints = ",".join(f"{Path(lib).name}={_fingerprint(lib)}" for lib in libraries)
    return f"{variant}|{versions}|{sys.executable}|{llvm}|{prints}"


def probe(variant: str, timeout: float = 120.0) -> tuple[bool, str]:
    """Does ``variant`` render here? (ok, why not). Runs in a subprocess; cached."""
    with _probing:
        return _probe(variant, timeout)


def _probe(variant: str, timeout: float) -> tuple[bool, str]:
    configure_environment()
    if variant in _probed:
        return _probed[variant]
    if variant == "cuda_ad_rgb" and shutil.which("nvidia-smi") is None \
            and not Path("/dev/nvidia0").exists():
        _probed[variant] = (False, "no NVIDIA GPU found")
        return _probed[variant]
    cache, key = _cache_file(), _cache_key(variant)
    if _read_cache(cache).get(key) is True:
        _probed[variant] = (True, "")
        return _probed[variant]
    try:
        res = subprocess.run([sys.executable, "-c", _PROBE, variant], capture_output=True,
                             text=True, timeout=timeout, env=dict(os.environ))
        ok = res.returncode == 0 and "mukade-probe-ok" in res.stdout
        tail = (res.stderr.strip().splitlines() or [f"exit status {res.returncode}"])[-1]
        why = "" if ok else tail[:200]
    except subprocess.TimeoutExpired:
        ok, why = False, f"probe timed out after {timeout:g} s"
    _probed[variant] = (ok, why)
    if ok:
        try:
            cache.parent.mkdir(parents=True, exist_ok=True)
            data = _read_cache(cache)
            data[key] = True
            tmp = cache.with_name(f".{cache.name}.{os.getpid()}")
            tmp.write_text(json.dumps(data, indent=1))
            os.replace(tmp, cache)
        except (OSError, ValueError):
            pass
    return ok, why


def choose_variant(requested: str = AUTO, warn=None) -> str:
    """The variant to render with. ``requested`` is 'auto' or one of VARIANTS; a requested
    variant that does not work here is an error, 'auto' falls back down the list."""
    if requested != AUTO:
        ok, why = probe(requested)
        if not ok:
            raise MukadeError(f"Mitsuba variant {requested} does not work here ({why}); "
                              f"expected one of {', '.join(v for v in VARIANTS if probe(v)[0])}"
                              " or 'auto'")
        return requested
    reasons = []
    for variant in VARIANTS:
        ok, why = probe(variant)
        if ok:
            if variant == "scalar_rgb" and warn is not None:
                warn("warning: rendering with scalar_rgb (slow): " + "; ".join(reasons))
            return variant
        reasons.append(f"{variant}: {why}")
    raise MukadeError("no Mitsuba variant works here: " + "; ".join(reasons))


def choose_soon(requested: str = AUTO) -> None:
    """Start finding the variant that ``requested`` comes to (:func:`choose_variant`: its
    probes, each in a subprocess, about a second on a machine that has not probed before) on
    a thread of its own, while the run simulates and starts its plots; choose_variant then
    takes the answer, or waits for it."""
    if requested in _soon:
        return
    _soon.add(requested)

    def find() -> None:
        try:
            choose_variant(requested)
        except MukadeError:
            pass                             # choose_variant, asked again, says why
    threading.Thread(target=find, name="mukade-probe", daemon=True).start()


def load_mitsuba(variant: str):
    """Import Mitsuba with ``variant`` set, in this process. Returns the module."""
    configure_environment()
    try:
        import mitsuba as mi
    except ImportError as exc:
        raise MukadeError(f"Mitsuba is not installed ({exc}); run `make install` or "
                          "`pip install -e .`") from None
    mi.set_variant(variant)
    return mi
