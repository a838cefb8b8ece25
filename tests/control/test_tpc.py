"""The unified task-priority algorithm: exact lexicographic solution, continuity, inactive objectives."""

import numpy as np
import pytest
from scipy.linalg import null_space

from maris_vision.control.configuration import Configuration
from maris_vision.control.state import ControlState
from maris_vision.control.system import Y_DIM
from maris_vision.control.tasks import EEApproach, JointLimits, VehicleMotionMinimality
from maris_vision.control.tpc import Level, TPCSettings, TPCSolver, scale_to_limits
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.render.scene import DEFAULT_ARM_POSTURE


def lexicographic(levels):
    """Nested least squares by successive null-space projection (independent of the solver)."""
    y = np.zeros(Y_DIM)
    Z = np.eye(Y_DIM)  # orthonormal basis of the freedom left
    for J, r in levels:
        if Z.shape[1] == 0:
            break
        M = J @ Z
        z = np.linalg.lstsq(M, r - J @ y, rcond=1e-10)[0]
        y = y + Z @ z
        Z = Z @ null_space(M, rcond=1e-10)
    return y


@pytest.mark.parametrize("seed", range(30))
def test_equality_stack_is_lexicographic_least_squares(seed):
    rng = np.random.default_rng(seed)
    dims = rng.integers(1, 7, size=rng.integers(1, 6))
    levels = [(rng.normal(size=(m, Y_DIM)), rng.normal(size=m)) for m in dims]
    if seed % 3 == 0:  # a rank-deficient level: rows repeated
        J, r = levels[0]
        levels[0] = (np.vstack([J, J[:1]]), np.concatenate([r, r[:1] + 0.5]))
    expected = lexicographic(levels)
    got = TPCSolver(TPCSettings.exact()).solve([Level(J, r, np.ones(len(r))) for J, r in levels])
    assert np.allclose(got, expected, atol=1e-6, rtol=0), np.abs(got - expected).max()


def test_regularisation_is_exact_for_full_well_conditioned_stacks():
    # The default regularisation touches only small eigenvalues: a well-conditioned, fully active stack is solved exactly.
    rng = np.random.default_rng(7)
    levels = [(rng.normal(size=(3, Y_DIM)), rng.normal(size=3)), (rng.normal(size=(4, Y_DIM)), rng.normal(size=4))]
    got = TPCSolver().solve([Level(J, r, np.ones(len(r))) for J, r in levels])
    assert np.allclose(got, lexicographic(levels), atol=1e-8)


def _sweep(solver, make_levels, n=2001):
    ys = np.array([solver.solve(make_levels(a)) for a in np.linspace(0.0, 1.0, n)])
    return ys, np.abs(np.diff(ys, axis=0)).max()


SETTINGS = [TPCSettings(), TPCSettings(paper_projector=True)]


@pytest.mark.parametrize("settings", SETTINGS, ids=["issue", "paper_projector"])
@pytest.mark.parametrize("seed", range(5))
def test_activation_transition_is_continuous(seed, settings):
    rng = np.random.default_rng(seed)
    J1, J2, J3 = rng.normal(size=(2, Y_DIM)), rng.normal(size=(6, Y_DIM)), rng.normal(size=(6, Y_DIM))
    r1, r2, r3 = rng.normal(size=2), rng.normal(size=6), rng.normal(size=6)

    def levels(a):
        # The top level (an inequality in transition) and, below it, full equalities that it competes with.
        return [Level(J1, r1, np.array([a, 1.0])), Level(J2, r2, np.ones(6)), Level(J3, r3, np.ones(6))]

    ys, step = _sweep(TPCSolver(settings), levels)
    scale = np.abs(ys).max()
    assert step < 0.02 * scale, step  # 2000 steps of activation: no jump
    # Ends of the sweep are the exact solutions with the row off and fully on.
    exact = TPCSolver(TPCSettings.exact())
    assert np.allclose(ys[-1], exact.solve(levels(1.0)), atol=1e-6)


def test_unregularised_inverse_jumps_where_regularised_does_not():
    # Sanity of the test above: a plain pseudo-inverse jumps as soon as the activation leaves zero.
    rng = np.random.default_rng(3)
    J1, J2 = rng.normal(size=(1, Y_DIM)), rng.normal(size=(Y_DIM, Y_DIM))
    r1, r2 = np.array([1.0]), rng.normal(size=Y_DIM)

    def levels(a):
        return [Level(J1, r1, np.array([a])), Level(J2, r2, np.ones(Y_DIM))]

    _, jump = _sweep(TPCSolver(TPCSettings.exact()), levels)
    _, step = _sweep(TPCSolver(), levels)
    assert jump > 20 * step


