"""Optional numba compilation of the numeric kernels.

The kernels are plain Python on scalars and small numpy arrays, written in the subset numba
compiles. With numba importable they are compiled (``cache=True``, IEEE-exact: no fastmath); set
``HIPPO_JIT=0`` to run them as ordinary Python (slow, but handy for debugging and to check that
compiled and interpreted code agree).
"""
import os
import warnings

_WANT = os.environ.get("HIPPO_JIT", "1").strip().lower() not in ("0", "false", "no", "off")
try:
    if not _WANT:
        raise ImportError("disabled by HIPPO_JIT=0")
    import numba as _numba

    ENABLED = True
except ImportError as _exc:  # pragma: no cover - depends on the environment
    _numba = None
    ENABLED = False
    if _WANT:
        warnings.warn(f"numba is not available ({_exc}); the hippo kernels run as plain Python "
                      "and a paper-mode run takes minutes instead of seconds", RuntimeWarning)


def _kernel_digest() -> str:
    """Hash of every source file of the packages whose kernels call each other.

    numba's cache keys a compiled function by its own file only: a kernel that inlines a kernel of
    another module (the headless loops inline the laws, the laws the model) would keep its stale
    machine code after that other module changed. One cache directory per digest of all of them
    makes every change recompile everything that depends on it.
    """
    import hashlib
    import importlib.util

    h = hashlib.sha256()
    for pkg in ("hippo_sim", "hippo_controller", "hippo_experiments"):
        spec = importlib.util.find_spec(pkg)
        if spec is None or not spec.submodule_search_locations:
            continue
        for d in spec.submodule_search_locations:
            for name in sorted(os.listdir(d)):
                if name.endswith(".py"):
                    with open(os.path.join(d, name), "rb") as fh:
                        h.update(name.encode() + b"\0" + fh.read())
    return h.hexdigest()[:16]


if ENABLED:
    _base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "hippo-numba")
    _numba.config.CACHE_DIR = os.path.join(_base, _kernel_digest())


def njit(fn):
    """Compile ``fn`` with numba (nopython, cached) when enabled, else return it unchanged."""
    if ENABLED:
        return _numba.njit(cache=True, nogil=True)(fn)
    return fn
