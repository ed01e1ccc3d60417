"""What the linearisation predicts (``shared/notes/seed-002-observer-law.md``): the spectra of
H = L + B and of the observers' L + mu B, the Hurwitz condition of the (z_2, z_3) errors, and the
convergence rate of each part of the cascade.

Near the formation, with the observers converged (zeta = (omega_0, v_0)), the stacked errors
z~ = z - z_0 obey dz~_1 = -k_omega H z~_1 and, per eigenvalue lambda of H,

    s^2 + k1 lambda s + omega_0^2 (1 + k2 lambda) = 0,

so the slowest part of the cascade (observers, heading, (z_2, z_3)) sets the rate of the whole.
"""

import numpy as np

from formation_mj.graph import FormationGraph


def laplacian(a: np.ndarray) -> np.ndarray:
    """(N, N) L = diag(sum_j a_ij) - [a_ij] (``graph.FormationGraph``'s, for any weights)."""
    return FormationGraph(a, leader=0).laplacian


def eigenvalues(m: np.ndarray) -> np.ndarray:
    """(N,) eigenvalues of m, sorted by real part then imaginary part."""
    lam = np.linalg.eigvals(m)
    return lam[np.lexsort((lam.imag, lam.real))]


def z23_roots(lam: np.ndarray, k1: float, k2: float, omega0: float) -> np.ndarray:
    """(N, 2) roots s of s^2 + k1 lambda s + omega0^2 (1 + k2 lambda) for every eigenvalue."""
    lam = np.asarray(lam, dtype=complex)
    p, q = k1 * lam, omega0**2 * (1 + k2 * lam)
    root = np.sqrt(p * p - 4 * q)
    return np.stack([(-p + root) / 2, (-p - root) / 2], axis=-1)


def predict(a: np.ndarray, b: np.ndarray, k_omega: float, k_zeta: float, mu: float, k1: float,
            k2: float, omega0: float, period: float) -> dict[str, float]:  # fmt: skip
    """The linearised prediction for one graph and gain set.

    Args:
        a: (N, N) a_ij; b: (N,) b_i; omega0: the leader's turn rate [rad/s] (the RMS over a lap
            where it varies); period: h, the digital observers' Euler step [s].

    Returns:
        ``lambda_min_re`` smallest real part of eig(L + B); ``observer_lambda_min_re`` that of
        eig(L + mu B); rates [1/s] of the observers, of the heading and of (z_2, z_3), their
        minimum ``rate_predicted``; ``hurwitz`` 1 where every root has a negative real part (the
        note's continuous-time condition); ``observer_sampled_stable`` 1 where the observers'
        Euler step is stable too, |1 - h k_zeta lambda| < 1 for every eigenvalue of L + mu B (a
        condition of the sampled law, beyond the note).
    """
    lap = laplacian(a)
    lam = eigenvalues(lap + np.diag(b))
    lam_obs = eigenvalues(lap + np.diag(mu * b))
    roots = z23_roots(lam, k1, k2, omega0)
    rates = {
        "rate_observer": float(k_zeta * lam_obs.real.min()),
        "rate_heading": float(k_omega * lam.real.min()),
        "rate_z23": float(-roots.real.max()),
    }
    return {
        "lambda_min_re": float(lam.real.min()),
        "observer_lambda_min_re": float(lam_obs.real.min()),
        **rates,
        "rate_predicted": min(rates.values()),
        "hurwitz": float(min(rates.values()) > 0),
        "observer_sampled_stable": float(np.abs(1 - period * k_zeta * lam_obs).max() < 1),
    }
