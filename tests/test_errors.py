"""The exception hierarchy: every error agonist raises derives from AgonistError, whichever
language raised it, and each kind is raised where it belongs."""

import pickle

import numpy as np
import pytest

import agonist as ag
from agonist.app.sweep import point_id, run_sweep
from agonist.arm import models
from agonist.planning import LWR4_FIGURE_EIGHT_ROTATION, PosturalOptimizer


@pytest.fixture(scope="module")
def robot():
    return ag.Robot.from_mjcf(models.path("kuka_lwr4"))


def test_the_hierarchy_has_one_base_and_keeps_the_builtin_bases():
    assert issubclass(ag.ConfigError, ag.AgonistError) and issubclass(ag.ConfigError, ValueError)
    assert issubclass(ag.UnreachableTargetError, ag.AgonistError) and issubclass(ag.UnreachableTargetError, ValueError)
    assert not issubclass(ag.UnreachableTargetError, ag.ConfigError), "ConfigError is for configuration only"
    assert issubclass(ag.SweepPointError, ag.AgonistError) and issubclass(ag.SweepPointError, RuntimeError)
    assert not issubclass(ag.SweepPointError, ag.ConfigError)
    assert ag.errors.ConfigError is ag._core.ConfigError, "one ConfigError for both languages"


def test_a_configuration_error_thrown_in_cpp_is_an_agonist_error():
    with pytest.raises(ag.AgonistError) as raised:
        ag.Sigmoid(stiffness=-1.0, linear_limit=0.005, saturation=0.006, max_force=150.0)
    assert type(raised.value) is ag.ConfigError
    assert "stiffness" in str(raised.value) and "-1" in str(raised.value)


def test_a_configuration_error_raised_in_python_is_an_agonist_error(robot):
    with pytest.raises(ag.AgonistError) as raised:
        robot.frame_id("hand")
    assert type(raised.value) is ag.ConfigError and "hand" in str(raised.value)


def test_an_unreachable_target_is_an_unreachable_target_error_not_a_config_error(robot):
    optimizer = PosturalOptimizer(robot, restarts=1)
    with pytest.raises(ag.AgonistError) as raised:
        optimizer.solve([2.0, 0.0, 0.5], LWR4_FIGURE_EIGHT_ROTATION)
    assert type(raised.value) is ag.UnreachableTargetError
    assert "unreachable" in str(raised.value) and "2." in str(raised.value)
    with pytest.raises(ag.ConfigError):  # a malformed target stays a configuration error
        optimizer.solve([2.0, 0.0])


def test_a_sweep_point_error_keeps_its_point_through_pickling():
    error = ag.SweepPointError("sweep point abc {'case.stiffness': 1.0} failed", "abc", {"case.stiffness": 1.0})
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is ag.SweepPointError and str(copy) == str(error)
    assert copy.point == "abc" and copy.overrides == {"case.stiffness": 1.0}


def _unreachable_point(overrides: dict) -> dict:
    """A sweep point whose planning fails: the arm cannot reach ``x`` [m] out."""
    lwr4 = ag.Robot.from_mjcf(models.path("kuka_lwr4"))
    PosturalOptimizer(lwr4, restarts=0).solve(np.array([overrides["x"], 0.0, 0.5]), LWR4_FIGURE_EIGHT_ROTATION)
    return {}


def test_a_point_that_fails_at_run_time_stops_the_sweep_with_a_sweep_point_error(tmp_path):
    overrides = {"x": 2.0}
    with pytest.raises(ag.AgonistError) as raised:
        run_sweep(_unreachable_point, [overrides], tmp_path, progress=False)
    assert type(raised.value) is ag.SweepPointError
    assert raised.value.point == point_id(overrides) and raised.value.overrides == overrides
    assert point_id(overrides) in str(raised.value) and "UnreachableTargetError" in str(raised.value)
    assert isinstance(raised.value.__cause__, ag.UnreachableTargetError)
