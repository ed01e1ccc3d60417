"""Seed 004's arm law (12)-(14), (20)-(21) and (24) as compiled arithmetic (numba).

The law is evaluated hundreds of thousands of times per arm and run, at every integrator stage
(the continuous oracle) or every self-chosen period (the digital controller); in NumPy each
evaluation of these few 2 x 3 products cost about 0.25 ms of interpreter overhead. The arithmetic
is the same as the equations it is numbered with; the terms that depend on the arm's inertia
(Y_d) come from ``formation_mj.chain`` between the two kernels:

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
def reference(q, dq, x, dx, xh, vh, ah, theta_k, S, phi0, c):
    """Reference velocity (12), its exact derivative (13b) and the kinematic rate (14b).

    The 2 x 2 products are written out as scalars: the call runs at every period of a digital
    controller, where each small array numba allocates costs as much as the arithmetic.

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
    R = np.empty((2, n))  # rot90(u_k): d(tip of link k)/d(its angle), per unit length
    Sd = np.zeros(n)  # link rates S dq
    for k in range(n):
        phi = phi0[k]
        for j in range(n):
            phi += S[k, j] * q[j]
            Sd[k] += S[k, j] * dq[j]
        R[0, k], R[1, k] = -np.sin(phi), np.cos(phi)
    J = np.zeros((2, n))  # (3): J-hat y = Y_k(q, y) theta-hat_k = rot90(U) diag(theta-hat_k) S y
    for k in range(n):
        for j in range(n):
            J[0, j] += R[0, k] * theta_k[k] * S[k, j]
            J[1, j] += R[1, k] * theta_k[k] * S[k, j]
    ex, ey = x[0] - xh[0], x[1] - xh[1]  # x-tilde
    dex, dey = dx[0] - vh[0], dx[1] - vh[1]  # x-tilde dot
    w0, w1 = vh[0] - alpha * ex, vh[1] - alpha * ey  # x-hat dot - alpha x-tilde
    dw0, dw1 = ah[0] - alpha * dex, ah[1] - alpha * dey  # x-hat ddot - alpha x-tilde dot
    redundant = n > 2
    Jp = np.empty((n, 2))  # J-hat^+
    if redundant:  # J-hat^+ = J-hat^T (J-hat J-hat^T)^-1
        a00, a01, a11 = 0.0, 0.0, 0.0
        for j in range(n):
            a00 += J[0, j] * J[0, j]
            a01 += J[0, j] * J[1, j]
            a11 += J[1, j] * J[1, j]
        det = a00 * a11 - a01 * a01
        m00, m01, m11 = a11 / det, -a01 / det, a00 / det  # M^-1 = (J-hat J-hat^T)^-1
        for j in range(n):
            Jp[j, 0] = J[0, j] * m00 + J[1, j] * m01
            Jp[j, 1] = J[0, j] * m01 + J[1, j] * m11
    else:  # nonredundant: J-hat^+ = J-hat^-1
        m00 = m01 = m11 = 0.0
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        Jp[0, 0], Jp[0, 1] = J[1, 1] / det, -J[0, 1] / det
        Jp[1, 0], Jp[1, 1] = -J[1, 0] / det, J[0, 0] / det
    dq_r = np.empty(n)
    for j in range(n):
        dq_r[j] = Jp[j, 0] * w0 + Jp[j, 1] * w1  # (12)
    lam = np.zeros(n)
    dlam = np.zeros(n)
    if redundant:  # lambda_i = [0; 0.9 (pi/3 - q_i2); 0], §4: + (I - J-hat^+ J-hat) lambda
        lam[1] = c[KAPPA] * (c[Q_TARGET] - q[1])
        dlam[1] = -c[KAPPA] * dq[1]
        jl0, jl1 = J[0, 1] * lam[1], J[1, 1] * lam[1]
        for j in range(n):
            dq_r[j] += lam[j] - (Jp[j, 0] * jl0 + Jp[j, 1] * jl1)
    measured = c[MEASURED] > 0  # Y_k(q, dq) (Corollary 1) or Y_k(q, dq_r) (14b)
    e0, e1 = dex / alpha + 2.0 * ex, dey / alpha + 2.0 * ey
    dtheta_k = np.empty(n)
    yk2 = 0.0
    for k in range(n):  # Y_k = rot90(U) diag(S rates)
        sr = 0.0
        for j in range(n):
            sr += S[k, j] * (dq[j] if measured else dq_r[j])
        y0, y1 = R[0, k] * sr, R[1, k] * sr
        yk2 += y0 * y0 + y1 * y1
        dtheta_k[k] = c[GAMMA_K] * (y0 * e0 + y1 * e1)  # (14b)
    if c[BOUNDED] > 0:  # projection: an outward rate fades to zero across a layer inside each face
        for k in range(n):
            if dtheta_k[k] < 0:
                dtheta_k[k] *= min(max((theta_k[k] - c[LOW]) / PROJECTION_LAYER, 0.0), 1.0)
            else:
                dtheta_k[k] *= min(max((c[HIGH] - theta_k[k]) / PROJECTION_LAYER, 0.0), 1.0)
    # dJ-hat/dt: the link directions turn, d rot90(u_k)/dt = -u_k (S dq)_k, and (optionally)
    # the length estimates move.
    dJ = np.zeros((2, n))
    for k in range(n):
        turn = -theta_k[k] * Sd[k]
        grow = dtheta_k[k] if c[JDOT] > 0 else 0.0
        g0 = R[1, k] * turn + R[0, k] * grow  # u_k = (R[1, k], -R[0, k])
        g1 = -R[0, k] * turn + R[1, k] * grow
        for j in range(n):
            dJ[0, j] += g0 * S[k, j]
            dJ[1, j] += g1 * S[k, j]
    dJp = np.empty((n, 2))
    if redundant:  # (13b)'s formula: d(J^+)/dt = dJ^T M^-1 - J^+ (dJ J^T + J dJ^T) M^-1
        p00, p01, p11 = 0.0, 0.0, 0.0
        for j in range(n):
            p00 += 2.0 * dJ[0, j] * J[0, j]
            p01 += dJ[0, j] * J[1, j] + J[0, j] * dJ[1, j]
            p11 += 2.0 * dJ[1, j] * J[1, j]
        q00, q01 = p00 * m00 + p01 * m01, p00 * m01 + p01 * m11  # P M^-1
        q10, q11 = p01 * m00 + p11 * m01, p01 * m01 + p11 * m11
        for j in range(n):
            dJp[j, 0] = dJ[0, j] * m00 + dJ[1, j] * m01 - (Jp[j, 0] * q00 + Jp[j, 1] * q10)
            dJp[j, 1] = dJ[0, j] * m01 + dJ[1, j] * m11 - (Jp[j, 0] * q01 + Jp[j, 1] * q11)
    else:  # -J^+ dJ J^+
        for j in range(2):
            for col in range(2):
                acc = 0.0
                for k in range(2):
                    acc += Jp[j, k] * (dJ[k, 0] * Jp[0, col] + dJ[k, 1] * Jp[1, col])
                dJp[j, col] = -acc
    ddq_r = np.empty(n)
    for j in range(n):
        ddq_r[j] = dJp[j, 0] * w0 + dJp[j, 1] * w1 + Jp[j, 0] * dw0 + Jp[j, 1] * dw1  # (13b)
    if redundant:  # + d/dt((I - J-hat^+ J-hat) lambda)
        jl0, jl1 = J[0, 1] * lam[1], J[1, 1] * lam[1]
        r0 = dJ[0, 1] * lam[1] + J[0, 1] * dlam[1]
        r1 = dJ[1, 1] * lam[1] + J[1, 1] * dlam[1]
        for j in range(n):
            ddq_r[j] += (
                dlam[j] - (dJp[j, 0] * jl0 + dJp[j, 1] * jl1) - (Jp[j, 0] * r0 + Jp[j, 1] * r1)
            )
    return dq_r, ddq_r, dtheta_k, yk2


