"""The compiled planar chain (``formation_mj.chain``) against Pinocchio, its reference, at random
states of every arm model: Y_d, the full Slotine-Li regressor, Y_k, J, J-dot, x = h(q), H, C, g and
the forward dynamics, to 1e-12 relative to each term's size.

Magnitudes: states up to 4 rad, rad/s, rad/s^2 give torques of order 10^2 N m, so 1e-12 of that
is about a thousand roundings of 1e-16; measured worst 3e-14 (Y_d), 2e-13 (ddq).
"""

import numpy as np
import pytest

from formation_mj import chain
from formation_mj.dynamics import arm_model

ARMS = ("arm2", "arm3")
STATES = 100
TOL = 1e-12


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-4.0, 4.0, (4, n)) for _ in range(STATES)]


def _close(compiled: np.ndarray, reference: np.ndarray) -> None:
    scale = max(1.0, float(np.abs(reference).max()))
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=TOL * scale)


@pytest.mark.parametrize("name", ARMS)
def test_compiled_regressors_equal_pinocchios(name):
    arm = arm_model(name)
    c = arm.chain
    for q, v, w, a in _states(arm.n, seed=1):
        _close(chain.base_regressor(c, q, v, w, a), arm.regressor(q, v, w, a))
        full = chain.regressor(c.S, c.links, c.frames, c.axis_inertia, c.gravity, q, v, w, a, True)
        _close(full, arm.full_regressor(q, v, w, a))
        _close(chain.kinematic_regressor(c.S, c.links, q, v), arm.kinematic_regressor(q, v))


@pytest.mark.parametrize("name", ARMS)
def test_compiled_kinematics_equal_pinocchios(name):
    arm = arm_model(name)
    c = arm.chain
    for q, v, *_ in _states(arm.n, seed=2):
        _close(chain.end_effector(c.S, c.links, c.base, q), arm.end_effector(q))
        _close(chain.jacobian(c.S, c.links, q), arm.jacobian(q))
        _close(chain.jacobian_dot(c.S, c.links, q, v), arm.jacobian_dot(q, v))


@pytest.mark.parametrize("name", ARMS)
def test_compiled_dynamics_equal_pinocchios(name):
    arm = arm_model(name)
    c = arm.chain
    for q, v, tau, _ in _states(arm.n, seed=3):
        _close(chain.mass_matrix(c, q), arm.mass_matrix(q))
        _close(chain.coriolis(c, q, v), arm.coriolis(q, v))  # Pinocchio's C is Christoffel's too
        _close(chain.gravity_torque(c, q), arm.gravity(q))
        _close(chain.forward_dynamics(c, q, v, tau), arm.forward_dynamics(q, v, tau))


def test_a_chain_that_is_not_the_arms_fails_the_comparison():
    """The comparison discriminates: a link 1 mm longer in the compiled constants is caught."""
    arm = arm_model("arm3")
    c = arm.chain
    wrong = c._replace(links=c.links + np.array([[0.001, 0.0], [0.0, 0.0], [0.0, 0.0]]))
    q, v, w, a = _states(arm.n, seed=4)[0]
    with pytest.raises(AssertionError):
        _close(chain.base_regressor(wrong, q, v, w, a), arm.regressor(q, v, w, a))
    with pytest.raises(AssertionError):
        _close(chain.end_effector(wrong.S, wrong.links, wrong.base, q), arm.end_effector(q))
