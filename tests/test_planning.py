"""The planning layer (SPEC 6, 7): trajectories are consistent (velocity = d position / dt) and
have the specified shapes; the postural optimisation reaches random reachable targets on the
project's arms inside the joint limits, gives a smooth, repeatable q_ref along the figure-of-8,
and every task's reference follows from it; bad input is refused with a clear message."""

import dataclasses
import re

import numpy as np
import pinocchio as pin
import pytest

import agonist as ag
from agonist._core import rotation_log_jacobian
from agonist.arm import models
from agonist.planning import (
    LWR4_FIGURE_EIGHT_POSTURE,
    LWR4_FIGURE_EIGHT_ROTATION,
    Circle,
    Cosine,
    FigureEight,
    Line,
    PosturalOptimizer,
    task_references,
)

MILLIMETRE = 1e-3
DEGREE = np.deg2rad(1.0)

TRAJECTORIES = {
    "figure_eight": FigureEight(),
    "figure_eight_fast_ramped": FigureEight(speed=2.0, ramp=1.5),
    "line": Line(),
    "line_diagonal_ramped": Line(direction=(1.0, 1.0, 0.0), peak_speed=0.7, ramp=0.5),
    "circle": Circle(centre=(0.5, 0.1, 0.4)),
    "circle_fast_clockwise": Circle(centre=(0.5, 0.1, 0.4), period=Circle.FAST_PERIOD, start_angle=1.0,
                                    clockwise=True),
    "cosine": Cosine(),
}


def robot_named(name):
    return ag.Robot.from_mjcf(models.path(name))


# --- trajectories ------------------------------------------------------------------------------

@pytest.mark.parametrize("name", TRAJECTORIES)
def test_velocity_is_the_derivative_of_position(name):
    trajectory = TRAJECTORIES[name]
    times = np.random.default_rng(0).uniform(-1.0, 2 * trajectory.period, 200)
    step = 1e-6
    after, _ = trajectory.sample(times + step)
    before, _ = trajectory.sample(times - step)
    _, velocities = trajectory.sample(times)
    np.testing.assert_allclose((after - before) / (2 * step), velocities, atol=1e-6)
    np.testing.assert_allclose(trajectory.velocity(times[0]), velocities[0])
    np.testing.assert_allclose(trajectory.position(times[0]), trajectory.sample(times[:1])[0][0])


@pytest.mark.parametrize("name", [name for name in TRAJECTORIES if TRAJECTORIES[name].ramp == 0.0])
def test_trajectories_repeat_after_their_period(name):
    trajectory = TRAJECTORIES[name]
    times = np.linspace(0.0, trajectory.period, 101)
    positions, velocities = trajectory.sample(times)
    later, later_velocities = trajectory.sample(times + trajectory.period)
    np.testing.assert_allclose(later, positions, atol=1e-12)
    np.testing.assert_allclose(later_velocities, velocities, atol=1e-12)


def test_figure_eight_stays_in_its_box_and_fills_it():
    for speed in (0.5, 1.0, 2.0):
        trajectory = FigureEight(speed=speed)
        assert trajectory.period == pytest.approx(4.0 / speed)
        positions, _ = trajectory.sample(np.linspace(0.0, trajectory.period, 4001))
        np.testing.assert_allclose(positions[:, 0], 0.6)
        assert np.abs(positions[:, 1]).max() == pytest.approx(0.1, abs=1e-6)
        assert positions[:, 2].min() == pytest.approx(0.3, abs=1e-6)
        assert positions[:, 2].max() == pytest.approx(0.7, abs=1e-6)
    # the speed scale only retimes the path
    slow, fast = FigureEight(), FigureEight(speed=2.0)
    times = np.linspace(0.0, 2.0, 50)
    np.testing.assert_allclose(fast.sample(times)[0], slow.sample(2 * times)[0])
    np.testing.assert_allclose(fast.sample(times)[1], 2 * slow.sample(2 * times)[1])