@pytest.mark.parametrize("settings", SETTINGS, ids=["issue", "paper_projector"])
def test_lower_level_in_transition_is_continuous(settings):
    # An activation rising in the middle of the stack (the Q-regularised case).
    rng = np.random.default_rng(11)
    Js = [rng.normal(size=(m, Y_DIM)) for m in (3, 4, 6, 6)]
    rs = [rng.normal(size=m) for m in (3, 4, 6, 6)]

    def levels(a):
        acts = [np.ones(3), np.r_[a, a**2, 1.0, 1.0], np.ones(6), np.ones(6)]
        return [Level(J, r, ac) for J, r, ac in zip(Js, rs, acts)]

    ys, step = _sweep(TPCSolver(settings), levels)
    assert step < 0.02 * np.abs(ys).max()


def test_paper_projector_is_exact_too():
    rng = np.random.default_rng(21)
    levels = [(rng.normal(size=(m, Y_DIM)), rng.normal(size=m)) for m in (4, 5, 6)]
    settings = TPCSettings(eta=0.0, reg_threshold=0.0, reg_max=0.0, paper_projector=True)
    got = TPCSolver(settings).solve([Level(J, r, np.ones(len(r))) for J, r in levels])
    assert np.allclose(got, lexicographic(levels), atol=1e-6)


def test_joint_crossing_its_limit_band_moves_ydot_continuously(robot):
    # The real objective: j2 swept through the joint-limit band, ee approach and vehicle minimality below.
    jl, ee, vmm = JointLimits(robot), EEApproach(), VehicleMotionMinimality()
    solver, ys, acts = TPCSolver(), [], []
    for j2 in np.linspace(1.4, 1.98, 600):
        state = _approach_state(robot, DEFAULT_ARM_POSTURE | {"j2": j2})
        terms = [o.compute(state) for o in (jl, ee, vmm)]
        acts.append(terms[0].activation[1])
        ys.append(solver.solve([Level(t.J, t.xdot_ref, t.activation) for t in terms]))
    assert acts[0] == 0.0 and acts[-1] > 0.9  # the sweep crosses the whole band
    steps = np.abs(np.diff(np.array(ys), axis=0)).max(axis=1)
    assert steps.max() < 0.02 * np.abs(ys).max()


def _approach_state(robot, joint_angles):
    T_vehicle = make_T(np.eye(3), [0.0, 0.0, 1.2])
    # Goal orientation 0.4 rad from the hand's in the default posture: far from the half turn, where
    # the rotation-vector error (any such error) flips.
    R_hand = Configuration(robot, robot.q_from_state(T_vehicle, DEFAULT_ARM_POSTURE)).T_world("grasp")[:3, :3]
    goal = make_T(R_hand @ rotation_about_axis([1.0, 0.0, 0.0], 0.4), [1.8, 0.2, 0.1])
    q = robot.q_from_state(T_vehicle, joint_angles)
    return ControlState(Configuration(robot, q), T_world_obj=goal, T_world_grasp_goal=goal)


def test_inactive_inequality_does_not_disturb_lower_levels(robot):
    state = _approach_state(robot, DEFAULT_ARM_POSTURE)
    jl, ee, vmm = JointLimits(robot), EEApproach(), VehicleMotionMinimality()
    t_jl = jl.compute(state)
    assert np.all(t_jl.activation == 0.0)  # the default posture is well inside every joint's range

    def level(t):
        return Level(t.J, t.xdot_ref, t.activation)

    solver = TPCSolver()
    with_jl = solver.solve([level(t_jl), level(ee.compute(state)), level(vmm.compute(state))])
    without = solver.solve([level(ee.compute(state)), level(vmm.compute(state))])
    assert np.array_equal(with_jl, without)
    assert np.linalg.norm(without) > 0.01


def test_inequality_in_its_band_acts(robot):
    # The same stack with joint 2 just inside its limit's band: the solution changes and moves j2 inward.
    state = _approach_state(robot, DEFAULT_ARM_POSTURE | {"j2": 1.90})
    jl = JointLimits(robot)
    t = jl.compute(state)
    assert 0.0 < t.activation[1] <= 1.0 and t.xdot_ref[1] < 0.0
    ydot = TPCSolver().solve([Level(t.J, t.xdot_ref, t.activation)] + [Level(o.J, o.xdot_ref, o.activation) for o in (EEApproach().compute(state),)])
    assert ydot[1] < 0.0


def test_scale_to_limits_keeps_direction():
    y = np.array([2.0, -0.5] + [0.0] * 11)
    lim = np.ones(Y_DIM)
    s = scale_to_limits(y, lim)
    assert np.isclose(np.abs(s).max(), 1.0) and np.allclose(s / np.linalg.norm(s), y / np.linalg.norm(y))
    assert np.array_equal(scale_to_limits(0.5 * lim, lim), 0.5 * lim)
