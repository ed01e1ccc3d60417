"""Seed 001's laws (23)-(24) with the repulsive fields (20)-(22) as compiled arithmetic (numba):
the law's one copy, for R runs (every array has the run axis first).

- :func:`messages`: what each robot broadcasts, its front point (2), its velocity (3), heading
  and turn rate.
- :func:`control`: the command of every robot from its own state and what it heard, and the
  signals the metrics read.
- :func:`periods`: the closed loop on the paper's kinematic model (1) for many periods at once,
  where every message arrives in the sample it is sent (no message fault, no robot fault): the
  two kernels above, the exact arc of a held (v, w) (``plants.kinematics``, the plant's own), and
  the recording's rows, in one call. The
  sampled loop (MuJoCo, faults) calls the same two kernels once per period from ``TvfLaw.step``.

Sums run over the robots in index order, as written in the equations.
"""

import math

import numba
import numpy as np

from formation_mj.plants import kinematics

KERNEL = {"cache": True, "error_model": "numpy"}


@numba.njit(**KERNEL)
def messages(poses, velocities, ell, own):
    """Each robot's message into own (R, N, 6): alpha_i (2), d alpha_i / dt (3), theta_i, w_i.

    poses (R, N, 3), velocities (R, N, 2) (v, w), ell (R,) the front point [m]."""
    for r in range(poses.shape[0]):
        for i in range(poses.shape[1]):
            theta, v, w = poses[r, i, 2], velocities[r, i, 0], velocities[r, i, 1]
            c, s = math.cos(theta), math.sin(theta)
            own[r, i, 0] = poses[r, i, 0] + ell[r] * c  # eq. (2)
            own[r, i, 1] = poses[r, i, 1] + ell[r] * s
            lw = ell[r] * w  # A_i(theta_i) [v, w] = v heading + l w normal, eq. (3)
            own[r, i, 2] = v * c - lw * s
            own[r, i, 3] = v * s + lw * c
            own[r, i, 4] = theta
            own[r, i, 5] = w


@numba.njit(**KERNEL)
def control(own, heard, averaging, c_bar, k, ell, d, epsilon, leader, rotating, m, dm, mu, dmu,
            command, alpha_star_true, alpha_star, error, error_heard, field):  # fmt: skip
    """Laws (23)-(24) for every robot of every run, into the outputs (R, N, ...).

    Args:
        own: (R, N, 6) every robot's own message (:func:`messages`), its state at the sample.
        heard: (R, N, N, 6) what robot i holds of robot j (zero where i does not listen to j).
        averaging: (R, N, N) (1/g_i) a_ij; c_bar: (R, N, 2) (1/g_i) sum_j c_ji; k: (R, N) the
            gains of eq. (13); ell, d, epsilon: (R,) front point [m], field radius [m] and gain.
        leader: 0-based index n; rotating: C_ji turns with the leader, eq. (7) (else the world
            frame).
        m, dm: (R, 2) m(t) and dm/dt; mu, dmu: (R,) mu(t) and dmu/dt.
        command: (R, N, 2) (v, w); alpha_star_true: alpha_i* of every robot's state;
            alpha_star: alpha_i* from what it heard; error, error_heard: (R, N) their errors;
            field: (R, N) whether robot i is in some field (22).
    """
    runs, n = own.shape[0], own.shape[1]
    n_ = leader
    for r in range(runs):
        # the leader's heading as every robot has it (the world frame: R = I, dR/dt = 0)
        c_n, s_n = math.cos(own[r, n_, 4]), math.sin(own[r, n_, 4])
        for i in range(n):
            alpha_x, alpha_y = own[r, i, 0], own[r, i, 1]
            if rotating:
                theta_n = own[r, n_, 4] if i == n_ else heard[r, i, n_, 4]
                w_n = own[r, n_, 5] if i == n_ else heard[r, i, n_, 5]
                cn, sn = math.cos(theta_n), math.sin(theta_n)
                ct, st = c_n, s_n
            else:
                cn, sn, w_n, ct, st = 1.0, 0.0, 0.0, 1.0, 0.0
            # R(theta_n) c_bar_i, eq. (8), and dR/dt c_bar_i = R [[0, -1], [1, 0]] w_n c_bar_i (10)
            rc_x = cn * c_bar[r, i, 0] - sn * c_bar[r, i, 1]
            rc_y = sn * c_bar[r, i, 0] + cn * c_bar[r, i, 1]
            drc_x, drc_y = -rc_y * w_n, rc_x * w_n
            if i == n_:  # the leader tracks m(t), eq. (23)
                star_x, star_y = m[r, 0], m[r, 1]
                star_dx, star_dy = dm[r, 0], dm[r, 1]
                true_x, true_y = m[r, 0], m[r, 1]
            else:
                # alpha_i* = (1/g_i) sum_j (alpha_j + C_ji), C_ji = mu R(theta_n) c_ji: (7), §2.3
                sx = sy = sdx = sdy = tx = ty = 0.0
                for j in range(n):
                    a = averaging[r, i, j]
                    sx += a * heard[r, i, j, 0]
                    sy += a * heard[r, i, j, 1]
                    sdx += a * heard[r, i, j, 2]
                    sdy += a * heard[r, i, j, 3]
                    tx += a * own[r, j, 0]
                    ty += a * own[r, j, 1]
                star_x, star_y = sx + mu[r] * rc_x, sy + mu[r] * rc_y
                # d alpha_i*/dt = (1/g_i) sum_j (d alpha_j/dt + dC_ji/dt), dC_ji/dt of eq. (9)
                star_dx = sdx + (dmu[r] * rc_x + mu[r] * drc_x)
                star_dy = sdy + (dmu[r] * rc_y + mu[r] * drc_y)
                # the same from every robot's state at the sample (what Theorem 1 is about)
                true_x = tx + mu[r] * (ct * c_bar[r, i, 0] - st * c_bar[r, i, 1])
                true_y = ty + mu[r] * (st * c_bar[r, i, 0] + ct * c_bar[r, i, 1])
            e_x, e_y = alpha_x - star_x, alpha_y - star_y  # eqs. (14)-(15)
            et_x, et_y = alpha_x - true_x, alpha_y - true_y
            # beta_i = epsilon [[1, -1], [1, 1]] sum_j delta_ij (alpha_i - alpha_j), (20)-(22)
            bx = by = 0.0
            inside = False
            for j in range(n):
                dx, dy = alpha_x - own[r, j, 0], alpha_y - own[r, j, 1]
                dist2 = dx * dx + dy * dy
                if dist2 <= d[r] * d[r] and dist2 > 0:  # eq. (22), j != i
                    bx += dx
                    by += dy
                    inside = True
            beta_x = epsilon[r] * bx - epsilon[r] * by
            beta_y = epsilon[r] * bx + epsilon[r] * by
            # u_i = -K tanh(e_i) + d alpha_i*/dt + beta_i, eqs. (23)-(24)
            u_x = -k[r, i] * math.tanh(e_x) + star_dx + beta_x
            u_y = -k[r, i] * math.tanh(e_y) + star_dy + beta_y
            theta = own[r, i, 4]
            c, s = math.cos(theta), math.sin(theta)
            command[r, i, 0] = c * u_x + s * u_y  # A_i^-1 u = [heading . u, normal . u / l]
            command[r, i, 1] = (c * u_y - s * u_x) / ell[r]
            alpha_star_true[r, i, 0], alpha_star_true[r, i, 1] = true_x, true_y
            alpha_star[r, i, 0], alpha_star[r, i, 1] = star_x, star_y
            error[r, i] = math.sqrt(et_x * et_x + et_y * et_y)
            error_heard[r, i] = math.sqrt(e_x * e_x + e_y * e_y)
            field[r, i] = inside


