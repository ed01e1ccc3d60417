"""What every paper's figures share: one column of axes per plant, saved as PNG (matplotlib, Agg).

Imported only by the papers' ``figures`` modules, which ``outputs.write_figures`` imports when it
draws.
"""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from formation_mj.recording import Outcome


def figure_row(outcomes: list[Outcome], title: str):
    """A figure with one column of axes per plant, under a title."""
    fig, axes = plt.subplots(1, len(outcomes), figsize=(8 * len(outcomes), 5.6), squeeze=False)
    fig.suptitle(title)
    return fig, axes[0]


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) thinned to the smallest and the largest sample of each of ``buckets`` runs, in time
    order: a line through them looks like one through every sample (no peak is lost) and draws
    in a fraction of the time (a 160 s run at 0.5 ms is 320 000 samples a line)."""
    n = len(t)
    if n <= 2 * buckets:
        return t, y
    size = n // buckets
    runs = y[: size * buckets].reshape(buckets, size)
    lo, hi = runs.argmin(axis=1), runs.argmax(axis=1)
    picks = np.arange(buckets)[:, None] * size + np.sort(np.stack([lo, hi], axis=1), axis=1)
    keep = np.concatenate([picks.ravel(), np.arange(size * buckets, n)])
    return t[keep], y[keep]


def save(fig: plt.Figure, path: Path) -> None:
    """Write a PNG and free the figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
