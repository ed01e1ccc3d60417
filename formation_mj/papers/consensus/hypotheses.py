"""The example law's hypotheses on a point of a domain, beyond its ``[law]`` table's checks (a
positive gain, a graph whose every robot hears the leader through it)."""

import numpy as np


def check(spec, poses: np.ndarray) -> list[str]:
    """Places c_i two robots share: the formation would ask them to be in one place."""
    c = np.asarray(spec.law.offsets, dtype=float)
    out = []
    for i in range(len(c)):
        for j in range(i + 1, len(c)):
            if np.array_equal(c[i], c[j]):
                out.append(f"R{i + 1} and R{j + 1} share the place c = {tuple(c[i])}")
    return out
