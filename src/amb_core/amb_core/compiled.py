"""Compiled kernels for the loops on the node graph's critical path (numba).

A formula is written once, as a plain Python function of floats and tuples marked `jitable`:
Python callers run it as it is (Python floats are the fastest there, see beam/models.py), and a
`kernel` that calls it compiles it in. A kernel is an entry point that runs a whole sample (the
plant's RK4 substeps) in machine code, with bit-identical results: the beam plant's sample took
67-78 us in Python and takes 12-15 us as a kernel in bench/beam_step_cost.py, and 87 against
29 us in the node graph's stage trace (bench/graph_ring.py; docs/performance.md).

Kernels take a model's constants as plain tuples, not named tuples: numba unboxes a tuple of
floats cheaply, a named tuple argument cost 4 us per call (measured); states and matrices go as
float64 arrays. Every call still unboxes its arguments and boxes its results (1.5-4 us for the
beam's kernels here), so a kernel does a whole step of its caller (a plant sample, an EKF
prediction), not one formula. They are cached on disk (`cache=True`), so a process loads them
in about 0.3 s instead of compiling them for seconds.

numba invalidates a cached kernel only when the file that defines the kernel changes, not when
a jitable function it compiled in from another file does. So the cache lives in a directory
named by a hash of every source file of amb_core: any change to the package compiles afresh.
NUMBA_CACHE_DIR, when set, wins (and then that guarantee is the user's).
"""
from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
_unregistered = []      # jitable functions not yet made known to numba


def jitable(fn):
    """Mark a plain Python function as compilable into kernels; Python callers get it unchanged."""
    _unregistered.append(fn)
    return fn


class kernel:
    """A function compiled with numba (nopython, cached) when `compiled()` is first asked for.
    numba is imported only then: it takes about 0.5 s to import here, which a process that never
    runs a kernel (controller, recorder, the CLI's design commands) should not pay."""

    def __init__(self, fn):
        self.py_func = fn           # the Python original, as numba's dispatchers name it
        self.__doc__, self.__name__ = fn.__doc__, fn.__name__
        self._dispatcher = None

    def compiled(self):
        """The compiled function: loaded from the disk cache, or compiled and cached."""
        if self._dispatcher is None:
            import numba
            from numba.extending import register_jitable
            if not os.environ.get("NUMBA_CACHE_DIR"):
                cache = kernel_cache_dir()
                numba.config.CACHE_DIR = str(cache)   # read as a cached function is made
                remove_stale_caches(cache)
            while _unregistered:
                register_jitable(_unregistered.pop())
            self._dispatcher = numba.njit(cache=True)(self.py_func)
        return self._dispatcher


def remove_stale_caches(current: Path) -> None:
    """Delete the kernel caches of earlier versions of the sources next to `current`, when it
    lies in the package itself (a checkout being edited makes one per change, 0.5-3 MB each);
    a user cache directory may serve several installed versions and is left alone."""
    if current.parent != PACKAGE / "__pycache__":
        return
    for old in current.parent.glob("numba-*"):
        if old != current:
            shutil.rmtree(old, ignore_errors=True)


def active_cache_dir() -> Path:
    """Where the kernels are cached: NUMBA_CACHE_DIR if set, else kernel_cache_dir()."""
    return Path(os.environ.get("NUMBA_CACHE_DIR") or kernel_cache_dir())


def kernel_cache_dir() -> Path:
    """__pycache__/numba-<hash of the package's sources> in the package, or in the user's cache
    directory where the package is not writable (a system install)."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    name = f"numba-{digest.hexdigest()[:16]}"
    if os.access(PACKAGE, os.W_OK):
        return PACKAGE / "__pycache__" / name
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "amb_hil" / name
