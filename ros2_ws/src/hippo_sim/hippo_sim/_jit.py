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


def njit(fn):
    """Compile ``fn`` with numba (nopython, cached) when enabled, else return it unchanged."""
    if ENABLED:
        return _numba.njit(cache=True, nogil=True)(fn)
    return fn
