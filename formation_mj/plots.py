"""What every paper's figures share: one column of axes per plant, saved as PNG (matplotlib, Agg).

Imported only by the papers' ``figures`` modules, which ``outputs.write_figures`` imports when it
draws.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from formation_mj.recording import Outcome


def figure_row(outcomes: list[Outcome], title: str):
    """A figure with one column of axes per plant, under a title."""
    fig, axes = plt.subplots(1, len(outcomes), figsize=(8 * len(outcomes), 5.6), squeeze=False)
    fig.suptitle(title)
    return fig, axes[0]


def save(fig: plt.Figure, path: Path) -> None:
    """Write a PNG and free the figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