@pytest.mark.parametrize("peak_speed", [0.4, 0.5, 0.7])
def test_line_has_the_stroke_and_the_peak_speed_asked_for(peak_speed):
    line = Line(peak_speed=peak_speed)
    positions, velocities = line.sample(np.linspace(0.0, line.period, 20001))
    np.testing.assert_allclose(positions[:, [0, 2]], np.tile([0.6, 0.5], (len(positions), 1)))
    assert positions[:, 1].min() == pytest.approx(-0.25) and positions[:, 1].max() == pytest.approx(0.25)
    assert np.linalg.norm(velocities, axis=1).max() == pytest.approx(peak_speed, rel=1e-6)
    np.testing.assert_allclose(line.velocity(0.0), 0.0, atol=1e-15)  # starts at rest


def test_circle_keeps_its_radius_plane_and_speed():
    for period, clockwise in ((Circle.STANDARD_PERIOD, False), (Circle.FAST_PERIOD, True)):
        circle = Circle(centre=(0.5, 0.1, 0.4), period=period, clockwise=clockwise)
        positions, velocities = circle.sample(np.linspace(0.0, period, 500))
        offsets = positions - circle.centre
        np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), 0.1)
        np.testing.assert_allclose(offsets[:, 2], 0.0)
        np.testing.assert_allclose(np.linalg.norm(velocities, axis=1), 2 * np.pi * 0.1 / period)
        turning = np.cross(offsets, velocities)[:, 2]
        assert np.all(turning < 0) if clockwise else np.all(turning > 0)
    np.testing.assert_allclose(Circle(centre=(0, 0, 0), start_angle=np.pi / 2).position(0.0), [0, 0.1, 0], atol=1e-15)


def test_cosine_is_the_planar_target_of_appendix_b():
    cosine = Cosine()
    assert cosine.period == 35.0
    np.testing.assert_allclose(cosine.rotation, np.eye(3))
    positions, _ = cosine.sample(np.linspace(0.0, 35.0, 3501))
    np.testing.assert_allclose(positions[:, 0], 0.75)
    np.testing.assert_allclose(positions[:, 2], 0.0)
    np.testing.assert_allclose(positions[0], [0.75, 0.5, 0.0])
    assert positions[:, 1].min() == pytest.approx(-0.5)


def test_ramp_starts_at_rest_and_then_runs_the_path_half_a_ramp_late():
    ramp = 1.0
    ramped, plain = FigureEight(ramp=ramp), FigureEight()
    np.testing.assert_allclose(ramped.sample([-0.5, 0.0])[0], np.tile(plain.position(0.0), (2, 1)))
    np.testing.assert_allclose(ramped.sample([-0.5, 0.0])[1], 0.0)
    late = np.linspace(ramp, 5.0, 50)
    np.testing.assert_allclose(ramped.sample(late)[0], plain.sample(late - ramp / 2)[0], atol=1e-12)
    np.testing.assert_allclose(ramped.sample(late)[1], plain.sample(late - ramp / 2)[1], atol=1e-12)
    # the velocity grows smoothly: no jump in acceleration across the ramp's ends
    step = 1e-4
    for t in (0.0, ramp):
        acceleration = [(ramped.velocity(s + step) - ramped.velocity(s)) / step for s in (t - 2 * step, t + step)]
        np.testing.assert_allclose(acceleration[0], acceleration[1], atol=1e-2)


def test_trajectories_are_immutable():
    trajectory = FigureEight()
    with pytest.raises(dataclasses.FrozenInstanceError):
        trajectory.speed = 2.0
    with pytest.raises(ValueError):
        trajectory.centre[0] = 1.0


