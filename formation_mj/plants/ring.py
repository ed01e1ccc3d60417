"""Where robots on the taped circle are (seed 003): chords, the nearest robot each way, the
robots a departure has hit, and the light sensors both plants record. Shared by the paper's model
(``plants/track.py``), the sonar robots in MuJoCo (``plants/sonar.py``) and the paper's metrics.
"""

import numpy as np

# Downward light sensors of the sonar robot (mjcf/sonar.xml): both plants record as many.
LIGHT_SENSORS = 3


def chord(gap: np.ndarray, radius: float) -> np.ndarray:
    """Distance between two points of the circle ``gap`` [rad] apart."""
    return 2 * radius * np.abs(np.sin(np.asarray(gap) / 2))


def faulty(faults, n: int, iteration: int) -> np.ndarray:
    """(N,) True for the robots a list of ``Departure`` has hit by ``iteration``."""
    hit = np.zeros(n, dtype=bool)
    for f in faults:
        if iteration >= f.iteration:
            hit[f.robot - 1] = True
    return hit


def neighbours(phases: np.ndarray, present: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., N, 2) indices of the nearest present robot behind and ahead of each robot, and
    (..., N, 2) their gaps [rad] in (0, 2 pi), of (..., N) phases; -1 and inf where there is
    none."""
    n = phases.shape[-1]
    ahead = np.mod(phases[..., None, :] - phases[..., :, None], 2 * np.pi)  # [i, j]: j ahead by
    behind = np.mod(phases[..., :, None] - phases[..., None, :], 2 * np.pi)
    index = np.full((*phases.shape, 2), -1)
    gaps = np.full((*phases.shape, 2), np.inf)
    for k, table in enumerate((behind, ahead)):
        table = np.where(present[..., None, :] & ~np.eye(n, dtype=bool), table, np.inf)
        index[..., k] = np.argmin(table, axis=-1)
        gaps[..., k] = np.take_along_axis(table, index[..., k, None], -1)[..., 0]
    index[~np.isfinite(gaps)] = -1
    return index, gaps
