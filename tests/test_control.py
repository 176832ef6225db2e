"""The control layer on the project's LWR 4+ model: superposition is the sum of the tasks'
J^T h, the projection identities hold for every weighting, singular postures give finite and
bounded torques, and bad input is refused with a clear message."""

import numpy as np
import pytest

import agonist as ag
from agonist.arm import models

EE_TRANSLATION = ag.Sigmoid(5000, 0.005, 0.006, 150)
EE_ROTATION = ag.Sigmoid(100, 0.057, 0.63, 100)
ELBOW = ag.Sigmoid(5000, 0.01, 0.011, 50)
K_Q = np.array([10, 10, 10, 10, 5, 5, 1.0])
B_Q = np.array([2.5, 3.6, 2.1, 2.1, 0.3, 0.2, 0.1])


@pytest.fixture
def robot():
    return ag.Robot.from_mjcf(models.path("kuka_lwr4"))


def make_tasks(robot, q_target, rule="antagonist"):
    robot.update(q_target)
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(EE_TRANSLATION, EE_ROTATION, rule=rule))
    elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ELBOW, rule=rule))
    ee.set_target(robot.frame_placement("flange"))
    elbow.set_target(robot.frame_position("link4"))
    joints = ag.JointTask(robot, ag.LinearImpedance(K_Q, B_Q), target=q_target)
    return ee, elbow, joints


def random_state(robot, rng):
    q = rng.uniform(0.8 * robot.lower_limits, 0.8 * robot.upper_limits)
    return q, rng.normal(scale=0.3, size=robot.nv)


def test_superposition_is_the_sum_of_each_tasks_torque(robot):
    rng = np.random.default_rng(1)
    for _ in range(10):
        q_target, (q, dq) = random_state(robot, rng)[0], random_state(robot, rng)
        q = q_target + rng.normal(scale=0.02, size=7)
        together = ag.Superposition(make_tasks(robot, q_target)).torque(q, dq)
        separate = sum(ag.Superposition([task]).torque(q, dq) for task in make_tasks(robot, q_target))
        np.testing.assert_allclose(together, separate, atol=1e-10)
        ee, elbow, joints = make_tasks(robot, q_target)
        robot.update(q, dq)
        by_hand = sum(task.jacobian().T @ task.law.update(task.error(), -task.jacobian() @ dq, task.jacobian() @ dq)
                      for task in (ee, elbow))
        by_hand = by_hand + K_Q * (q_target - q) - B_Q * dq
        np.testing.assert_allclose(together, by_hand, atol=1e-10)


@pytest.mark.parametrize("primary_rows", [6, 3])
@pytest.mark.parametrize("weighting", ["identity", "mass", "damping", "stiffness"])
def test_projection_identities_for_every_weighting(robot, weighting, primary_rows):
    rng = np.random.default_rng(2)
    exact = 0
    for _ in range(10):
        q_target, (q, dq) = random_state(robot, rng)[0], random_state(robot, rng)
        ee, _, joints = make_tasks(robot, q_target)
        if primary_rows == 3:
            ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(EE_TRANSLATION))
            ee.set_target(robot.frame_position("flange"))
        controller = ag.NullspaceProjection(ee, joints, weighting=weighting)
        tau = controller.torque(q, dq)
        n = controller.nullspace
        jsharp_t = controller.generalized_inverse_transpose
        scale = 1 + np.abs(n).max()
        if controller.damping > 0:  # near-singular: the identities hold only approximately
            continue
        exact += 1
        np.testing.assert_allclose(jsharp_t @ n, 0, atol=1e-8 * scale)
        np.testing.assert_allclose(n @ n, n, atol=1e-8 * scale)
        if weighting == "mass":
            np.testing.assert_allclose(ee.jacobian() @ np.linalg.solve(robot.mass_matrix(), n), 0, atol=1e-8 * scale)
        robot.update(q, dq)
        np.testing.assert_allclose(tau, ee.torque() + n @ joints.torque(), atol=1e-9)
    assert exact >= 8, "most random postures are far from singular"