@pytest.mark.parametrize("make, field, value", [
    (lambda: FigureEight(speed=0.0), "speed", "0.0"),
    (lambda: FigureEight(speed=-1.0), "speed", "-1.0"),
    (lambda: FigureEight(amplitude_y=-0.1), "amplitude_y", "-0.1"),
    (lambda: FigureEight(frequency_z=0.0), "frequency_z", "0.0"),
    (lambda: FigureEight(centre=(0.6, 0.0)), "centre", "(0.6, 0.0)"),
    (lambda: Line(peak_speed=0.0), "peak_speed", "0.0"),
    (lambda: Line(stroke=-0.5), "stroke", "-0.5"),
    (lambda: Line(direction=(0, 0, 0)), "direction", "(0, 0, 0)"),
    (lambda: Circle(centre=(0, 0, 0), period=0.0), "period", "0.0"),
    (lambda: Circle(centre=(0, 0, 0), radius=-0.1), "radius", "-0.1"),
    (lambda: Cosine(period=-35.0), "period", "-35.0"),
    (lambda: Cosine(amplitude=float("nan")), "amplitude", "nan"),
    (lambda: Line(ramp=-1.0), "ramp", "-1.0"),
    (lambda: Line(rotation=2 * np.eye(3)), "rotation", "2."),
])
def test_bad_trajectory_parameters_are_refused_naming_field_and_value(make, field, value):
    with pytest.raises(ag.ConfigError, match=re.escape(field)) as error:
        make()
    assert value in str(error.value)


# --- postural optimisation ---------------------------------------------------------------------

def pose_errors(robot, q, position, rotation, frame="flange"):
    robot.update(q)
    return (np.linalg.norm(position - robot.frame_position(frame)),
            np.linalg.norm(pin.log3(rotation @ robot.frame_rotation(frame).T)))


@pytest.mark.parametrize("name", ["kuka_lwr4", "kuka_iiwa7"])
def test_solve_reaches_random_reachable_targets_inside_the_limits(name):
    robot = robot_named(name)
    optimizer = PosturalOptimizer(robot)
    rng = np.random.default_rng(7)
    worst = np.zeros(2)
    for _ in range(15):
        q_target = rng.uniform(0.8 * robot.lower_limits, 0.8 * robot.upper_limits)
        robot.update(q_target)
        position, rotation = robot.frame_position("flange"), robot.frame_rotation("flange")
        for q_start in (None, q_target + rng.normal(0.0, 0.3, robot.nv)):
            q = optimizer.solve(position, rotation, q_start=q_start)
            assert np.all(q >= robot.lower_limits + optimizer.limit_margin - 1e-12)
            assert np.all(q <= robot.upper_limits - optimizer.limit_margin + 1e-12)
            worst = np.maximum(worst, pose_errors(robot, q, position, rotation))
    assert worst[0] < MILLIMETRE and worst[1] < DEGREE, f"worst error {worst[0]} m, {np.rad2deg(worst[1])} deg"


def test_solve_position_only_with_a_tool_offset_and_the_start_orientation():
    robot = robot_named("kuka_lwr4")
    offset = np.array([0.0, 0.0, 0.1])
    optimizer = PosturalOptimizer(robot, orientation=False, offset=offset)
    target = np.array([0.5, -0.2, 0.4])
    q = optimizer.solve(target, q_start=LWR4_FIGURE_EIGHT_POSTURE)
    robot.update(q)
    assert np.linalg.norm(robot.frame_position("flange", offset) - target) < MILLIMETRE
    # without a rotation a 6-D task keeps the start's orientation
    full = PosturalOptimizer(robot)
    q = full.solve(target, q_start=LWR4_FIGURE_EIGHT_POSTURE)
    robot.update(LWR4_FIGURE_EIGHT_POSTURE)
    start_rotation = robot.frame_rotation("flange")
    assert pose_errors(robot, q, target, start_rotation)[1] < DEGREE


def test_the_optimizer_does_not_disturb_the_callers_robot():
    robot = robot_named("kuka_lwr4")
    robot.update(LWR4_FIGURE_EIGHT_POSTURE)
    before = robot.frame_position("flange")
    PosturalOptimizer(robot).solve([0.5, 0.2, 0.6], LWR4_FIGURE_EIGHT_ROTATION)
    np.testing.assert_array_equal(robot.q, LWR4_FIGURE_EIGHT_POSTURE)
    np.testing.assert_array_equal(robot.frame_position("flange"), before)


@pytest.fixture(scope="module")
def lwr4():
    return robot_named("kuka_lwr4")


@pytest.fixture(scope="module")
def figure_eight_track(lwr4):
    """2 s of the figure-of-8 at 100 Hz on the LWR 4+ from its nominal posture."""
    optimizer = PosturalOptimizer(lwr4, nominal=LWR4_FIGURE_EIGHT_POSTURE)
    trajectory = FigureEight(rotation=LWR4_FIGURE_EIGHT_ROTATION)
    return trajectory, optimizer.track(trajectory, np.arange(200) * 0.01)


