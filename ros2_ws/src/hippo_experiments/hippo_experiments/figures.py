"""Figures like the paper's Figs. 4–7: 3-D trajectories against the reference, error norms over time."""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np

from hippo_controller.laws import LAW_LABELS

COLORS = {"pd": "tab:blue", "passive": "tab:orange", "concave_passive": "tab:green", "concave_pd": "tab:purple"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(res) -> str:
    s = res.scenario
    lab = LAW_LABELS.get(s.law, s.law)
    return lab if s.mode == "paper" else f"{lab} ({s.rate_hz:g} Hz)"


def trajectory_figure(results: Sequence, path: str, title: str) -> str:
    """3-D trajectories of ``results`` and the reference of the first one (NED, z down)."""
    plt = _plt()
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    r0 = results[0]
    ax.plot(r0.ref[:, 0], r0.ref[:, 1], r0.ref[:, 2], "k--", lw=1.2, label="reference")
    for res in results:
        ax.plot(res.state[:, 0], res.state[:, 1], res.state[:, 2], lw=1.0,
                color=COLORS.get(res.scenario.law), label=_label(res))
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("z (down) [m]")
    ax.invert_zaxis()
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def error_figure(results: Sequence, path: str, title: str, max_points: int = 20000) -> str:
    """‖X_ref − X‖ over time for every run in one plot (paper Figs. 5 and 7)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8.0, 4.2))
    for res in results:
        stride = max(1, res.t.size // max_points)
        ax.plot(res.t[::stride], res.error[::stride], lw=1.0, color=COLORS.get(res.scenario.law), label=_label(res))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error ‖X_ref − X‖ [m]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    top = max(float(np.nanmax(r.error)) for r in results)
    if top > 2.0:
        ax.set_yscale("log")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def paper_figures(results: Sequence, out_dir: str, suffix: str = "") -> list:
    """Figs. 4–7 of the paper from the comparison runs (grouped by disturbance off/on)."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    groups = ((False, "without disturbance", 4), (True, "with disturbance", 6))
    for dist, words, num in groups:
        rs = [r for r in results if r.scenario.disturbance == dist]
        if not rs:
            continue
        mode = rs[0].scenario.mode
        paths.append(trajectory_figure(rs, os.path.join(out_dir, f"fig{num}_trajectories_{'dist' if dist else 'nodist'}{suffix}.png"),
                                       f"Tracking results {words} ({mode} mode)"))
        paths.append(error_figure(rs, os.path.join(out_dir, f"fig{num + 1}_error_{'dist' if dist else 'nodist'}{suffix}.png"),
                                  f"Tracking error {words} ({mode} mode)"))
    return paths