@numba.njit(**KERNEL)
def periods(first, last, h, poses, velocities, alive, listens, averaging, c_bar, k, ell, d,
            epsilon, leader, rotating, m, dm, mu, dmu, rec_poses, rec_velocities, rec_commands,
            rec_alpha, rec_true, rec_heard, rec_error, rec_error_heard, rec_field):  # fmt: skip
    """Periods first .. last - 1 of the closed loop on the kinematic model: observe, messages
    (each delivered in its sample to the robots that listen), control (23)-(24), record row k,
    hold the command over h (``kinematics.arc``). m, dm (K, R, 2) and mu, dmu (K, R) are the references
    at those periods. Returns the periods stepped: fewer than last - first where a live run's
    state turned non-finite in the last of them.
    """
    runs, n = poses.shape[0], poses.shape[1]
    own = np.empty((runs, n, 6))
    heard = np.zeros((runs, n, n, 6))
    command = np.empty((runs, n, 2))
    true = np.empty((runs, n, 2))
    star = np.empty((runs, n, 2))
    error = np.empty((runs, n))
    error_heard = np.empty((runs, n))
    field = np.empty((runs, n), dtype=np.bool_)
    for kk in range(first, last):
        row = kk - first
        messages(poses, velocities, ell, own)
        for r in range(runs):
            for i in range(n):
                for j in range(n):
                    if listens[r, i, j]:
                        heard[r, i, j, :] = own[r, j, :]
        control(own, heard, averaging, c_bar, k, ell, d, epsilon, leader, rotating, m[row],
                dm[row], mu[row], dmu[row], command, true, star, error, error_heard, field)  # fmt: skip
        rec_poses[:, kk] = poses
        rec_velocities[:, kk] = velocities
        rec_commands[:, kk] = command
        rec_alpha[:, kk] = own[:, :, 0:2]
        rec_true[:, kk] = true
        rec_heard[:, kk] = star
        rec_error[:, kk] = error
        rec_error_heard[:, kk] = error_heard
        rec_field[:, kk] = field
        velocities[:] = command
        kinematics.arc(poses, velocities, h)  # (1), exactly
        if kinematics.diverged(poses, alive):
            return kk - first + 1
    return last - first