def test_figure_eight_posture_is_smooth_inside_the_limits_and_on_target(lwr4, figure_eight_track):
    trajectory, track = figure_eight_track
    dt = 0.01
    speed = np.diff(track.q, axis=0) / dt
    acceleration = np.diff(track.q, 2, axis=0) / dt**2
    # the flange moves at <= 0.45 m/s on an arm of about 0.8 m: a few rad/s, tens of rad/s^2
    assert np.abs(speed).max() < 2.0
    assert np.abs(acceleration).max() < 20.0
    assert np.abs(np.diff(track.q, axis=0)).max() < 0.02  # no jumps between samples
    assert np.all(track.q > lwr4.lower_limits) and np.all(track.q < lwr4.upper_limits)
    np.testing.assert_allclose(track.dq[1:-1], (track.q[2:] - track.q[:-2]) / (2 * dt), atol=0.05)
    for q, position in zip(track.q, trajectory.sample(track.times)[0]):
        errors = pose_errors(lwr4, q, position, LWR4_FIGURE_EIGHT_ROTATION)
        assert errors[0] < MILLIMETRE and errors[1] < DEGREE


def test_posture_repeats_every_cycle_and_does_not_depend_on_the_sampling_rate(lwr4):
    optimizer = PosturalOptimizer(lwr4, nominal=LWR4_FIGURE_EIGHT_POSTURE)
    trajectory = FigureEight(speed=2.0, rotation=LWR4_FIGURE_EIGHT_ROTATION)  # period 2 s
    coarse = optimizer.track(trajectory, np.arange(300) * 0.02)
    np.testing.assert_allclose(coarse.q[200:300], coarse.q[100:200], atol=1e-3)
    fine = optimizer.track(trajectory, np.arange(300) * 0.01)
    np.testing.assert_allclose(fine.q[::2], coarse.q[:150], atol=5e-3)


def test_task_references_come_from_the_same_posture(lwr4, figure_eight_track):
    trajectory, track = figure_eight_track
    offset = np.array([0.0, 0.05, 0.0])
    references = task_references(lwr4, track, ["flange", "link4"], offsets={"link4": offset})
    positions, velocities = trajectory.sample(track.times)
    flange = references["flange"]
    np.testing.assert_allclose(flange.positions, positions, atol=1e-4)
    np.testing.assert_allclose(flange.velocities[:, :3], velocities, atol=1e-9)
    np.testing.assert_allclose(flange.velocities[:, 3:], 0.0, atol=1e-9)
    for rotation in flange.rotations:
        assert np.linalg.norm(pin.log3(LWR4_FIGURE_EIGHT_ROTATION @ rotation.T)) < DEGREE
    elbow = references["link4"]
    differences = (elbow.positions[2:] - elbow.positions[:-2]) / (track.times[2:] - track.times[:-2])[:, None]
    np.testing.assert_allclose(elbow.velocities[1:-1, :3], differences, atol=2e-3)
    assert np.abs(elbow.velocities[:, :3]).max() > 0.05  # the elbow does move
    lwr4.update(track.q[10])
    np.testing.assert_allclose(elbow.positions[10], lwr4.frame_position("link4", offset))
    np.testing.assert_allclose(elbow.rotations[10], lwr4.frame_rotation("link4"))


# --- the C++ iterations against the Python formulas ----------------------------------------------

def numpy_step(optimizer, q, error, A, nominal, pull):
    """One damped Gauss-Newton step with the pull and the clamp as the module docstring writes
    it, with numpy.linalg.pinv for C^+ (the oracle of PostureSolver.step)."""
    above = q - (optimizer.upper - optimizer.limit_band)
    below = (optimizer.lower + optimizer.limit_band) - q
    limit_residual = np.where(above > 0, above, 0.0) - np.where(below > 0, below, 0.0)
    active = (limit_residual != 0.0).astype(float)
    hessian = optimizer.pose_weight * A.T @ A + np.diag(optimizer.limit_weight * active + optimizer.posture_weights
                                                        + optimizer.regularisation)
    gradient = optimizer.pose_weight * A.T @ error - optimizer.limit_weight * active * limit_residual
    step = np.linalg.solve(hessian, gradient)
    constraints = np.vstack([A, np.eye(q.size)[active > 0]])
    step += pull * (np.eye(q.size) - np.linalg.pinv(constraints, rcond=1e-6) @ constraints) @ (nominal - q)
    step *= min(1.0, optimizer.max_step / np.max(np.abs(step)))
    return np.clip(q + step, optimizer.lower, optimizer.upper)


