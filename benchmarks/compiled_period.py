"""What a closed loop reaches when a control period is one compiled call: the evidence behind
issue 10's finding that 0.8 x bare mj_step needs compiled per-period kernels, not a faster law.

One numba call per period reads the pucks' positions and rates from the MuJoCo views, computes a
law with the circle law's arithmetic (arctan2, the radius error, eq. (14)'s product, an exp), writes
the servos and records five columns; then getState, mj_step over the period, the state checks and
the warning test, as ``MujocoTeam.advance`` does. Against bare mj_step (one call, the same number
of steps), five times. (The built-in laws now have such kernels on the ideal plant; on MuJoCo they
are called once per period from the sampled loop, and this is what a compiled MuJoCo period reaches.)

    python benchmarks/compiled_period.py [SCENARIO]   (a puck scenario; default circle-et-uniform)
"""

import statistics
import sys
import time
from collections import deque

import mujoco
import numba
import numpy as np

from formation_mj import spec
from formation_mj.runner import setup

PERIODS = 20_000


@numba.njit(cache=True)
def period(k, slides, rates, servos, origin, held, u, rec_pos, rec_vel, rec_u, rec_sig, rec_ratio):
    """One control period of a circle-like law on N pucks, reading and writing MuJoCo's arrays."""
    two_pi = 2 * np.pi
    for i in range(slides.shape[0]):
        x, y = origin[i, 0] + slides[i, 0], origin[i, 1] + slides[i, 1]
        rec_pos[k, i, 0], rec_pos[k, i, 1] = x, y
        rec_vel[k, i, 0], rec_vel[k, i, 1] = rates[i, 0], rates[i, 1]
        theta, squared = np.arctan2(y, x), x * x + y * y
        ell = 1e4 - squared
        held[i] = 1 + (theta % two_pi) / two_pi
        kl, gain = 0.002 * ell, 0.4 * held[i]
        u[i, 0], u[i, 1] = gain * (kl * x - y), gain * (x + kl * y)
        servos[i, 0], servos[i, 1] = u[i, 0], u[i, 1]
        rec_u[k, i, 0], rec_u[k, i, 1] = u[i, 0], u[i, 1]
        rec_sig[k, i, 0], rec_sig[k, i, 1] = theta, np.sqrt(squared)
        rec_sig[k, i, 2] = np.exp(-abs(ell) * 1e-4)
        rec_ratio[k, i] = max(abs(u[i, 0]), abs(u[i, 1])) / 5000.0


def main() -> None:
    """Print each repeat's steps per second, bare and compiled-loop, and the median ratio."""
    s = spec.load(sys.argv[1] if len(sys.argv) > 1 else "circle-et-uniform")
    _, plant = setup(s, "mujoco", s.run.seed)
    m, d, n, sub = plant.model, plant.data, plant.n, plant.substeps
    views = (
        plant._slides,
        plant._rates,
        plant._servos,
        plant._origin,
        np.zeros(n),
        np.zeros((n, 2)),
    )
    recs = [np.zeros((PERIODS, n, k)) for k in (2, 2, 2, 3)] + [np.zeros((PERIODS, n))]
    period(0, *views, *recs)  # compile (or load the cache) before timing
    state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    says: deque[str] = deque()
    mujoco.set_mju_user_warning(says.append)

    def loop() -> None:
        for k in range(PERIODS):
            period(k, *views, *recs)
            mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
            mujoco.mj_step(m, d, nstep=sub)
            mujoco.mj_checkPos(m, d)
            mujoco.mj_checkVel(m, d)
            if says:
                raise RuntimeError(says[0])

    ratios = []
    for _ in range(5):
        bare = mujoco.MjData(m)
        mujoco.mj_copyData(bare, m, d)
        start = time.perf_counter()
        mujoco.mj_step(m, bare, nstep=PERIODS * sub)
        raw = PERIODS * sub / (time.perf_counter() - start)
        start = time.perf_counter()
        loop()
        closed = PERIODS * sub / (time.perf_counter() - start)
        ratios.append(closed / raw)
        print(
            f"bare {raw:.0f} steps/s, compiled loop {closed:.0f} steps/s, ratio {closed / raw:.2f}"
        )
    print(f"median ratio {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
