"""Seed 004's arm law (12)-(14), (20)-(21) and (24) as compiled arithmetic (numba).

The law is evaluated hundreds of thousands of times per arm and run, at every integrator stage
(the continuous oracle) or every self-chosen period (the digital controller); in NumPy each
evaluation of these few 2 x 3 products cost about 0.25 ms of interpreter overhead. The arithmetic
is the same, line for line, as the equations it is numbered with; Pinocchio still supplies the
terms that depend on the arm's inertia (Y_d), between the two kernels:

1. :func:`reference`: q-dot_r (12), its exact derivative q-ddot_r (13b) and theta-hat_k' (14b), from the
   link directions of a planar chain, u_k = (cos phi_k, sin phi_k) with phi = S q + phi_0 (S and
   phi_0 are read from Pinocchio once per arm model: ``ArmModel.link_rates``,
   ``ArmModel.link_angles0``, checked against its forward kinematics there).
2. :func:`torque`: (14a) with the observer (14c)-(14d), or the baseline (24).

Constants travel in one float array (``CONSTANTS`` names its slots), so a call unboxes few
arguments.
"""

import numba
import numpy as np

#: Slots of the constants array of :func:`reference` and :func:`torque`.
CONSTANTS = (
    "alpha", "kappa", "q_target", "gamma_k", "measured_rates", "jdot_adaptation", "bounded",
    "theta_low", "theta_high", "K", "gamma_d", "gamma_mu", "k_mu", "boundary_layer",
)  # fmt: skip
ALPHA, KAPPA, Q_TARGET, GAMMA_K, MEASURED, JDOT, BOUNDED, LOW, HIGH = range(9)
K_GAIN, GAMMA_D, GAMMA_MU, K_MU, PHI = range(9, 14)

#: Width of the projection's layer inside each face of law.theta_k_bounds [m]. The smooth
#: projection of adaptive control (the projection operator's boundary layer, Lavretsky & Wise 2013):
#: zeroing an outward rate at the face would make the rate jump there, and LSODA then grinds
#: at every touch; fading it linearly across the layer keeps the rate Lipschitz and the box
#: invariant (the rate vanishes at the face itself).
PROJECTION_LAYER = 0.05


def constants(c: dict) -> np.ndarray:
    """The constants array from an ArmController's fields (see :data:`CONSTANTS`)."""
    bounds = c["theta_k_bounds"] or (0.0, 0.0)
    values = {
        "alpha": c["alpha"],
        "kappa": c["redundancy_gain"],
        "q_target": c["redundancy_target"],
        "gamma_k": c["gamma_k"],
        "measured_rates": float(c["regressor_rates"] == "measured"),
        "jdot_adaptation": float(c["jdot_adaptation"]),
        "bounded": float(c["theta_k_bounds"] is not None),
        "theta_low": bounds[0],
        "theta_high": bounds[1],
        "K": c["K"],
        "gamma_d": c["gamma_d"],
        "gamma_mu": c["gamma_mu"],
        "k_mu": c["k_mu"],
        "boundary_layer": c["boundary_layer"],
    }
    return np.array([float(values[name]) for name in CONSTANTS])


