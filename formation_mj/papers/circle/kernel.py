"""Seed 000's law (12)-(14) on its three schedules, periodic (12), event-triggered (23) and
self-triggered (45), as compiled arithmetic (numba): the law's one copy, for R runs (every array
has the run axis first).

- :func:`measure`: what robot i senses at a sample, p_hat_i (5), alpha_i (7), l_i(t) and
  delta_i = alpha_i / alpha_i*.
- :func:`decide`: which robots compute at sample k (their schedule, the trigger (23) from the
  deltas they received), their held l_i, g_i (13) and delta_i, the bound (33) or (45) on the next
  interval, and the command (14) of every robot.
- :func:`periods`: the closed loop on the single integrator (4) for many samples at once, where
  every delta arrives in the sample it is sent (no message fault, no robot fault): the two
  kernels above, p += u h, and the recording's rows, in one call. The sampled loop (MuJoCo,
  faults) calls :func:`measure` and :func:`decide` once per sample from ``CircleFormation.step``,
  with the network between them.

The thresholds divide by rho e^{|l_i|}: they are computed in log space (see ``law.py``). NumPy's
elementwise functions are written out where their definitions matter to the bits (``np.mod``,
``np.logaddexp``).
"""

import math

import numba
import numpy as np

from formation_mj.plants import kinematics

KERNEL = {"cache": True, "error_model": "numpy"}
TWO_PI = 2 * math.pi
LOG2 = math.log(2.0)
PERIODIC, EVENT, SELF = 0, 1, 2  # the schedules
SCHEDULES = {"periodic": PERIODIC, "event": EVENT, "self": SELF}  # by the [law] table's trigger