def test_no_weighting_is_superposition(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    q, dq = q_target + 0.03, np.full(7, 0.1)
    projected = ag.NullspaceProjection(make_tasks(robot, q_target)[0], make_tasks(robot, q_target)[2], "none")
    tau = projected.torque(q, dq)
    np.testing.assert_array_equal(projected.nullspace, np.eye(7))
    ee, _, joints = make_tasks(robot, q_target)
    np.testing.assert_allclose(tau, ag.Superposition([ee, joints]).torque(q, dq), atol=1e-12)


SINGULAR = {
    "stretched arm": np.zeros(7),
    # joint 6 at zero aligns the axes of joints 5 and 7, joint 2 at zero those of 1 and 3: the
    # flange Jacobian loses a rank (with joint 6 alone the redundant arm keeps full rank).
    "aligned wrist and shoulder": np.array([0.3, 0.0, -0.4, -1.1, 0.5, 0.0, 0.2]),
}


@pytest.mark.parametrize("posture", SINGULAR)
def test_singular_postures_give_finite_bounded_torques(robot, posture):
    q = SINGULAR[posture]
    rng = np.random.default_rng(3)
    robot.update(q)
    assert np.linalg.svd(robot.frame_jacobian("flange"), compute_uv=False)[-1] < 1e-9, "the posture is singular"
    for _ in range(20):
        ee, elbow, joints = make_tasks(robot, q + rng.normal(scale=0.3, size=7))
        superposition = ag.Superposition([ee, elbow])
        tau = superposition.torque(q, rng.normal(size=7))
        max_force = np.array([p.peak_force for p in ee.law.profiles])
        bound = np.abs(ee.jacobian()).T @ max_force + np.abs(elbow.jacobian()).T @ np.full(3, ELBOW.peak_force)
        assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= bound + 1e-9)
        for weighting in ("identity", "mass", "damping", "stiffness"):
            projection = ag.NullspaceProjection(ee, joints, weighting=weighting)
            tau = projection.torque(q, rng.normal(size=7))
            assert np.all(np.isfinite(tau)) and not projection.fault
            assert projection.conditioning > 1e6 and projection.damping > 0


def test_hierarchy_protects_each_level(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    robot.update(q_target)
    position = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(EE_TRANSLATION))
    position.set_target(robot.frame_position("flange"))
    rotation = ag.FrameTask(robot, "flange", ag.FractalImpedance([EE_ROTATION] * 3), axes=("rx", "ry", "rz"))
    rotation.set_target(rotation=robot.frame_rotation("flange"))
    joints = make_tasks(robot, q_target)[2]
    hierarchy = ag.Hierarchy([position, rotation, joints], weighting="mass")
    q = q_target + 0.05
    tau = hierarchy.torque(q, np.zeros(7))
    robot.update(q)
    m_inv = np.linalg.inv(robot.mass_matrix())
    below_1 = tau - position.torque()
    below_2 = below_1 - hierarchy.nullspace(0) @ rotation.torque()
    np.testing.assert_allclose(position.jacobian() @ m_inv @ below_1, 0, atol=1e-9)
    np.testing.assert_allclose(np.vstack([position.jacobian(), rotation.jacobian()]) @ m_inv @ below_2, 0, atol=1e-9)
    with pytest.raises(ag.ConfigError, match="more than the 7 joints"):
        ag.Hierarchy([make_tasks(robot, q_target)[0], position, joints])