@numba.njit(cache=True, error_model="numpy")
def torque(Y_d, s, theta_d, mu, c):
    """Torque (14a) with the adaptation (14c)-(14d), or the baseline (24).

    Args:
        Y_d: (n, p) the dynamic regressor at (q, dq, dq_r, ddq_r) (``chain.base_regressor``).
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
        u (n,) [N m], h [s], the rule's choice of h [s] (0 when fixed), whether it was raised to
        the floor, and what the rule asked for before the floor [s] (0 when fixed).
    """
    _, dtheta_d, dmu, yd2 = torque(Y_d, s, theta_d, mu, c)  # the rates at t
    floored = False
    chosen = asked = 0.0
    if timing[0] > 0:
        h = timing[0]
    else:
        h = timing[1]
        if yd2 > 0:
            h = min(h, timing[3] * c[K_GAIN] / (c[GAMMA_D] * yd2))
        if yk2 > 0:
            h = min(h, timing[3] * 2.0 * c[ALPHA] / (c[GAMMA_K] * yk2))
        asked = h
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
    return u, h, chosen, floored, asked


# ---------------------------------------------------------------------- the estimators (9)-(10), (18)-(19)


@numba.njit(cache=True, error_model="numpy")
def _weighted(w, rows0, rows1, cols0, z, out, sign):
    """out[i] += sign * sum_j w[rows0 + i, cols0 + j] z[j] for i < rows1 - rows0 (a block of
    W times (len(z), 2) values), summed over j in order."""
    for i in range(rows1 - rows0):
        s0 = s1 = 0.0
        for j in range(z.shape[0]):
            s0 += w[rows0 + i, cols0 + j] * z[j, 0]
            s1 += w[rows0 + i, cols0 + j] * z[j, 1]
        out[i, 0] += sign * s0
        out[i, 1] += sign * s1