@numba.njit(**KERNEL)
def _mod(a, b):
    """np.mod of floats: the remainder with the divisor's sign (npy_divmod)."""
    m = np.fmod(a, b)  # exact, as C fmod
    if m != 0:
        if (b < 0) != (m < 0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


@numba.njit(**KERNEL)
def _logaddexp(x, y):
    """np.logaddexp (npy_logaddexp): log(e^x + e^y) without overflow."""
    if x == y:
        return x + LOG2
    d = x - y
    if d > 0:
        return x + math.log1p(math.exp(-d))
    if d <= 0:
        return y + math.log1p(math.exp(d))
    return d  # NaN


@numba.njit(**KERNEL)
def measure(positions, target, plus, radius2, alpha_star, p_hat, alpha, squared, l_now, delta):
    """p_hat_i = p_i - p_0 (5), alpha_i = angle p_i p_0 p_{i+} in [0, 2 pi) (7), ||p_hat_i||^2,
    l_i = r^2 - ||p_hat_i||^2 and delta_i = alpha_i / alpha_i*, into the outputs (R, N[, 2]).

    positions (R, N, 2), target (R, 2), plus (N,) the index of each robot's i+, radius2 (R,),
    alpha_star (R, N)."""
    runs, n = positions.shape[0], positions.shape[1]
    theta = np.empty(n)
    for r in range(runs):
        for i in range(n):
            x = positions[r, i, 0] - target[r, 0]
            y = positions[r, i, 1] - target[r, 1]
            p_hat[r, i, 0], p_hat[r, i, 1] = x, y
            theta[i] = math.atan2(y, x)
            squared[r, i] = x * x + y * y
            l_now[r, i] = radius2[r] - squared[r, i]
        for i in range(n):
            alpha[r, i] = _mod(theta[plus[i]] - theta[i], TWO_PI)
            delta[r, i] = alpha[r, i] / alpha_star[r, i]


@numba.njit(**KERNEL)
def decide(k, h, schedule, p_hat, alpha, l_now, delta, minus, plus_in, prev, n_lt, lt_own,
           lt_minus, lt_plus, gamma, sigma_gamma, w_own, w_minus, unit2, log_rho, log_nul,
           log_33, log_sqrt_n_rho, log_sigma, log_45, phi, k_r, started, next_sample, held_l,
           held_g, held_delta, tau_45, underflow, u, due, zeno, m):  # fmt: skip
    """Sample k of every run: the robots due, their held values, the bound on the next interval
    and the command (14), in place. Returns whether any robot of any run computed.

    Args:
        schedule: PERIODIC, EVENT or SELF.
        p_hat, alpha, l_now, delta: (R, N[, 2]) from :func:`measure`.
        minus, plus_in: (R, N) delta of i- and i+ as robot i received them (event-triggered).
        prev: (N,) the index of each robot's i-; n_lt (R, N, N) L_d^T of (22) and lt_own,
            lt_minus, lt_plus its three diagonals (R, N).
        gamma, sigma_gamma: (R, N) gamma_i of Lemma 2 and sigma gamma_i; w_own, w_minus the
            weights of (13).
        unit2 .. log_45: (R,) l's length unit squared and the logs of (23), (33) and (45)'s
            constants; phi, k_r (R,) the gains.
        started, next_sample, held_l, held_g, held_delta, tau_45, underflow: the schedules' and
            the law's state (R, N), underflow (R,).
        u, due, zeno, m: out: (R, N, 2) commands [m/s], (R, N) who computed, the bound on the
            next interval [s], and (R,) argmax_j |gamma_j delta_bar_j| of each run.
    """
    runs, n = alpha.shape[0], alpha.shape[1]
    computed = False
    tau = np.empty(n)
    for r in range(runs):
        scale_den = log_rho[r]
        for i in range(n):
            if schedule == PERIODIC:
                due[r, i] = True
                zeno[r, i] = h
            elif schedule == EVENT:
                # f_i = |e_i| - sigma |gamma_i delta_bar_i| / (||Upsilon L_d^T|| rho e^|l_i|) (23),
                # delta_bar = L_d^T delta from own delta and the neighbours' received ones
                delta_bar = lt_own[r, i] * delta[r, i] + lt_minus[r, i] * minus[r, i]
                delta_bar += lt_plus[r, i] * plus_in[r, i]
                e = held_delta[r, i] - delta[r, i]
                log_thr = math.log(sigma_gamma[r, i] * abs(delta_bar))  # log 0 = -inf
                log_thr -= log_nul[r] + (scale_den + abs(l_now[r, i]) / unit2[r])
                threshold = math.exp(log_thr)  # 0 where e^{|l_i|} would overflow
                if threshold == 0:
                    underflow[r] += 1
                due[r, i] = (abs(e) - threshold > 0) or not started[r, i]
                started[r, i] = started[r, i] or due[r, i]
                # tau_m of (33) at the current |l_i|
                log_den = _logaddexp(log_sqrt_n_rho[r] + abs(l_now[r, i]) / unit2[r], log_sigma[r])
                zeno[r, i] = math.exp(log_33[r] - log_den)
            else:
                due[r, i] = next_sample[r, i] <= k
                zeno[r, i] = tau_45[r, i]  # the interval (45) last predicted
        anyone = False
        for i in range(n):
            anyone = anyone or due[r, i]
        if anyone:
            computed = True
            for i in range(n):
                if due[r, i]:
                    held_l[r, i] = l_now[r, i]
                    g = (w_own[r, i] * alpha[r, i] - w_minus[r, i] * alpha[r, prev[i]]) / TWO_PI
                    held_g[r, i] = 1 + g  # (13)
                    held_delta[r, i] = delta[r, i]
            if schedule == SELF:
                # tau_i = 2 pi / (phi (b + 1) ||L_d^T|| rho e^{|l_i|}) of (45), the next event
                # at the first sample at or after k h + tau_i
                for i in range(n):
                    tau[i] = math.exp(log_45[r] - (log_rho[r] + abs(l_now[r, i]) / unit2[r]))
                    if tau[i] == 0:
                        underflow[r] += 1
                for i in range(n):
                    if due[r, i]:
                        tau_45[r, i] = tau[i]
                        steps = max(1.0, math.ceil(tau[i] / h - 1e-9))
                        next_sample[r, i] = k + int(steps)
                    zeno[r, i] = tau_45[r, i]
            # delta_bar of the true deltas: an analysis quantity, no robot sees it
            best, m[r] = -1.0, 0
            for i in range(n):
                s = 0.0
                for j in range(n):
                    s += n_lt[r, i, j] * delta[r, j]
                value = abs(gamma[r, i] * s)
                if value > best:
                    best, m[r] = value, i
        for i in range(n):  # (14): u_i = phi g_i [[k_r l_i, -1], [1, k_r l_i]] p_hat_i
            kl = k_r[r] * held_l[r, i]
            gain = phi[r] * held_g[r, i]
            x, y = p_hat[r, i, 0], p_hat[r, i, 1]
            u[r, i, 0] = gain * (kl * x - y)
            u[r, i, 1] = gain * (x + kl * y)
    return computed


@numba.njit(**KERNEL)
def periods(first, last, h, schedule, positions, velocities, alive, target, plus, prev,
            radius2, alpha_star, n_lt, lt_own, lt_minus, lt_plus, gamma, sigma_gamma, w_own,
            w_minus, unit2, log_rho, log_nul, log_33, log_sqrt_n_rho, log_sigma, log_45, phi,
            k_r, started, next_sample, held_l, held_g, held_delta, tau_45, underflow,
            rec_positions, rec_velocities, rec_commands, rec_alpha, rec_radius, rec_event,
            rec_zeno, rec_m):  # fmt: skip
    """Samples first .. last - 1 of the closed loop on the single integrator: observe, measure,
    every delta delivered in its sample, decide, record row k, p += u h (4). ``rec_m`` (K, R):
    each sample's m (for the samples where someone computed). Returns the samples stepped: fewer
    than last - first where a live run's state turned non-finite in the last of them."""
    runs, n = positions.shape[0], positions.shape[1]
    p_hat = np.empty((runs, n, 2))
    alpha, squared, l_now = np.empty((runs, n)), np.empty((runs, n)), np.empty((runs, n))
    delta, minus, plus_in = np.empty((runs, n)), np.empty((runs, n)), np.empty((runs, n))
    zeno = np.empty((runs, n))
    u = np.empty((runs, n, 2))
    due = np.empty((runs, n), dtype=np.bool_)
    m = np.zeros(runs, dtype=np.int64)
    for k in range(first, last):
        measure(positions, target, plus, radius2, alpha_star, p_hat, alpha, squared, l_now,
                delta)  # fmt: skip
        for r in range(runs):
            for i in range(n):
                minus[r, i], plus_in[r, i] = delta[r, prev[i]], delta[r, plus[i]]
        decide(k, h, schedule, p_hat, alpha, l_now, delta, minus, plus_in, prev, n_lt, lt_own,
               lt_minus, lt_plus, gamma, sigma_gamma, w_own, w_minus, unit2, log_rho, log_nul,
               log_33, log_sqrt_n_rho, log_sigma, log_45, phi, k_r, started, next_sample,
               held_l, held_g, held_delta, tau_45, underflow, u, due, zeno, m)  # fmt: skip
        rec_positions[:, k] = positions
        rec_velocities[:, k] = velocities
        rec_commands[:, k] = u
        rec_alpha[:, k] = alpha
        for r in range(runs):
            for i in range(n):
                rec_radius[r, k, i] = math.sqrt(squared[r, i])
        rec_event[:, k] = due
        rec_zeno[:, k] = zeno
        rec_m[k - first] = m
        velocities[:] = u
        kinematics.drift(positions, velocities, h)  # the single integrator (4)
        if kinematics.diverged(positions, alive):
            return k - first + 1
    return last - first
