"""A planar serial arm's kinematics and dynamics as compiled arithmetic (numba), from the structure
Pinocchio gives once per arm.

Seed 004 evaluates the dynamic regressor Y_d at every period of a digital controller (millions per
run) and the arm's forward dynamics at every stage of the oracle's integrator; one Pinocchio call
from Python costs more than the arithmetic. A planar chain needs only a few constants, read once
from Pinocchio's model (:meth:`formation_mj.dynamics.ArmModel.chain`) and checked against it
there and in ``tests/test_chain.py`` at random states (1e-12):

- ``S`` (n, n): joint rates -> the frames' angular rates about the plane normal (constant for a
  planar chain), so frame k has turned by sigma_k = (S q)_k from q = 0;
- ``links`` (n, 2): the vector from joint k to joint k + 1 (the last: to the end effector) in the
  task plane at q = 0, ``base`` (2,): joint 1 from the chassis origin;
- ``frames`` (n, 2, 3): a vector of frame k's own coordinates -> the task plane at q = 0;
- ``axis_inertia`` (n, 6): the weights of (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz) in n^T I n, n the
  plane normal in frame k's coordinates (the inertia about the hinge);
- ``gravity`` (2,): gravity in task coordinates [m/s^2].

:func:`regressor` is the Newton-Euler recursion of the planar chain written linearly in each
link's 10 inertial parameters (Pinocchio's order, ``dynamics.LINK_PARAMETERS``), with the
velocity-quadratic terms polarised, omega_k^2 -> omega_k(v) omega_k(w): the Slotine-Li regressor
Y(q, v, w, a) theta = H(q) a + C(q, v) w + g(q), C the Christoffel form, which is exactly what
``ArmModel.full_regressor`` computes from three Pinocchio regressors. Joint k's origin
accelerates by a_{k+1} = a_k + alpha_k rot90(d_k) - omega_k^2 d_k (a_1 = -gravity, the usual
trick), body k needs the force m a_k + alpha_k rot90(h) - omega_k^2 h and the moment
I alpha_k + h x a_k about its joint (h = m c its first moment), and joint j carries
sum_k (dp_k/dq_j) . F_k + S_kj N_k (virtual work).

Units: angles [rad], rates [rad/s], lengths [m], torques [N m].
"""

from typing import NamedTuple

import numba
import numpy as np


class Chain(NamedTuple):
    """The constants of one planar arm (see the module doc); arrays, so numba takes them whole."""

    S: np.ndarray
    links: np.ndarray
    base: np.ndarray
    frames: np.ndarray
    axis_inertia: np.ndarray
    gravity: np.ndarray
    columns: np.ndarray  # (p,) the identifiable columns of the full regressor (Y_d's)
    theta_full: np.ndarray  # (10 n,) the true inertial parameters (the plant's, never the law's)


@numba.njit(cache=True, error_model="numpy")
def link_vectors(S, links, q):
    """(n, 2) d_k(q): joint k to joint k + 1 (the last to the end effector), turned by (S q)_k."""
    n = q.shape[0]
    d = np.empty((n, 2))
    for k in range(n):
        sigma = 0.0
        for j in range(n):
            sigma += S[k, j] * q[j]
        c, s = np.cos(sigma), np.sin(sigma)
        d[k, 0] = c * links[k, 0] - s * links[k, 1]
        d[k, 1] = s * links[k, 0] + c * links[k, 1]
    return d


@numba.njit(cache=True, error_model="numpy")
def end_effector(S, links, base, q):
    """x = h(q) of (1a) [m], from the chassis origin."""
    d = link_vectors(S, links, q)
    x = base.copy()
    for k in range(q.shape[0]):
        x[0] += d[k, 0]
        x[1] += d[k, 1]
    return x


@numba.njit(cache=True, error_model="numpy")
def jacobian(S, links, q):
    """J(q) (2, n) of (1a): dx = J dq; column j = sum_k rot90(d_k) S_kj."""
    n = q.shape[0]
    d = link_vectors(S, links, q)
    J = np.zeros((2, n))
    for k in range(n):
        for j in range(n):
            J[0, j] -= d[k, 1] * S[k, j]
            J[1, j] += d[k, 0] * S[k, j]
    return J


@numba.njit(cache=True, error_model="numpy")
def _link_rates(S, y):
    """(n,) S y: the frames' angular rates for joint rates y."""
    n = y.shape[0]
    out = np.zeros(n)
    for k in range(n):
        for j in range(n):
            out[k] += S[k, j] * y[j]
    return out


@numba.njit(cache=True, error_model="numpy")
def jacobian_dot(S, links, q, dq):
    """dJ/dt (2, n) along dq: d rot90(d_k)/dt = -d_k (S dq)_k."""
    n = q.shape[0]
    d = link_vectors(S, links, q)
    rates = _link_rates(S, dq)
    J = np.zeros((2, n))
    for k in range(n):
        w = rates[k]
        for j in range(n):
            J[0, j] -= d[k, 0] * w * S[k, j]
            J[1, j] -= d[k, 1] * w * S[k, j]
    return J