def random_axis(rng):
    axis = rng.normal(size=3)
    return axis / np.linalg.norm(axis)


@pytest.mark.parametrize("angle", [1e-7, 1e-4, 1e-3, 0.02, 1.0, 3.0])
def test_rotation_log_jacobian_is_jlog3_and_the_derivative_of_the_log(angle):
    log = angle * random_axis(np.random.default_rng(1))
    jacobian = rotation_log_jacobian(log)
    np.testing.assert_allclose(jacobian, pin.Jlog3(pin.exp3(log)), rtol=0, atol=1e-9)  # Jlog3 is 1e-10 off at 1e-3 rad
    step, rotation = 1e-6, pin.exp3(log)
    differences = np.column_stack([(pin.log3(rotation @ pin.exp3(step * axis))
                                    - pin.log3(rotation @ pin.exp3(-step * axis))) / (2 * step) for axis in np.eye(3)])
    np.testing.assert_allclose(jacobian, differences, rtol=0, atol=1e-7)


@pytest.mark.parametrize("orientation, offset", [(True, None), (True, (0.0, 0.02, 0.1)), (False, (0.0, 0.0, 0.1))])
def test_solver_residual_is_the_python_formula_and_minus_the_error_derivative(lwr4, orientation, offset):
    optimizer = PosturalOptimizer(lwr4, orientation=orientation, offset=offset)
    solver, robot, rng = optimizer._solver, lwr4.copy(), np.random.default_rng(3)
    target, rotation = np.array([0.5, 0.1, 0.4]), LWR4_FIGURE_EIGHT_ROTATION
    for _ in range(10):
        q = rng.uniform(0.8 * lwr4.lower_limits, 0.8 * lwr4.upper_limits)
        error, A, position_error, orientation_error = solver.evaluate(q, target, rotation)
        robot.update(q)
        jacobian = robot.frame_jacobian("flange", offset)
        expected_error = target - robot.frame_position("flange", offset)
        expected_A = jacobian[:3]
        if orientation:
            deviation = rotation @ robot.frame_rotation("flange").T
            expected_error = np.concatenate([expected_error, pin.log3(deviation)])
            expected_A = np.vstack([expected_A, pin.Jlog3(deviation) @ jacobian[3:]])
        np.testing.assert_allclose(error, expected_error, rtol=0, atol=1e-12)  # up to 1e-14 near pi rad
        np.testing.assert_allclose(A, expected_A, rtol=0, atol=1e-9)
        assert position_error == pytest.approx(np.linalg.norm(expected_error[:3]), abs=1e-15)
        assert orientation_error == pytest.approx(np.linalg.norm(expected_error[3:]), abs=1e-12)
        step = 1e-6
        differences = np.column_stack([(solver.evaluate(q + step * e, target, rotation)[0]
                                        - solver.evaluate(q - step * e, target, rotation)[0]) / (2 * step)
                                       for e in np.eye(lwr4.nv)])
        np.testing.assert_allclose(A, -differences, rtol=0, atol=1e-6)