@numba.njit(cache=True, error_model="numpy")
def residuals(z, offsets, ref, masters, w, degree, b, m, out):
    """sigma_i (masters, (9)) or epsilon_i (slaves, (18)) of one layer into out (N, 2).

    sigma_i = sum_j w_ij (x-hat_i - x-hat_j - delta_i + delta_j) + b_i (x-hat_i - delta_i - x_0);
    epsilon_i = sum_{j master} w_ij (x-hat*_i - eta_i - x-hat_j)
        + sum_{j slave} w_ij (x-hat*_i - x-hat*_j - eta_i + eta_j);
    ``masters`` (m, 2): what slaves compare with for a master neighbour (its estimate, or its
    measurement under Remark 8).
    """
    n = z.shape[0]
    e = z - offsets  # x-hat_i - delta_i (masters), x-hat*_i - eta_i (slaves)
    for i in range(n):
        out[i, 0] = degree[i] * e[i, 0]
        out[i, 1] = degree[i] * e[i, 1]
    _weighted(w, 0, m, 0, e[:m], out[:m], -1.0)
    for i in range(m):
        out[i, 0] -= b[i] * ref[0]
        out[i, 1] -= b[i] * ref[1]
    _weighted(w, m, n, 0, masters, out[m:], -1.0)
    _weighted(w, m, n, m, e[m:], out[m:], -1.0)


