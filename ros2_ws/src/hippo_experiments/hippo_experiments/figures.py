"""Figures like the paper's Figs. 4–7: 3-D trajectories against the reference, error norms over time."""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np

from hippo_core.laws import LAW_LABELS

COLORS = {"pd": "tab:blue", "passive": "tab:orange", "concave_passive": "tab:green", "concave_pd": "tab:purple",
          "hippocampus": "tab:red", "hippocampus_tuned": "tab:brown"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(res) -> str:
    """Headless RunResult (has .scenario) or a recorded run (has .label)."""
    if not hasattr(res, "scenario"):
        return res.label
    s = res.scenario
    lab = LAW_LABELS.get(s.law, s.law)
    return lab if s.mode == "paper" else f"{lab} ({s.rate_hz:g} Hz)"


def _law(res) -> str:
    return res.scenario.law if hasattr(res, "scenario") else res.law


def _xyz(res):
    return res.state[:, 0:3]


def _ref(res):
    return res.ref


def trajectory_figure(results: Sequence, path: str, title: str) -> str:
    """3-D trajectories of ``results`` and the reference of the first one (NED, z down)."""
    plt = _plt()
    fig = plt.figure(figsize=(7.5, 6.0))
    ax = fig.add_subplot(projection="3d")
    r0 = _ref(results[0])
    ax.plot(r0[:, 0], r0[:, 1], r0[:, 2], "k--", lw=1.2, label="reference")
    for res in results:
        xyz = _xyz(res)
        ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], lw=1.0, color=COLORS.get(_law(res)), label=_label(res))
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
        ax.plot(res.t[::stride], res.error[::stride], lw=1.0, color=COLORS.get(_law(res)), label=_label(res))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("tracking error ‖X_ref − X‖ [m]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    top = max((float(np.nanmax(r.error)) for r in results if r.error.size), default=0.0)
    if top > 2.0:
        ax.set_yscale("log")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def mission_figure(results: Sequence, path: str, title: str, max_points: int = 4000) -> str:
    """One mission, small: its 3-D path (the reference of the first run dashed, every law's track) beside
    every law's error over time (log scale); headless results or recorded runs (the README's pictures)."""
    plt = _plt()
    fig = plt.figure(figsize=(9.0, 3.6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    r0 = _ref(results[0])
    ax.plot(r0[:, 0], r0[:, 1], r0[:, 2], "k--", lw=1.0, label="reference")
    for res in results:
        xyz = _xyz(res)
        ax.plot(xyz[:, 0], xyz[:, 1], xyz[:, 2], lw=0.9, color=COLORS.get(_law(res)))
    ax.set_xlabel("x north [m]", fontsize=7)
    ax.set_ylabel("y east [m]", fontsize=7)
    ax.set_zlabel("z down [m]", fontsize=7)
    ax.tick_params(labelsize=6)
    z = np.concatenate([r0[:, 2]] + [_xyz(res)[:, 2] for res in results])
    z = z[np.isfinite(z)]
    if z.size and np.ptp(z) < 1.0:        # a level mission: no millimetre scale on z
        ax.set_zlim(z.mean() - 0.5, z.mean() + 0.5)
    ax.invert_zaxis()
    ex = fig.add_subplot(1, 2, 2)
    for res in results:
        stride = max(1, res.t.size // max_points)
        ex.semilogy(res.t[::stride], np.clip(res.error[::stride], 1e-4, None), lw=0.8, color=COLORS.get(_law(res)),
                    label=_label(res))
    ex.set_xlabel("t [s]", fontsize=8)
    ex.set_ylabel("‖X_ref − X‖ [m]", fontsize=8)
    ex.tick_params(labelsize=7)
    ex.grid(True, which="both", alpha=0.3)
    ex.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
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


def torque_figure(runs: Sequence, path: str, limit: float = 3.0, max_points: int = 20000) -> str:
    """Applied motor torques of each recorded run against the motor limit (one panel per run)."""
    plt = _plt()
    n = len(runs)
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 2.0 + 1.6 * n), sharex=True, squeeze=False)
    for ax, r in zip(axes[:, 0], runs):
        stride = max(1, r.t_applied.size // max_points)
        for i in range(4):
            if r.applied.size:
                ax.plot(r.t_applied[::stride], r.applied[::stride, i], lw=0.7, label=f"T{i + 1}")
        ax.axhline(limit, color="k", ls="--", lw=0.8)
        ax.axhline(-limit, color="k", ls="--", lw=0.8)
        ax.set_ylabel("torque")
        ax.set_title(_label(r), fontsize=9)
        ax.set_ylim(-1.15 * limit, 1.15 * limit)
    axes[0, 0].legend(ncol=4, fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"Applied motor torques and the limit ±{limit:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def storage_gain_figure(runs: Sequence, path: str, max_points: int = 20000) -> str:
    """Storage functions V1..V4 (log scale) and the gains in use over time, for the passive laws."""
    plt = _plt()
    runs = [r for r in runs if r.storage.size and np.isfinite(r.storage).any()]
    n = max(1, len(runs))
    fig, axes = plt.subplots(n, 2, figsize=(11.0, 2.2 + 2.0 * n), squeeze=False)
    names = ["Q1", "Q2", "Q3,roll", "Q3,pitch", "Q3,yaw", "Q4,p", "Q4,q", "Q4,r"]
    for row, r in zip(axes, runs):
        stride = max(1, r.t_state.size // max_points)
        for i in range(4):
            v = np.abs(r.storage[::stride, i])
            row[0].semilogy(r.t_state[::stride], np.where(v > 0, v, np.nan), lw=0.8, label=f"V{i + 1}")
        for i in range(8):
            row[1].semilogy(r.t_state[::stride], r.gains[::stride, i], lw=0.8, label=names[i])
        row[0].set_title(f"{_label(r)}: storage functions", fontsize=9)
        row[1].set_title(f"{_label(r)}: gains in use", fontsize=9)
        row[0].legend(fontsize=7, ncol=4)
        row[1].legend(fontsize=6, ncol=4)
    if not runs:
        axes[0, 0].text(0.5, 0.5, "no passive-law runs", ha="center")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def robustness_boxplots(groups: Sequence, laws: Sequence[str], path: str, max_cols: int = 4) -> str:
    """Box plots of the robustness campaign: one panel per condition, one box per law of the mean
    error after 20 s over the draws (log scale; a failed or diverged run, an infinite error, is left
    out of the box and counted in the panel's x label). ``groups``: (name, description, {law: errors})."""
    plt = _plt()
    n = max(1, len(groups))
    cols = min(max_cols, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.2 * rows), squeeze=False)
    for i, (name, desc, errs) in enumerate(groups):
        ax = axes[i // cols][i % cols]
        data, labels, colors, lost = [], [], [], []
        for law in laws:
            e = np.asarray(errs.get(law, []), dtype=float)
            fin = e[np.isfinite(e)]
            data.append(np.clip(fin, 1e-4, None) if fin.size else np.array([np.nan]))
            labels.append(LAW_LABELS.get(law, law))
            colors.append(COLORS.get(law, "grey"))
            lost.append(int(e.size - fin.size))
        bp = ax.boxplot(data, whis=(0, 100), patch_artist=True, widths=0.6)
        for patch, c in zip(bp["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.5)
        for k, d in enumerate(data):
            ax.plot(np.full(d.size, k + 1.0), d, ".", color="k", ms=2, alpha=0.5)
        ax.set_xticks(range(1, len(labels) + 1),
                      [lab + (f"\n({m} lost)" if m else "") for lab, m in zip(labels, lost)], fontsize=8)
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.grid(True, which="both", axis="y", alpha=0.3)
        if i % cols == 0:
            ax.set_ylabel("mean error after 20 s [m]", fontsize=8)
    for j in range(len(groups), rows * cols):
        axes[j // cols][j % cols].set_visible(False)
    fig.suptitle("robustness: mean error after 20 s over the draws (whiskers: min-max)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
