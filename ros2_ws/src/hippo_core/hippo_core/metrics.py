"""Tracking metrics shared by the headless runner and (later) the bag analysis.

All errors are e(t) = ‖X(t) − X_ref(t)‖ in m, sampled on the run's grid (every major step in paper
mode, every control sample in sampled mode):

    rms                  √(mean e²) over the whole run
    mean_after_20s       mean e over t ≥ 20 s          max_after_20s   max e over t ≥ 20 s
    mean_last_20s        mean e over t ≥ T_end − 20 s
    saturation_fraction  share of samples at which at least one motor command exceeds its limit
                         before clipping
Windows that hold no sample give None (e.g. a run shorter than 20 s has no "after 20 s").
"""
from __future__ import annotations

import math

import numpy as np

METRIC_KEYS = ("rms", "mean_after_20s", "max_after_20s", "mean_last_20s", "saturation_fraction")
_TOL = 1e-9


def _finite_or_none(v: float):
    v = float(v)
    return v if math.isfinite(v) else None


def error_metrics(t: np.ndarray, err: np.ndarray) -> dict:
    """rms, mean_after_20s, max_after_20s, mean_last_20s of the error norm err (m) at times t (s)."""
    t = np.asarray(t, dtype=float)
    err = np.asarray(err, dtype=float)
    if t.shape != err.shape or t.ndim != 1:
        raise ValueError(f"t and err must be 1-D of one length, got {t.shape} and {err.shape}")
    if t.size == 0:
        raise ValueError("no samples to compute metrics from")
    after = t >= 20.0 - _TOL
    last = t >= t[-1] - 20.0 - _TOL
    return {
        "rms": _finite_or_none(np.sqrt(np.mean(err ** 2))),
        "mean_after_20s": _finite_or_none(np.mean(err[after])) if after.any() else None,
        "max_after_20s": _finite_or_none(np.max(err[after])) if after.any() else None,
        "mean_last_20s": _finite_or_none(np.mean(err[last])),
    }


def saturation_fraction(saturated: np.ndarray):
    """Share of samples at which a motor command exceeds its limit before clipping (None without samples)."""
    saturated = np.asarray(saturated, dtype=bool)
    return float(np.mean(saturated)) if saturated.size else None


def tracking_metrics(t: np.ndarray, err: np.ndarray, saturated: np.ndarray) -> dict:
    """The metrics above from time t (s), error norm err (m) and saturation flags (bool), one per sample."""
    if np.shape(saturated) != np.shape(t):
        raise ValueError(f"t and saturated must have one length, got {np.shape(t)} and {np.shape(saturated)}")
    out = error_metrics(t, err)
    out["saturation_fraction"] = saturation_fraction(saturated)
    return out