@numba.njit(cache=True, error_model="numpy")
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@numba.njit(cache=True, error_model="numpy")
def _sweep(new, offsets, lo, hi, first, last, near, ref, w, degree, b, m, sweeps, counts):
    """Projected Jacobi on rows first .. last - 1 of ``new`` (in place): z_i <- clip(the value
    that zeroes residual i, neighbours at their last value, into [lo_i, hi_i]); masters (first =
    0) from the leader, slaves from ``near`` (the masters) and each other. A block not converged
    after ``sweeps`` adds one to counts[1]."""
    rows = last - first
    nxt = np.empty((rows, 2))
    for _ in range(sweeps):
        e = new - offsets
        target = np.zeros((rows, 2))
        if first == 0:  # masters: (sum_j w_ij e_j + b_i x_0) / d_i
            _weighted(w, 0, m, 0, e[:m], target, 1.0)
            for i in range(rows):
                target[i, 0] = (target[i, 0] + b[i] * ref[0]) / degree[i]
                target[i, 1] = (target[i, 1] + b[i] * ref[1]) / degree[i]
        else:  # slaves: (sum_{j master} w_ij x_j + sum_{j slave} w_ij e_j) / d_i
            _weighted(w, m, last, 0, near, target, 1.0)
            _weighted(w, m, last, m, e[m:], target, 1.0)
            for i in range(rows):
                target[i, 0] /= degree[first + i]
                target[i, 1] /= degree[first + i]
        change = biggest = 0.0
        for i in range(rows):
            for c in range(2):
                value = _clip(target[i, c] + offsets[first + i, c], lo[first + i, c],
                              hi[first + i, c])  # fmt: skip
                nxt[i, c] = value
                change = max(change, abs(value - new[first + i, c]))
                biggest = max(biggest, abs(value))
        new[first:last] = nxt
        if change <= 1e-13 * (1.0 + biggest):
            return
    counts[1] += 1


@numba.njit(cache=True, error_model="numpy")
def _implicit(z, offsets, ref, reach, measured, has_measured, w, degree, b, pin_gain, gamma_w,
              m, counts):  # fmt: skip
    """Backward Euler z+ = z - reach Sgn(sigma(z+)) of one layer (see ``SlidingModeEstimators``):
    the consensus itself where every robot reaches it within its move, else the moves clipped
    and the masters, then the slaves, solved by projected Jacobi (clipped steps: counts[0])."""
    n = z.shape[0]
    exact = np.empty((n, 2))
    # sigma = 0: x-hat_i = delta_i + x_0 (masters, as (L1 + B) 1 = B 1), and
    # x-hat*_i = eta_i + sum_j gamma_j x-hat_j (slaves, gamma = -L3^-1 L2 of Lemma 1)
    for i in range(m):
        exact[i, 0] = offsets[i, 0] + pin_gain[i] * ref[0]
        exact[i, 1] = offsets[i, 1] + pin_gain[i] * ref[1]
    near = measured if has_measured else exact[:m]
    for i in range(n - m):
        s0 = s1 = 0.0
        for j in range(m):
            s0 += gamma_w[i, j] * near[j, 0]
            s1 += gamma_w[i, j] * near[j, 1]
        exact[m + i, 0] = offsets[m + i, 0] + s0
        exact[m + i, 1] = offsets[m + i, 1] + s1
    on_surface = True
    for i in range(n):
        for c in range(2):
            if not abs(exact[i, c] - z[i, c]) <= reach[i] * (1 + 1e-12):
                on_surface = False
    if on_surface:
        return exact
    counts[0] += 1
    lo, hi, new = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for i in range(n):
        for c in range(2):
            lo[i, c], hi[i, c] = z[i, c] - reach[i], z[i, c] + reach[i]
            new[i, c] = _clip(exact[i, c], lo[i, c], hi[i, c])
    sweeps = 2000
    # masters: sigma_i = 0 given the other masters (held at the last sweep)
    _sweep(new, offsets, lo, hi, 0, m, new[:m], ref, w, degree, b, m, sweeps, counts)
    # slaves: epsilon_i = 0 given the masters just solved, from their consensus on them
    near = measured if has_measured else new[:m].copy()
    for i in range(n - m):
        s0 = s1 = 0.0
        for j in range(m):
            s0 += gamma_w[i, j] * near[j, 0]
            s1 += gamma_w[i, j] * near[j, 1]
        new[m + i, 0] = _clip(offsets[m + i, 0] + s0, lo[m + i, 0], hi[m + i, 0])
        new[m + i, 1] = _clip(offsets[m + i, 1] + s1, lo[m + i, 1], hi[m + i, 1])
    _sweep(new, offsets, lo, hi, m, n, near, ref, w, degree, b, m, sweeps, counts)
    return new