@numba.njit(cache=True, error_model="numpy")
def kinematic_regressor(S, links, q, y):
    """Y_k(q, y) (2, n) of Property 2: column k = rot90(u_k) (S y)_k, u_k = d_k / |d_k|."""
    n = q.shape[0]
    d = link_vectors(S, links, q)
    rates = _link_rates(S, y)
    Y = np.empty((2, n))
    for k in range(n):
        w = rates[k]
        length = np.sqrt(d[k, 0] ** 2 + d[k, 1] ** 2)
        Y[0, k] = -d[k, 1] / length * w
        Y[1, k] = d[k, 0] / length * w
    return Y


@numba.njit(cache=True, error_model="numpy")
def regressor(S, links, frames, axis_inertia, gravity, q, v, w, a, with_gravity):
    """The full Slotine-Li regressor (n, 10 n): Y theta_full = H a + C(q, v) w + g (see the module
    doc), g dropped when ``with_gravity`` is false."""
    n = q.shape[0]
    d = link_vectors(S, links, q)
    wv = np.zeros(n)  # omega_k(v) omega_k(w): the polarised omega_k^2
    alpha = np.zeros(n)
    sigma = np.zeros(n)
    for k in range(n):
        ov, ow = 0.0, 0.0
        for j in range(n):
            ov += S[k, j] * v[j]
            ow += S[k, j] * w[j]
            alpha[k] += S[k, j] * a[j]
            sigma[k] += S[k, j] * q[j]
        wv[k] = ov * ow
    acc = np.empty((n, 2))  # of each joint's origin, gravity as an upward base acceleration
    acc[0, 0] = -gravity[0] if with_gravity else 0.0
    acc[0, 1] = -gravity[1] if with_gravity else 0.0
    for k in range(n - 1):
        acc[k + 1, 0] = acc[k, 0] - alpha[k] * d[k, 1] - wv[k] * d[k, 0]
        acc[k + 1, 1] = acc[k, 1] + alpha[k] * d[k, 0] - wv[k] * d[k, 1]
    Y = np.zeros((n, 10 * n))
    for k in range(n):
        c, s = np.cos(sigma[k]), np.sin(sigma[k])
        for p in range(4):  # the mass (F = a_k, N = 0), then the first moments along x, y, z
            if p == 0:
                fx, fy, moment = acc[k, 0], acc[k, 1], 0.0
            else:
                b0 = c * frames[k, 0, p - 1] - s * frames[k, 1, p - 1]
                b1 = s * frames[k, 0, p - 1] + c * frames[k, 1, p - 1]
                fx = -alpha[k] * b1 - wv[k] * b0
                fy = alpha[k] * b0 - wv[k] * b1
                moment = b0 * acc[k, 1] - b1 * acc[k, 0]
            col = 10 * k + p
            for j in range(n):
                lever = 0.0  # dp_k/dq_j . F: joint k's origin moves with the links before it
                for i in range(k):
                    lever += S[i, j] * (-d[i, 1] * fx + d[i, 0] * fy)
                Y[j, col] = lever + S[k, j] * moment
        for p in range(6):  # the rotational inertia about the joint: N = (n^T I n) alpha_k
            col = 10 * k + 4 + p
            for j in range(n):
                Y[j, col] = S[k, j] * axis_inertia[k, p] * alpha[k]
    return Y


@numba.njit(cache=True, error_model="numpy")
def base_regressor(chain, q, v, w, a):
    """Y_d (n, p) of Property 4 on the identifiable parameters: Y_d theta_d = H a + C(q, v) w + g."""
    Y = regressor(chain.S, chain.links, chain.frames, chain.axis_inertia, chain.gravity,
                  q, v, w, a, True)  # fmt: skip
    p = chain.columns.shape[0]
    out = np.empty((q.shape[0], p))
    for j in range(p):
        out[:, j] = Y[:, chain.columns[j]]
    return out


@numba.njit(cache=True, error_model="numpy")
def _turns(S, q):
    """cos and sin of each frame's turn sigma_k = (S q)_k."""
    n = q.shape[0]
    cs = np.empty((n, 2))
    for k in range(n):
        sigma = 0.0
        for j in range(n):
            sigma += S[k, j] * q[j]
        cs[k, 0], cs[k, 1] = np.cos(sigma), np.sin(sigma)
    return cs