def test_non_finite_input_gives_safe_torque_and_latches_fault(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    controller = ag.Superposition(make_tasks(robot, q_target)[:2], gravity_compensation=True)
    good = controller.torque(q_target, np.zeros(7))
    robot.update(q_target)
    np.testing.assert_allclose(good, robot.gravity(), atol=1e-9)
    q_bad = q_target.copy()
    q_bad[2] = np.nan
    tau = controller.torque(q_bad, np.zeros(7))
    assert controller.fault and np.all(np.isfinite(tau))
    np.testing.assert_allclose(tau, robot.gravity(), atol=1e-9)
    controller.reset()
    assert not controller.fault
    model_free = ag.Superposition(make_tasks(robot, q_target)[:2])
    assert np.all(model_free.torque(q_target, np.full(7, np.inf)) == 0) and model_free.fault


def test_torque_takes_any_array_like_and_returns_a_fresh_array(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    q, dq = q_target + 0.01, np.full(7, 0.05)
    controller = ag.Superposition(make_tasks(robot, q_target)[:2])
    expected = controller.torque(q, dq)
    for q_like, dq_like in [(list(q), tuple(dq)), (np.repeat(q, 2)[::2], dq.astype(np.float32).astype(object)),
                            (q.reshape(7, 1), dq.reshape(1, 7))]:
        controller.reset()
        np.testing.assert_allclose(controller.torque(q_like, dq_like), expected, rtol=1e-6, atol=1e-12)
    controller.reset()
    from_integers = controller.torque(np.zeros(7, dtype=int), np.zeros(7, dtype=int))
    controller.reset()
    np.testing.assert_array_equal(from_integers, controller.torque(np.zeros(7), np.zeros(7)))
    first = controller.torque(q, dq)
    kept = first.copy()
    second = controller.torque(q_target, np.zeros(7))
    assert first.flags.writeable and not np.shares_memory(first, second)
    np.testing.assert_array_equal(first, kept)
    with pytest.raises(ag.ConfigError, match="Controller.torque: dq must have 7 entries, got 8"):
        controller.torque(q, np.zeros(8))
    with pytest.raises(ag.ConfigError, match="Controller.torque: q must have 7 entries, got 1"):
        controller.torque(0.0, dq)
    assert not controller.fault


def test_subset_of_axes_and_point_offset(robot):
    q = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    robot.update(q)
    task = ag.FrameTask(robot, "link7", ag.LinearImpedance([100.0, 100.0, 5.0], [1.0, 1.0, 0.1]),
                        axes=("x", "z", "rz"), offset=[0.0, 0.0, 0.1])
    task.set_target(robot.frame_position("link7", [0, 0, 0.1]) + [0.01, 0.5, -0.02], robot.frame_rotation("link7"))
    np.testing.assert_allclose(task.error(), [0.01, -0.02, 0.0], atol=1e-12)
    full = robot.frame_jacobian("link7", [0, 0, 0.1])
    np.testing.assert_allclose(task.jacobian(), full[[0, 2, 5]])
    np.testing.assert_allclose(task.torque(), full[[0, 2, 5]].T @ np.array([1.0, -2.0, 0.0]), atol=1e-12)


def test_bad_input_is_refused_clearly(robot):
    law = ag.FractalImpedance.position(ELBOW)
    with pytest.raises(ag.ConfigError, match="unknown frame 'elbow_link'.*frames: .*link4"):
        ag.FrameTask(robot, "elbow_link", law)
    with pytest.raises(ag.ConfigError, match="law has 3 axes but axes names 2"):
        ag.FrameTask(robot, "link4", law, axes=("x", "y"))
    with pytest.raises(ag.ConfigError, match="axes must be distinct names"):
        ag.FrameTask(robot, "link4", law, axes=("x", "y", "q"))
    with pytest.raises(ag.ConfigError, match="law must be a FractalImpedance or a LinearImpedance"):
        ag.FrameTask(robot, "link4", ELBOW)
    task = ag.FrameTask(robot, "link4", law)
    with pytest.raises(ag.ConfigError, match="no target position"):
        ag.Superposition([task]).torque(np.zeros(7), np.zeros(7))
    with pytest.raises(ag.ConfigError, match="position must have 3 entries, got 2"):
        task.set_target([0.1, 0.2])
    with pytest.raises(ag.ConfigError, match="no target"):
        ag.Superposition([ag.JointTask(robot, ag.LinearImpedance(K_Q, B_Q))]).torque(np.zeros(7), np.zeros(7))
    task.set_target([0.1, 0.2, 0.3])
    with pytest.raises(ag.ConfigError, match="q must have 7 entries, got 6"):
        ag.Superposition([task]).torque(np.zeros(6), np.zeros(7))
    joints = ag.JointTask(robot, ag.LinearImpedance(K_Q, B_Q), target=np.zeros(7))
    not_positive = np.eye(7)
    not_positive[4, 4] = 0.0
    with pytest.raises(ag.ConfigError, match="weighting \\(W\\) must be positive definite"):
        ag.NullspaceProjection(task, joints, weighting=not_positive)
    with pytest.raises(ag.ConfigError, match="weighting must be one of"):
        ag.NullspaceProjection(task, joints, weighting="inertia")
    fic_joints = ag.JointTask(robot, ag.FractalImpedance([ELBOW] * 7), target=np.zeros(7))
    with pytest.raises(ag.ConfigError, match="needs a secondary JointTask with a LinearImpedance"):
        ag.NullspaceProjection(task, fic_joints, weighting="stiffness")
    with pytest.raises(ag.ConfigError, match="unknown joint 'joint9'"):
        ag.JointTask(robot, ag.LinearImpedance([1.0], [1.0]), joints=["joint9"])
    other = ag.Robot.from_mjcf(models.path("kuka_lwr4"))
    with pytest.raises(ag.ConfigError, match="same Robot"):
        ag.Superposition([task, ag.JointTask(other, ag.LinearImpedance(K_Q, B_Q), target=np.zeros(7))])


def test_nested_gravity_compensation_is_kept(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    alone = ag.Superposition([make_tasks(robot, q_target)[1]], gravity_compensation=True)
    wrapped = ag.Superposition([ag.Superposition([make_tasks(robot, q_target)[1]], gravity_compensation=True)])
    tau_alone, tau_wrapped = alone.torque(q_target, np.zeros(7)), wrapped.torque(q_target, np.zeros(7))
    robot.update(q_target)
    assert np.linalg.norm(robot.gravity()) > 10.0
    np.testing.assert_allclose(tau_wrapped, tau_alone, atol=1e-12)
    np.testing.assert_allclose(tau_wrapped, robot.gravity(), atol=1e-9)
    explicit = ag.Superposition([make_tasks(robot, q_target)[1], ag.GravityCompensation(robot)])
    np.testing.assert_allclose(explicit.torque(q_target, np.zeros(7)), tau_alone, atol=1e-12)


def test_nested_force_feedback_reads_the_ticks_force_reading(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])

    def feedback():
        elbow = make_tasks(robot, q_target)[1]
        return ag.ForceFeedback(elbow, desired_force=5.0, contact_offset=float(elbow.target_position[0]), axis=0)

    top, nested = feedback(), feedback()
    start = nested.haptic.reference
    root = ag.Superposition([ag.Superposition([nested]), make_tasks(robot, q_target)[2]])
    for force in (0.0, 1.0, 2.0, 3.0):
        top.torque(q_target, np.zeros(7), force=force)
        root.torque(q_target, np.zeros(7), force=force)
    assert top.haptic.reference == nested.haptic.reference != start, "the nested exploration saw every reading"
    np.testing.assert_allclose(nested.task.target_position, top.task.target_position, atol=1e-15)
    with pytest.raises(ag.ConfigError, match="no force sensor"):
        ag.Superposition([feedback()]).torque(q_target, np.zeros(7))


def test_fault_reasons_are_named(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    controller = ag.Controller(ag.Superposition(make_tasks(robot, q_target)))
    controller.torque(q_target, np.zeros(7))
    assert controller.fault_reason == ag.FaultReason.none
    tau = controller.torque(q_target, np.full(7, np.nan))
    assert controller.fault_reason == ag.FaultReason.non_finite_input and np.all(tau == 0)
    controller.reset()
    assert controller.fault_reason == ag.FaultReason.none


class _PythonSpring(ag.Task):
    """A task written in Python: a spring of stiffness k [N/m] on a frame's position."""

    def __init__(self, robot, frame, target, stiffness):
        super().__init__(robot, 3, name="python_spring")
        self.frame, self.target, self.stiffness = frame, np.asarray(target, float), stiffness

    def jacobian(self):
        return self.robot.frame_jacobian(self.frame)[:3]

    def wrench(self):
        return self.stiffness * (self.target - self.robot.frame_position(self.frame))


def test_a_task_written_in_python_plugs_into_every_composition(robot):
    q_target = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    q = q_target + 0.02
    robot.update(q_target)
    target = robot.frame_position("link4")
    same = ag.FrameTask(robot, "link4", ag.LinearImpedance(np.full(3, 300.0), np.zeros(3)))
    same.set_target(target)
    np.testing.assert_allclose(ag.Superposition([_PythonSpring(robot, "link4", target, 300.0)]).torque(q, np.zeros(7)),
                               ag.Superposition([same]).torque(q, np.zeros(7)), atol=1e-12)
    ee, _, joints = make_tasks(robot, q_target)
    projected = ag.NullspaceProjection([_PythonSpring(robot, "link4", target, 300.0)], [ee, joints], "mass")
    tau = projected.torque(q, np.zeros(7))
    assert np.all(np.isfinite(tau)) and not projected.fault
    assert "task.python_spring.wrench" in projected.telemetry()

    class Broken(_PythonSpring):
        def wrench(self):
            raise RuntimeError("sensor unplugged")

    with pytest.raises(RuntimeError, match="sensor unplugged"):
        ag.Superposition([Broken(robot, "link4", target, 300.0)]).torque(q, np.zeros(7))
