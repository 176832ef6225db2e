"""The one validation module of the Python side: what each check accepts and refuses, that every
refusal names the owner, the field and the value on one line, and that its words are the C++
core's."""

import math

import numpy as np
import pytest

import agonist as ag
from agonist import sim
from agonist.validation import (
    ROTATION_TOLERANCE,
    finite,
    is_rotation,
    non_negative,
    number,
    positive,
    rotation,
    rotations,
    vector,
    whole,
)


def random_rotations(count: int, seed: int) -> np.ndarray:
    """Rotations from the QR decomposition of Gaussian matrices, the sign fixed to det +1."""
    rng = np.random.default_rng(seed)
    q, r = np.linalg.qr(rng.normal(size=(count, 3, 3)))
    q = q * np.sign(np.diagonal(r, axis1=-2, axis2=-1))[:, None, :]
    q[np.linalg.det(q) < 0, :, 0] *= -1.0
    return q


def refusal(call) -> str:
    with pytest.raises(ag.ConfigError) as raised:
        call()
    message = str(raised.value)
    assert "\n" not in message
    return message


def test_scalars_are_accepted_in_their_range_and_converted():
    assert finite("Owner", "x", -3) == -3.0 and isinstance(finite("Owner", "x", -3), float)
    assert non_negative("Owner", "x", 0) == 0.0 and positive("Owner", "x", np.float32(0.5)) == 0.5
    assert whole("Owner", "n", 2.0) == 2 and whole("Owner", "n", np.int64(3), 1) == 3
    assert math.isnan(number("Owner", "x", math.nan)), "number() only checks the type"


@pytest.mark.parametrize("check, value", [
    (finite, math.inf), (finite, math.nan), (non_negative, -1e-12), (non_negative, math.nan),
    (positive, 0.0), (positive, -math.inf), (finite, True), (positive, "1.0"), (positive, None),
    (lambda owner, field, value: whole(owner, field, value, 1), 0),
    (lambda owner, field, value: whole(owner, field, value), 1.5),
])
def test_a_refused_scalar_is_named_with_its_owner_field_and_value(check, value):
    message = refusal(lambda: check("Owner 'a'", "the_field", value))
    assert message.startswith("Owner 'a': the_field") and repr(value).strip("'") in message, message


def test_a_unit_goes_in_brackets_after_the_field():
    assert "duration [s] must be finite and > 0, got 0" in refusal(lambda: positive("Push", "duration", 0, "s"))


def test_vectors_are_flattened_sized_and_checked_for_finite_entries():
    assert vector("Owner", "v", [[1, 2], [3, 4]], 4).tolist() == [1.0, 2.0, 3.0, 4.0]
    given = np.arange(3.0)
    assert vector("Owner", "v", given, 3) is given, "a float64 vector of the right size is not copied"
    assert vector("Owner", "v", [1, 2, 3, 4, 5], None).size == 5
    assert np.isnan(vector("Owner", "v", [math.nan, 0.0], 2, require_finite=False)[0])
    assert "Owner: v must have 3 entries, got 2" in refusal(lambda: vector("Owner", "v", [1, 2], 3))
    assert "v [m] must be finite, got [0.0, inf, 0.0]" in refusal(lambda: vector("Owner", "v", [0, math.inf, 0], 3,
                                                                                 "m"))
    assert "v must be 2 numbers" in refusal(lambda: vector("Owner", "v", ["a", "b"], 2))


def test_rotations_pass_and_every_kind_of_non_rotation_is_refused():
    good = random_rotations(200, seed=3)
    assert is_rotation(good).all() and is_rotation(good).shape == (200,)
    reflected = good * np.array([1.0, 1.0, -1.0])
    scaled = good * (1.0 + 10 * ROTATION_TOLERANCE)
    sheared = good + 10 * ROTATION_TOLERANCE * np.triu(np.ones((3, 3)), 1)
    holed = good.copy()
    holed[:, 1, 2] = np.nan
    for bad in (reflected, scaled, sheared, holed):
        assert not is_rotation(bad).any()
    nearly = good + 0.1 * ROTATION_TOLERANCE * np.triu(np.ones((3, 3)), 1)
    assert is_rotation(nearly).all(), "within the tolerance"


def test_a_refused_rotation_names_its_row_and_entries():
    stack = random_rotations(4, seed=5)
    stack[2] = 2.0 * np.eye(3)
    message = refusal(lambda: rotations("Schedule", "rotation", stack))
    assert "Schedule: rotation row 2 = [[2.0, 0.0, 0.0]" in message and "det +1" in message
    assert rotations("Schedule", "rotation", stack[:2]).shape == (2, 3, 3)
    assert "row" not in refusal(lambda: rotation("Task", "rotation", -np.eye(3)))
    assert "must be 3 x 3, got shape (2, 2)" in refusal(lambda: rotation("Task", "rotation", np.eye(2)))
    assert "must be 3 x 3, got shape (2, 3, 3)" in refusal(lambda: rotation("Task", "rotation", stack[:2]))
    np.testing.assert_array_equal(rotation("Task", "rotation", stack[0].tolist()), stack[0])


def test_python_and_cpp_word_the_same_refusal_alike():
    profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)
    words = "widen_for_sampling: period (T) must be finite and > 0, got 0"
    assert refusal(lambda: ag.widen_for_sampling(profile, "antagonist", 0.0, 2.0, 0.02)).startswith(words)
    assert refusal(lambda: positive("widen_for_sampling", "period (T)", 0.0)).startswith(words)


def test_the_library_refuses_its_parameters_in_the_words_of_this_module():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)
    task = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(profile, profile))
    assert refusal(lambda: task.set_target(rotation=-np.eye(3))) == refusal(
        lambda: rotation("FrameTask 'flange'", "rotation", -np.eye(3)))
    assert refusal(lambda: sim.Push("link7", 0.0, 0.0, (1, 0, 0))) == refusal(
        lambda: positive("Push on 'link7'", "duration", 0.0, "s"))
    assert refusal(lambda: sim.SensorModel(delay=-1)) == refusal(
        lambda: whole("SensorModel", "delay", -1, 0, "ticks"))
    assert refusal(lambda: sim.Obstacle("sphere", [0.1], [0.0, math.nan, 0.3])) == refusal(
        lambda: vector("Obstacle 'obstacle'", "position", [0.0, math.nan, 0.3], 3, "m"))
    assert refusal(lambda: robot.update(np.zeros(6))) == refusal(lambda: vector("Robot.update", "q", np.zeros(6), 7))