@numba.njit(cache=True, error_model="numpy")
def _newton_euler(chain, cs, d, v, w, a, with_gravity):
    """:func:`regressor`'s recursion times the true parameters (each link's mass, first moment
    and inertia about the hinge as numbers, no Y built), at the turns ``cs`` and link vectors
    ``d`` of one q: H a + C(q, v) w (+ g) [N m]."""
    S, frames, theta = chain.S, chain.frames, chain.theta_full
    n = v.shape[0]
    tau = np.zeros(n)
    ax, ay = (-chain.gravity[0], -chain.gravity[1]) if with_gravity else (0.0, 0.0)
    force = np.empty((n, 2))  # F_k of each body
    for k in range(n):
        ov, ow, alpha = 0.0, 0.0, 0.0
        for j in range(n):
            ov += S[k, j] * v[j]
            ow += S[k, j] * w[j]
            alpha += S[k, j] * a[j]
        wv = ov * ow
        c, s = cs[k, 0], cs[k, 1]
        m = theta[10 * k]
        h0, h1 = 0.0, 0.0  # the first moment in the task plane
        for p in range(3):
            f0, f1 = frames[k, 0, p], frames[k, 1, p]
            h0 += (c * f0 - s * f1) * theta[10 * k + 1 + p]
            h1 += (s * f0 + c * f1) * theta[10 * k + 1 + p]
        inertia = 0.0
        for p in range(6):
            inertia += chain.axis_inertia[k, p] * theta[10 * k + 4 + p]
        force[k, 0] = m * ax - alpha * h1 - wv * h0
        force[k, 1] = m * ay + alpha * h0 - wv * h1
        moment = inertia * alpha + h0 * ay - h1 * ax
        for j in range(n):
            tau[j] += S[k, j] * moment
        ax, ay = ax - alpha * d[k, 1] - wv * d[k, 0], ay + alpha * d[k, 0] - wv * d[k, 1]
    for k in range(n):  # dp_k/dq_j . F_k: joint k's origin moves with the links before it
        for i in range(k):
            lever = -d[i, 1] * force[k, 0] + d[i, 0] * force[k, 1]
            for j in range(n):
                tau[j] += S[i, j] * lever
    return tau


@numba.njit(cache=True, error_model="numpy")
def _torque(chain, q, v, w, a, with_gravity):
    """Y(q, v, w, a) theta_full [N m] with the true parameters."""
    return _newton_euler(chain, _turns(chain.S, q), link_vectors(chain.S, chain.links, q),
                         v, w, a, with_gravity)  # fmt: skip


@numba.njit(cache=True, error_model="numpy")
def _mass_matrix(chain, cs, d):
    """H (n, n) at the turns and link vectors of one q: column j is H e_j."""
    n = d.shape[0]
    zero = np.zeros(n)
    H = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        H[:, j] = _newton_euler(chain, cs, d, zero, zero, e, False)
    return H


@numba.njit(cache=True, error_model="numpy")
def mass_matrix(chain, q):
    """H(q) (n, n) of (1b)."""
    return _mass_matrix(chain, _turns(chain.S, q), link_vectors(chain.S, chain.links, q))


@numba.njit(cache=True, error_model="numpy")
def coriolis(chain, q, v):
    """C(q, v) (n, n) of (1b), the Christoffel form: column j is C(q, v) e_j."""
    n = q.shape[0]
    zero = np.zeros(n)
    C = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        C[:, j] = _torque(chain, q, v, e, zero, False)
    return C


@numba.njit(cache=True, error_model="numpy")
def gravity_torque(chain, q):
    """g(q) (n,) of (1b)."""
    zero = np.zeros(q.shape[0])
    return _torque(chain, q, zero, zero, zero, True)


@numba.njit(cache=True, error_model="numpy")
def _solve(A, b):
    """A x = b for a small symmetric positive-definite A (Cholesky, no LAPACK call)."""
    n = b.shape[0]
    L = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            acc = A[i, j]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = np.sqrt(acc) if i == j else acc / L[j, j]
    y = np.empty(n)
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return x


@numba.njit(cache=True, error_model="numpy")
def forward_dynamics(chain, q, dq, tau):
    """ddq of (1b): H(q) ddq = tau - C(q, dq) dq - g(q) [rad/s^2]."""
    cs, d = _turns(chain.S, q), link_vectors(chain.S, chain.links, q)
    bias = _newton_euler(chain, cs, d, dq, dq, np.zeros(q.shape[0]), True)  # C(q, dq) dq + g(q)
    return _solve(_mass_matrix(chain, cs, d), tau - bias)


@numba.njit(cache=True, error_model="numpy")
def rk4_step(chain, q, dq, tau, h):
    """One classical RK4 step of (q, dq)' = (dq, H^-1 (tau - C dq - g)) over h [s]."""
    a1 = forward_dynamics(chain, q, dq, tau)
    v2 = dq + 0.5 * h * a1
    a2 = forward_dynamics(chain, q + 0.5 * h * dq, v2, tau)
    v3 = dq + 0.5 * h * a2
    a3 = forward_dynamics(chain, q + 0.5 * h * v2, v3, tau)
    v4 = dq + h * a3
    a4 = forward_dynamics(chain, q + h * v3, v4, tau)
    return (q + (h / 6.0) * (dq + 2.0 * v2 + 2.0 * v3 + v4),
            dq + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4))  # fmt: skip