def test_solver_step_is_the_python_formula_near_the_limits_with_the_pull(lwr4):
    optimizer = PosturalOptimizer(lwr4, nominal=LWR4_FIGURE_EIGHT_POSTURE)
    solver, rng = optimizer._solver, np.random.default_rng(5)
    for trial in range(40):
        q = rng.uniform(0.8 * optimizer.lower, 0.8 * optimizer.upper)
        joints = rng.choice(lwr4.nv, size=trial % 3, replace=False)  # 0, 1 or 2 joints in their limit band
        q[joints] = np.where(rng.random(joints.size) < 0.5, optimizer.lower[joints], optimizer.upper[joints]) \
            + rng.uniform(-0.04, 0.04, joints.size)
        q = np.clip(q, optimizer.lower, optimizer.upper)
        target = np.array([0.6, 0.0, 0.5]) + rng.normal(0.0, 0.01 if trial % 2 else 0.2, 3)  # small and scaled steps
        pull = (0.0, 0.005, 0.1)[trial % 3]
        error, A, _, _ = solver.evaluate(q, target, LWR4_FIGURE_EIGHT_ROTATION)
        expected = numpy_step(optimizer, q, error, A, optimizer.nominal, pull)
        np.testing.assert_allclose(solver.step(q, target, LWR4_FIGURE_EIGHT_ROTATION, optimizer.nominal, pull),
                                   expected, rtol=0, atol=1e-12)


# --- bad input ---------------------------------------------------------------------------------

def test_an_unreachable_point_of_a_trajectory_names_its_time_and_target(lwr4):
    optimizer = PosturalOptimizer(lwr4, nominal=LWR4_FIGURE_EIGHT_POSTURE)
    reaching_out = Line(centre=(0.9, 0.0, 0.5), direction=(1.0, 0.0, 0.0), stroke=1.0,
                        rotation=LWR4_FIGURE_EIGHT_ROTATION)  # from x = 0.4 m out to 1.4 m
    with pytest.raises(ag.UnreachableTargetError) as error:
        optimizer.track(reaching_out, np.arange(200) * 0.01)
    message = str(error.value)
    found = re.search(r"target \[([-\d. ]+)\] at t = ([\d.]+) s is unreachable \(residual ([\d.e-]+) m", message)
    assert found, message
    target, time = np.array(found.group(1).split(), float), float(found.group(2))
    np.testing.assert_allclose(target, reaching_out.position(time), atol=1e-3)
    assert target[0] > 0.7 and time > 0.0


def test_an_unreachable_target_is_refused_by_solve(lwr4):
    with pytest.raises(ag.UnreachableTargetError, match=r"target \[1\.5 +0\. +0\.5\] is unreachable \(residual"):
        PosturalOptimizer(lwr4, restarts=2).solve([1.5, 0.0, 0.5], LWR4_FIGURE_EIGHT_ROTATION)


def test_wrong_sizes_unknown_frames_and_bad_settings_are_refused(lwr4, figure_eight_track):
    optimizer = PosturalOptimizer(lwr4)
    with pytest.raises(ag.ConfigError, match="q_start must have 7 entries"):
        optimizer.solve([0.6, 0.0, 0.5], q_start=np.zeros(6))
    with pytest.raises(ag.ConfigError, match="q_start must have 7 entries"):
        optimizer.track(FigureEight(), [0.0, 0.1], q_start=np.zeros(8))
    with pytest.raises(ag.ConfigError, match="position must have 3 entries"):
        optimizer.solve([0.6, 0.0])
    with pytest.raises(ag.ConfigError, match="strictly increasing"):
        optimizer.track(FigureEight(), [0.0, 0.2, 0.1])
    with pytest.raises(ag.ConfigError, match="unknown frame 'hand'"):
        PosturalOptimizer(lwr4, frame="hand")
    with pytest.raises(ag.ConfigError, match="unknown frame 'hand'"):
        task_references(lwr4, figure_eight_track[1], ["flange", "hand"])
    with pytest.raises(ag.ConfigError, match="offsets"):
        task_references(lwr4, figure_eight_track[1], ["flange"], offsets={"link4": [0, 0, 0]})
    for setting, value in (("max_step", 0.0), ("nominal_gain", 2.0), ("restarts", -1), ("limit_margin", 5.0),
                           ("nominal_time_constant", -0.2), ("iterations", 0), ("pose_weight", float("nan"))):
        with pytest.raises(ag.ConfigError, match=setting):
            PosturalOptimizer(lwr4, **{setting: value})
    with pytest.raises(ag.ConfigError, match="nominal must have 7 entries"):
        PosturalOptimizer(lwr4, nominal=np.zeros(3))
