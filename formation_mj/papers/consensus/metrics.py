"""The example law's claim series and metrics, each declared with ``produces``."""

import numpy as np

from formation_mj.kinds import produces


@produces("disagreement")
def signals(result) -> dict[str, np.ndarray]:
    """max_i ||(p_i - c_i) - mean_j (p_j - c_j)|| [m]: how far the team is from its shape."""
    return {"disagreement": result.recording.columns["place_error"].max(axis=1)}


@produces("disagreement_final_m")
def final(result, series) -> dict[str, float]:
    """The disagreement at the end [m]."""
    return {"disagreement_final_m": float(series["disagreement"][-1])}
