"""numba set-up shared by every kernel: a writable on-disk cache, compiled once per machine."""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

import numpy as np


def _source_key() -> str:
    """A key of every source file of the package (name, size, modification time).

    numba checks only the file of the function it compiles, not the device functions it inlines
    from other modules; keying the cache on all sources keeps an edit to a shared sampler from
    leaving stale machine code in use.
    """
    digest = hashlib.sha1()
    package = Path(__file__).resolve().parent
    for path in sorted(package.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(package)}:{stat.st_size}:{stat.st_mtime_ns};".encode())
    return digest.hexdigest()[:16]


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "reliefkit" / "numba" / _source_key()


def _forget_stale(current: Path, *, days: float = 7.0) -> None:
    """Remove caches of other sources untouched for ``days`` (another checkout may still be
    using a recent one)."""
    cutoff = time.time() - days * 86400.0
    for sibling in current.parent.iterdir():
        try:
            if sibling != current and sibling.is_dir() and sibling.stat().st_mtime < cutoff:
                shutil.rmtree(sibling, ignore_errors=True)
        except OSError:
            pass


# numba reads NUMBA_CACHE_DIR when it is first imported; a package directory may be read-only
# (a system install), and numba would then warn on every kernel and recompile in every process.
if "NUMBA_CACHE_DIR" not in os.environ:
    _dir = _cache_dir()
    try:
        fresh = not _dir.exists()
        _dir.mkdir(parents=True, exist_ok=True)
        os.environ["NUMBA_CACHE_DIR"] = str(_dir)
        if fresh:
            _forget_stale(_dir)
    except OSError:  # no writable home: numba falls back to __pycache__ beside the sources
        pass

import numba  # noqa: E402

# ... and a process may have imported numba before this module (pytest does, to resolve a
# warning filter that names a numba warning): its config then holds the default, the
# __pycache__ folders, which every fresh checkout starts empty
if os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]

njit = numba.njit
prange = numba.prange


#: every per-pixel kernel, as compiled by :func:`kernel` (the precompilation's test reads it)
KERNELS: list = []


def kernel(fn):
    """Compile a per-pixel kernel: parallel over pixels, cached on disk."""
    dispatcher = numba.njit(parallel=True, cache=True, fastmath=False, nogil=True)(fn)
    KERNELS.append(dispatcher)
    return dispatcher


def device(fn):
    """Compile a function called from kernels (inlined by LLVM), cached on disk."""
    return numba.njit(cache=True, fastmath=False, nogil=True, inline="always")(fn)


def frozen(array: np.ndarray) -> np.ndarray:
    """A read-only, C-contiguous view of ``array`` (a copy only where it is not contiguous).

    numba compiles a kernel once per argument type, and whether an array is writable is part
    of its type: an input passed writable by one caller and read-only by another (a cached map,
    a broadcast) costs a second compilation of the whole kernel. Inputs pass through this, so
    each kernel has one type per input.
    """
    view = np.ascontiguousarray(array).view()
    view.setflags(write=False)
    return view
