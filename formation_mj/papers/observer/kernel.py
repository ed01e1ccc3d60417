"""Seed 002's reconstructed law (``shared/notes/seed-002-observer-law.md``) as compiled arithmetic
(numba): the law's one copy, for R runs (every array has the run axis first).

- :func:`control`: the chained-form states of every robot (the note's (3.4)), the disagreements
  of z and of the observers zeta with the neighbours and the leader, the control
  (omega_i, v_i), the signals, and the observers' Euler step over h.
- :func:`periods`: the closed loop on the paper's unicycles (3.1) for many samples at once: the
  kernel above, the exact arc of a held (v, w) (``plants.kinematics``, the plant's own), and the
  recording's rows, in one call. The sampled loop (MuJoCo, faults) calls :func:`control` once per
  sample from ``ObserverLaw.step``.

Sums over the neighbours j run in order (as NumPy's ``sum(axis=-1)`` adds up to eight terms) and
angles wrap as NumPy's ``%`` does, so the bits are those of the NumPy law this replaced.
"""

import math

import numba
import numpy as np

from formation_mj.plants import kinematics

KERNEL = {"cache": True, "error_model": "numpy"}


@numba.njit(**KERNEL)
def wrap(angle):
    """An angle wrapped to [-pi, pi) [rad]: (angle + pi) % 2 pi - pi, Python's (and NumPy's)
    remainder with the divisor's sign."""
    a, b = angle + np.pi, 2 * np.pi
    m = np.fmod(a, b)
    if m != 0:
        if (b < 0) != (m < 0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m - np.pi


@numba.njit(**KERNEL)
def control(poses, s, s0, a, pinning, offsets, k_omega, k_zeta, k1, k2, h, command, zeta,
            z_error):  # fmt: skip
    """Every robot's command at a sample, and the observers moved on by h, in place.

    Args:
        poses: (R, N, 3) [m, m, rad]; s: (R, 5, N) the states (z_1, z_2, z_3, zeta_1, zeta_2),
            z written here, zeta advanced; s0: (R, 5) the leader's (z_10, z_20, z_30, omega_0,
            v_0).
        a: (R, N, N) a_ij; pinning: (R, 5, N) b_i for z, mu_i b_i for zeta; offsets: (R, 2, N)
            p_x, p_y [m]; k_omega, k_zeta, k1, k2: (R,) gains; h: the period [s].
        command: out (R, N, 2) (v_i, omega_i); zeta: out (R, 2, N) the observers at the sample;
            z_error: out (R, 3, N) z_i - z_0 (z_1 wrapped).
    """
    runs, n = poses.shape[0], poses.shape[1]
    e = np.empty((5, n))
    for r in range(runs):
        for i in range(n):  # z_1 = theta, z_2, z_3 of (x - p_x, y - p_y)
            theta = poses[r, i, 2]
            c, sn = math.cos(theta), math.sin(theta)
            dx, dy = poses[r, i, 0] - offsets[r, 0, i], poses[r, i, 1] - offsets[r, 1, i]
            s[r, 0, i], s[r, 1, i], s[r, 2, i] = theta, dx * c + dy * sn, dx * sn - dy * c
        # e = sum_j a_ij (s_i - s_j) + w_i (s_i - s_0), component 0 an angle
        for q in range(5):
            for i in range(n):
                total = 0.0
                for j in range(n):
                    pair = s[r, q, i] - s[r, q, j]
                    if q == 0:
                        pair = wrap(pair)
                    total += a[r, i, j] * pair
                lead = s[r, q, i] - s0[r, q]
                if q == 0:
                    lead = wrap(lead)
                if q < 3:
                    z_error[r, q, i] = lead
                e[q, i] = total + pinning[r, q, i] * lead
        for i in range(n):
            # omega_i = zeta_1i - k_omega e_1i
            # v_i = zeta_2i + (omega_i - zeta_1i) z_3i - k1 e_2i - k2 zeta_1i e_3i
            zeta1, zeta2 = s[r, 3, i], s[r, 4, i]
            feedback = -k_omega[r] * e[0, i]
            command[r, i, 0] = (
                zeta2 + feedback * s[r, 2, i] - k1[r] * e[1, i] - k2[r] * zeta1 * e[2, i]
            )
            command[r, i, 1] = zeta1 + feedback
            zeta[r, 0, i], zeta[r, 1, i] = zeta1, zeta2
            # the observers, Euler over h: zeta_i -= h k_zeta (disagreement of zeta)
            s[r, 3, i] -= h * k_zeta[r] * e[3, i]
            s[r, 4, i] -= h * k_zeta[r] * e[4, i]


@numba.njit(**KERNEL)
def periods(first, last, h, poses, velocities, alive, s, leaders, a, pinning, offsets, k_omega,
            k_zeta, k1, k2, rec_poses, rec_velocities, rec_commands, rec_positions, rec_zeta,
            rec_z_error, rec_leader):  # fmt: skip
    """Samples first .. last - 1 of the closed loop on the unicycles: observe, :func:`control`,
    record row k, hold the command over h (``kinematics.arc``). ``leaders`` (K, R, 10): each
    sample's leader row (``ObserverLaw.leader``). Returns the samples stepped: fewer than
    last - first where a live run's state turned non-finite in the last of them."""
    runs, n = poses.shape[0], poses.shape[1]
    command = np.empty((runs, n, 2))
    zeta = np.empty((runs, 2, n))
    z_error = np.empty((runs, 3, n))
    for k in range(first, last):
        q0 = leaders[k - first]
        rec_poses[:, k] = poses
        rec_velocities[:, k] = velocities
        rec_positions[:, k] = poses[:, :, :2]
        control(poses, s, q0[:, :5], a, pinning, offsets, k_omega, k_zeta, k1, k2, h, command,
                zeta, z_error)  # fmt: skip
        rec_commands[:, k] = command
        rec_zeta[:, k] = zeta
        rec_z_error[:, k] = z_error
        rec_leader[:, k] = q0[:, 5:]
        velocities[:] = command
        kinematics.arc(poses, velocities, h)  # (3.1), exactly
        if kinematics.diverged(poses, alive):
            return k - first + 1
    return last - first
