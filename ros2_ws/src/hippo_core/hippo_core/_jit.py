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
    import sys as _sys

    # numba imports coverage at import when it is installed (colcon-core pulls it in): 0.15-0.2 s of every
    # process that has kernels (each node, each CLI). Held off unless a coverage run is already on.
    _hold = "coverage" not in _sys.modules and not os.environ.get("COVERAGE_PROCESS_START")
    if _hold:
        _sys.modules["coverage"] = None
    try:
        import numba as _numba
    finally:
        if _hold:
            del _sys.modules["coverage"]

    ENABLED = True
except ImportError as _exc:  # pragma: no cover - depends on the environment
    _numba = None
    ENABLED = False
    if _WANT:
        warnings.warn(f"numba is not available ({_exc}); the hippo kernels run as plain Python "
                      "and a paper-mode run takes minutes instead of seconds", RuntimeWarning)


_base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "hippo-numba")
_digests = {}


def _package_digest(pkg: str) -> str:
    """Hash of every source file of the package ``pkg`` (found without importing it)."""
    if pkg not in _digests:
        import hashlib
        import importlib.util

        h = hashlib.sha256(pkg.encode())
        spec = importlib.util.find_spec(pkg)
        for d in (spec.submodule_search_locations or []) if spec is not None else []:
            for name in sorted(os.listdir(d)):
                if name.endswith(".py"):
                    with open(os.path.join(d, name), "rb") as fh:
                        h.update(name.encode() + b"\0" + fh.read())
        _digests[pkg] = h.hexdigest()[:16]
    return _digests[pkg]


def _cache_dir(module: str) -> str:
    """The numba cache directory of the kernels of ``module``'s package.

    numba's cache keys a compiled function by its own file only: a kernel that inlines a kernel of
    another module (the closed loops inline the steps, the steps the laws, the laws the model) would
    keep its stale machine code after that other module changed. So every package that has kernels
    registers its own sources simply by decorating them with this ``njit``: its kernels are cached
    in a directory named after the digest of its own sources and of hippo_core's (which every kernel
    builds on), and a change in either recompiles everything that may inline it.
    """
    pkg = module.split(".")[0]
    parts = sorted({"hippo_core", pkg})
    return os.path.join(_base, "-".join(_package_digest(p) for p in parts))


def kernel_view(record):
    """The array a compiled kernel is called with for a record of ``hippo_core.design`` (a one-element
    ``np.recarray``, read by field name): a plain ndarray view of the same memory. numba types both
    alike, but its dispatcher reads a recarray's attributes through ``recarray.__getattribute__`` in
    Python, about 5 µs per argument and call; interpreted (``HIPPO_JIT=0``) the kernels need the
    recarray's attribute access itself."""
    if not ENABLED:
        return record
    import numpy as np

    return record.view(np.ndarray)


def njit(fn):
    """Compile ``fn`` with numba (nopython, cached) when enabled, else return it unchanged."""
    if not ENABLED:
        return fn
    # numba reads its cache directory when the function is decorated: point it at this package's
    _numba.config.CACHE_DIR = _cache_dir(fn.__module__)
    return _numba.njit(cache=True, nogil=True)(fn)