@numba.njit(cache=True, error_model="numpy")
def estimator_steps(t, h, steps, layers, beta, residual, w, degree, b, pin_gain, gamma_w,
                    offsets, gamma, adapt, implicit, now, end, measured, has_measured, grid,
                    betas, surface, counts):  # fmt: skip
    """``steps`` estimator steps of every robot from t (each from t_k = t + k h to t_k + h),
    keeping every value: (9)-(10) for the masters, (18)-(19) for the slaves.

    Args:
        layers: (3, N, 2) x-hat, v-hat, a-hat, advanced in place; beta (N, 3) the gains;
            residual (N, 3, 2) the last step's sigma / epsilon.
        w, degree, b, pin_gain, gamma_w: the graph in force (weights w_ij, d_i with b_i on the
            masters, b_i, (L1 + B)^-1 B 1 and gamma = -L3^-1 L2).
        offsets: (N, 2) delta_i / eta_i of the position layer; gamma (3,) Gamma of (10)/(19)
            where ``adapt`` (else the constant gains of (25)); implicit: backward (else forward)
            Euler.
        now, end: (steps, 3, 2) x_0 and its derivatives at t_k and at t_k + h.
        measured: (steps + 1, m, 2) the masters' measured end effectors (Remark 8, where
            ``has_measured``), for the slaves' position layer.
        grid, betas, surface: (steps + 1, ...) out: the estimates and gains at every t_k (the last
            row the state after the last step) and whether each robot is on its surface there.
        counts: (2,) int: clipped implicit steps, unconverged Jacobi blocks (added to).
    """
    n = layers.shape[1]
    m = b.shape[0]
    zero = np.zeros((n, 2))
    sigma = np.empty((n, 2))
    reach = np.empty(n)
    for k in range(steps):
        grid[k] = layers
        betas[k] = beta
        for layer in range(3):
            z = layers[layer]
            offs = offsets if layer == 0 else zero
            use = has_measured and layer == 0
            masters = measured[k] if use else z[:m]
            residuals(z, offs, now[k, layer], masters, w, degree, b, m, sigma)
            residual[:, layer] = sigma
            for i in range(n):
                reach[i] = h * beta[i, layer]
            if implicit:
                z[:] = _implicit(z, offs, end[k, layer], reach, measured[k + 1], use, w, degree,
                                 b, pin_gain, gamma_w, m, counts)  # fmt: skip
            else:  # (9), (18), forward Euler
                for i in range(n):
                    z[i, 0] -= reach[i] * np.sign(sigma[i, 0])
                    z[i, 1] -= reach[i] * np.sign(sigma[i, 1])
            if adapt:  # (10), (19): beta' = sigma^T Gamma sigma
                for i in range(n):
                    beta[i, layer] += (
                        h * gamma[layer] * (sigma[i, 0] * sigma[i, 0] + sigma[i, 1] * sigma[i, 1])
                    )
        # the residuals of this step are those of the state at t_k
        biggest = 0.0
        for i in range(n):
            biggest = max(biggest, abs(grid[k, 0, i, 0]), abs(grid[k, 0, i, 1]))
        for i in range(n):
            worst = 0.0
            for layer in range(3):
                worst = max(worst, abs(residual[i, layer, 0]), abs(residual[i, layer, 1]))
            surface[k, i] = worst <= 1e-9 * (1.0 + biggest)
    grid[steps] = layers
    betas[steps] = beta
    if steps > 0:
        surface[steps] = surface[steps - 1]