@numba.njit(cache=True, error_model="numpy")
def _mm(a, b):
    """a @ b for small matrices (no BLAS call)."""
    out = np.zeros((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc
    return out


@numba.njit(cache=True, error_model="numpy")
def _mv(a, v):
    """a @ v for a small matrix and vector."""
    out = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        acc = 0.0
        for k in range(a.shape[1]):
            acc += a[i, k] * v[k]
        out[i] = acc
    return out


@numba.njit(cache=True, error_model="numpy")
def _inv2(a):
    """Inverse of a 2 x 2 matrix."""
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    out = np.empty((2, 2))
    out[0, 0], out[0, 1] = a[1, 1] / det, -a[0, 1] / det
    out[1, 0], out[1, 1] = -a[1, 0] / det, a[0, 0] / det
    return out


@numba.njit(cache=True, error_model="numpy")
def reference(q, dq, x, dx, xh, vh, ah, theta_k, S, phi0, c):
    """Reference velocity (12), its exact derivative (13b) and the kinematic rate (14b).

    Args:
        q, dq: (n,) joint angles [rad] and rates [rad/s]; x, dx: (2,) end effector [m, m/s].
        xh, vh, ah: (2,) this robot's estimates x-hat, v-hat, a-hat.
        theta_k: (n,) link-length estimates [m].
        S: (n, n) joint rates -> link angular rates; phi0: (n,) link angles at q = 0 [rad].
        c: the constants (:data:`CONSTANTS`).

    Returns:
        dq_r (n,), ddq_r (n,), theta-hat_k' (n,) and ||Y_k||_F^2 of the regressor in (14b).
    """
    n = q.shape[0]
    alpha = c[ALPHA]
    phi = _mv(S, q) + phi0
    U = np.empty((2, n))
    R = np.empty((2, n))  # rot90(u_k): d(tip of link k)/d(its angle), per unit length
    for k in range(n):
        U[0, k], U[1, k] = np.cos(phi[k]), np.sin(phi[k])
        R[0, k], R[1, k] = -U[1, k], U[0, k]
    Rt = np.empty((2, n))
    for k in range(n):
        Rt[0, k], Rt[1, k] = R[0, k] * theta_k[k], R[1, k] * theta_k[k]
    J = _mm(Rt, S)  # (3): J-hat y = Y_k(q, y) theta-hat_k
    x_err = x - xh  # x-tilde
    dx_err = dx - vh  # x-tilde dot
    w = vh - alpha * x_err  # x-hat dot - alpha x-tilde
    dw = ah - alpha * dx_err  # x-hat ddot - alpha x-tilde dot
    redundant = n > 2
    if redundant:
        M_inv = _inv2(_mm(J, J.T.copy()))
        J_pinv = _mm(J.T.copy(), M_inv)  # J-hat^+ = J-hat^T (J-hat J-hat^T)^-1
    else:
        M_inv = np.zeros((2, 2))
        J_pinv = _inv2(J)  # nonredundant: J-hat^+ = J-hat^-1
    dq_r = _mv(J_pinv, w)  # (12)
    lam = np.zeros(n)
    dlam = np.zeros(n)
    if redundant:  # lambda_i = [0; 0.9 (pi/3 - q_i2); 0], §4
        lam[1] = c[KAPPA] * (c[Q_TARGET] - q[1])
        dlam[1] = -c[KAPPA] * dq[1]
        dq_r += lam - _mv(J_pinv, _mv(J, lam))  # + (I - J-hat^+ J-hat) lambda
    rates = dq if c[MEASURED] > 0 else dq_r  # Y_k(q, dq) (Corollary 1) or Y_k(q, dq_r) (14b)
    Sr = _mv(S, rates)
    e = dx_err / alpha + 2.0 * x_err
    dtheta_k = np.empty(n)
    yk2 = 0.0
    for k in range(n):  # Y_k = rot90(U) diag(S rates)
        y0, y1 = R[0, k] * Sr[k], R[1, k] * Sr[k]
        yk2 += y0 * y0 + y1 * y1
        dtheta_k[k] = c[GAMMA_K] * (y0 * e[0] + y1 * e[1])  # (14b)
    if c[BOUNDED] > 0:  # projection: an outward rate fades to zero across a layer inside each face
        for k in range(n):
            if dtheta_k[k] < 0:
                dtheta_k[k] *= min(max((theta_k[k] - c[LOW]) / PROJECTION_LAYER, 0.0), 1.0)
            else:
                dtheta_k[k] *= min(max((c[HIGH] - theta_k[k]) / PROJECTION_LAYER, 0.0), 1.0)
    # dJ-hat/dt: the link directions turn, d rot90(u_k)/dt = -u_k (S dq)_k, and (optionally)
    # the length estimates move.
    Sd = _mv(S, dq)
    G = np.empty((2, n))
    for k in range(n):
        turn = -theta_k[k] * Sd[k]
        grow = dtheta_k[k] if c[JDOT] > 0 else 0.0
        G[0, k] = U[0, k] * turn + R[0, k] * grow
        G[1, k] = U[1, k] * turn + R[1, k] * grow
    dJ = _mm(G, S)
    if redundant:  # (13b)'s formula for d(J-hat^+)/dt
        dJ_pinv = _mm(dJ.T.copy(), M_inv) - _mm(
            J_pinv, _mm(_mm(dJ, J.T.copy()) + _mm(J, dJ.T.copy()), M_inv)
        )
    else:
        dJ_pinv = -_mm(_mm(J_pinv, dJ), J_pinv)
    ddq_r = _mv(dJ_pinv, w) + _mv(J_pinv, dw)  # (13b)
    if redundant:  # + d/dt((I - J-hat^+ J-hat) lambda)
        ddq_r += dlam - _mv(dJ_pinv, _mv(J, lam)) - _mv(J_pinv, _mv(dJ, lam) + _mv(J, dlam))
    return dq_r, ddq_r, dtheta_k, yk2


@numba.njit(cache=True, error_model="numpy")
def torque(Y_d, s, theta_d, mu, c):
    """Torque (14a) with the adaptation (14c)-(14d), or the baseline (24).

    Args:
        Y_d: (n, p) the dynamic regressor at (q, dq, dq_r, ddq_r) (Pinocchio).
        s: (n,) the sliding vector (13a) [rad/s].
        theta_d, mu: the estimates theta-hat_d, mu-hat.
        c: the constants (:data:`CONSTANTS`).

    Returns:
        u (n,) [N m], theta-hat_d' (p,), mu-hat' (n,) and ||Y_d||_F^2.
    """
    n, p = Y_d.shape
    u = _mv(Y_d, theta_d) - c[K_GAIN] * s
    dtheta_d = np.zeros(p)
    yd2 = 0.0
    for j in range(p):
        acc = 0.0
        for i in range(n):
            acc += Y_d[i, j] * s[i]
            yd2 += Y_d[i, j] * Y_d[i, j]
        dtheta_d[j] = -c[GAMMA_D] * acc  # (14c)
    if c[K_MU] > 0:  # (24): u = Y_d theta-hat_d - K s - K_mu sgn(s), no observer
        dmu = np.zeros(n)
        phi = c[PHI]
        for i in range(n):
            relay = min(max(s[i] / phi, -1.0), 1.0) if phi > 0 else np.sign(s[i])
            u[i] -= c[K_MU] * relay
    else:
        u -= mu  # (14a): u = -K s + Y_d theta-hat_d - mu-hat
        dmu = c[GAMMA_MU] * s  # (14d)
    return u, dtheta_d, dmu, yd2


@numba.njit(cache=True, error_model="numpy")
def estimates(grid, t0, step, i, t):
    """(3, 2) x-hat, v-hat, a-hat of robot i at t from the estimator grid (K + 1, 3, N, 2) that
    starts at t0 [s] with ``step`` [s]: cubic Hermite in x-hat and v-hat with slopes v-hat and a-hat
    (so x-hat' = v-hat, v-hat' = a-hat hold between steps to O(h^3)), linear in a-hat."""
    f = (t - t0) / step
    last = grid.shape[0] - 2
    k = min(max(int(f), 0), last)
    r = min(max(f - k, 0.0), 1.0)
    r2, r3 = r * r, r * r * r
    h00, h10, h01, h11 = 2 * r3 - 3 * r2 + 1, r3 - 2 * r2 + r, 3 * r2 - 2 * r3, r3 - r2
    out = np.empty((3, 2))
    for layer in range(2):
        for j in range(2):
            out[layer, j] = (
                h00 * grid[k, layer, i, j] + h01 * grid[k + 1, layer, i, j]
                + step * (h10 * grid[k, layer + 1, i, j] + h11 * grid[k + 1, layer + 1, i, j])
            )  # fmt: skip
    for j in range(2):
        out[2, j] = (1.0 - r) * grid[k, 2, i, j] + r * grid[k + 1, 2, i, j]
    return out


@numba.njit(cache=True, error_model="numpy")
def at(grid, t0, step, i, t, q, dq, x, dx, theta_k, S, phi0, c):
    """:func:`reference` with robot i's estimates at t (:func:`estimates`), in one call.

    Returns:
        dq_r, ddq_r, theta-hat_k', ||Y_k||_F^2 as :func:`reference`, and s = dq - dq_r (13a).
    """
    e = estimates(grid, t0, step, i, t)
    dq_r, ddq_r, dtheta_k, yk2 = reference(q, dq, x, dx, e[0], e[1], e[2], theta_k, S, phi0, c)
    return dq_r, ddq_r, dtheta_k, yk2, dq - dq_r


@numba.njit(cache=True, error_model="numpy")
def advance(Y_d, s, dtheta_k, yk2, theta_k, theta_d, mu, c, timing, gap):
    """One period of the digital controller: choose h, advance the estimates, then the torque.

    h = min(step_max, safety K / (Gamma_d ||Y_d||_F^2), safety 2 alpha / (Gamma_k ||Y_k||_F^2))
    (the forward-Euler limits of the s-theta-hat_d and x-tilde-theta-hat_k loops), or the fixed
    period, at least the floor, at most ``gap`` (the next sample). theta-hat_k, theta-hat_d and
    mu-hat advance in place by forward Euler over h ((14b)-(14d)), and the torque (14a) (or (24))
    uses the advanced theta-hat_d and mu-hat: update-then-apply.

    Args:
        timing: (fixed period or 0 for the rule, step_max, floor, safety).
        gap: time to the next sample [s].

    Returns:
        u (n,) [N m], h [s], the rule's own choice of h [s] (0 when fixed), and whether it was
        raised to the floor.
    """
    _, dtheta_d, dmu, yd2 = torque(Y_d, s, theta_d, mu, c)  # the rates at t
    floored = False
    chosen = 0.0
    if timing[0] > 0:
        h = timing[0]
    else:
        h = timing[1]
        if yd2 > 0:
            h = min(h, timing[3] * c[K_GAIN] / (c[GAMMA_D] * yd2))
        if yk2 > 0:
            h = min(h, timing[3] * 2.0 * c[ALPHA] / (c[GAMMA_K] * yk2))
        if h < timing[2]:
            h = timing[2]
            floored = True
        chosen = h
    if h >= gap - 1e-12:
        h = gap
    for k in range(theta_k.shape[0]):
        theta_k[k] += h * dtheta_k[k]  # (14b)
        if c[BOUNDED] > 0:
            theta_k[k] = min(max(theta_k[k], c[LOW]), c[HIGH])
    theta_d += h * dtheta_d  # (14c)
    mu += h * dmu  # (14d) (zero for the baseline)
    u = torque(Y_d, s, theta_d, mu, c)[0]  # (14a) or (24) from the advanced estimates
    return u, h, chosen, floored
