"""Pictures of MAC runs (matplotlib, headless): top-down trajectories and a strip of camera frames."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_trajectories(
    runs: Sequence[tuple[str, object]], path: str | Path, title: str, landmark_xy: tuple[float, float] | None = None
) -> Path:
    """A top-down plot of robot paths.

    :param runs: ``(label, record)`` pairs; each record's ``trajectory.poses`` are ``(x, y, heading)``.
    :param path: the PNG to write.
    :param title: the figure title.
    :param landmark_xy: where to mark the landmark (world metres), if known.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for label, record in runs:
        poses = np.array([p for p in record.trajectory.poses if p is not None], dtype=float)
        if len(poses) == 0:
            continue
        (line,) = ax.plot(poses[:, 0], poses[:, 1], lw=1.4, label=f"{label}: {record.status}")
        ax.plot(poses[0, 0], poses[0, 1], "o", color=line.get_color(), ms=4)
        x, y, heading = poses[-1]
        ax.arrow(
            x,
            y,
            0.05 * math.cos(math.radians(heading)),
            0.05 * math.sin(math.radians(heading)),
            head_width=0.03,
            color=line.get_color(),
        )
    if landmark_xy is not None:
        ax.plot(*landmark_xy, "s", color="red", ms=9, label="landmark")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def frame_strip(
    frames: Sequence[np.ndarray],
    centres: Sequence[tuple[float, float]],
    labels: Sequence[str],
    path: str | Path,
    title: str,
) -> Path:
    """Camera frames side by side, each with the detected landmark centre (cross) and the image centre (+).

    :param frames: RGB frames.
    :param centres: the detected centre per frame (NaN: not visible).
    :param labels: a caption per frame.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(frames), figsize=(2.6 * len(frames), 2.6), squeeze=False)
    for ax, frame, (x, y), label in zip(axes[0], frames, centres, labels):
        ax.imshow(frame)
        h, w = frame.shape[:2]
        ax.plot((w - 1) / 2, (h - 1) / 2, "+", color="white", ms=10, mew=1.5)
        if not (math.isnan(x) or math.isnan(y)):
            ax.plot(x, y, "x", color="yellow", ms=10, mew=2)
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
