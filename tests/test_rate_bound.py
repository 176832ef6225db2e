"""The rate bound (agonist.design.rate_bound, docs/theory.md "The rate bound"): an axis's force-rate
demand against an independent scan, the sizing that meets a target without raising a gain, the
joints' demand as the worst direction of each task's oscillation, and the sampled-data law's rate
bound on the LWR 4+, recomputed here from the sized profiles and the model's Jacobians."""

import math

import numpy as np
import pytest

import agonist as ag
from agonist.design import force_rate_demand, joint_rate_demand, size_for_rate
from agonist.design.sampled_data import SampledDataLaw, apply_sampled_data_law
from lwr_tree import POSTURES, table1_tree

#: (K_0, x_0, x_b, F_max): Table 1's end-effector, widened, sized; its rotation; the rotary bench's (falling band).
PROFILES = [(5000, 0.005, 0.006, 150), (5000, 0.005, 0.0675, 150), (5000, 0.005, 0.2, 60), (100, 0.057, 0.63, 100),
            (1000, 0.1, 0.11, 15)]


def scanned_demand(profile, mass):
    amplitudes = np.geomspace(1e-4 * profile.linear_limit, 20 * profile.saturation, 400000)
    return float(np.max(np.asarray(profile.force(amplitudes)) ** 1.5 / np.sqrt(amplitudes * mass)))


@pytest.mark.parametrize("parameters", PROFILES)
def test_demand_matches_a_dense_scan_and_is_at_least_the_linear_regions(parameters):
    profile = ag.Sigmoid._sized(*parameters)  # some peak above max_force on purpose (paper 001's bench)
    for mass in (0.01, 2.0):
        demand, amplitude = force_rate_demand(profile, mass)
        assert demand == pytest.approx(scanned_demand(profile, mass), rel=2e-3)
        assert profile.linear_limit <= amplitude <= profile.saturation * (1 + 1e-9)
        linear = profile.stiffness**1.5 * profile.linear_limit / math.sqrt(mass)
        assert demand >= linear * (1 - 1e-12)
    assert force_rate_demand(ag.Linear(100.0), 1.0) == (math.inf, math.inf)
    with pytest.raises(ag.ConfigError, match="mass"):
        force_rate_demand(profile, 0.0)


@pytest.mark.parametrize("parameters", PROFILES)
@pytest.mark.parametrize("share", [0.9, 0.3, 0.05, 0.005])
def test_sizing_meets_the_target_and_never_raises_a_gain(parameters, share):
    profile = ag.Sigmoid._sized(*parameters)  # some peak above max_force on purpose (paper 001's bench)
    mass = 2.0
    target = share * force_rate_demand(profile, mass)[0]
    sized, reason = size_for_rate(profile, mass, target, max_band=0.2)
    assert force_rate_demand(sized, mass)[0] <= target * (1 + 1e-9), reason
    assert sized.stiffness <= profile.stiffness and sized.max_force <= profile.max_force
    assert sized.saturation >= profile.saturation and sized.saturation <= max(profile.saturation, 0.2) + 1e-12
    assert sized.linear_limit == profile.linear_limit and sized.shape == profile.shape
    assert reason, "a sized profile says what changed"


def test_a_profile_within_its_target_is_kept():
    profile = ag.Sigmoid(*PROFILES[2])
    sized, reason = size_for_rate(profile, 2.0, 1.01 * force_rate_demand(profile, 2.0)[0], 0.2)
    assert reason == "kept" and sized.saturation == profile.saturation and sized.max_force == profile.max_force
    with pytest.raises(ag.ConfigError, match="target"):
        size_for_rate(profile, 2.0, -1.0, 0.2)


def test_joint_demand_is_the_worst_direction_of_each_group_summed_over_groups():
    rng = np.random.default_rng(3)
    jacobians = rng.normal(size=(2, 6, 4))
    demands = rng.uniform(1.0, 5.0, 6)
    groups = ["a"] * 3 + ["b"] * 3
    found = joint_rate_demand(jacobians, demands, groups)
    for p in range(2):
        for j in range(4):
            total = 0.0
            for rows in (slice(0, 3), slice(3, 6)):
                column = jacobians[p, rows, j] * demands[rows]
                directions = rng.normal(size=(20000, 3))
                directions /= np.linalg.norm(directions, axis=1, keepdims=True)
                sampled = np.abs(directions @ column).max()
                worst = np.abs(column @ (column / np.linalg.norm(column)))
                assert sampled <= worst * (1 + 1e-12) and sampled >= 0.99 * worst
                total += worst
            assert found[p, j] == pytest.approx(total, rel=1e-12)


def soft_elbow_tree():
    """Table 1's end-effector under the continuous rule with a soft elbow that fits the budget."""
    return table1_tree("continuous", elbow=(300, 0.01, 0.2, 5))


def recomputed_joint_demand(robot, tasks):
    """The joints' demand (N m/s) of the tasks' profiles now, from m_eff and J of the model."""
    jacobians, demands, groups = [], [], []
    for task in tasks:
        task_jacobians, masses = [], np.full(task.rows, np.inf)
        for q in POSTURES:
            robot.update(q)
            jacobian = task.jacobian()
            inverse = np.linalg.inv(robot.mass_matrix())
            masses = np.minimum(masses, 1.0 / np.diag(jacobian @ inverse @ jacobian.T))
            task_jacobians.append(jacobian)
        jacobians.append(np.array(task_jacobians))
        demands += [force_rate_demand(profile, mass)[0] for profile, mass in zip(task.law.profiles, masses)]
        groups += [(task.name, kind) for kind in task.axis_kinds]
    return joint_rate_demand(np.concatenate(jacobians, axis=1), np.array(demands), groups)


def test_the_law_brings_the_joints_demand_within_its_share_and_keeps_the_axes_that_fit():
    robot, ee, elbow, tree = soft_elbow_tree()
    elbow_before = list(elbow.law.profiles)
    before = recomputed_joint_demand(robot, (ee, elbow)).max()
    law = SampledDataLaw(period=1e-3, assumed_delay_ticks=1, max_torque_rate=1000.0, rate_share=0.8)
    report = apply_sampled_data_law(tree, law, POSTURES)
    after = recomputed_joint_demand(robot, (ee, elbow)).max()
    assert before > 800.0, "Table 1's end-effector demands more than the interface allows"
    assert after <= 800.0 * (1 + 1e-6)
    assert report.rate_bound.demand_before == pytest.approx(before, rel=1e-9)
    assert report.rate_bound.demand_after == pytest.approx(after, rel=1e-6)
    assert [p.stiffness for p in elbow.law.profiles] == [p.stiffness for p in elbow_before], "the soft elbow fits"
    assert all(p.max_force < 150 for p in ee.law.profiles[:3])
    assert "rate bound" in report.table() and "binding at joint" in report.table()
    rows = {(row.task, row.axis): row for row in report.axes}
    assert rows[("elbow", "x")].rate_reason == "kept" and "F_max" in rows[("ee", "x")].rate_reason
    for row in report.axes:  # restart rate and release speed from the joints' budget through the axis's lever
        assert row.restart_rate > 0 and 0 < row.governor_speed < math.inf
    assert ee.law.options(0).restart_rate == rows[("ee", "x")].restart_rate


def test_without_an_interface_limit_the_law_has_no_rate_bound():
    _, ee, _, tree = soft_elbow_tree()
    report = apply_sampled_data_law(tree, SampledDataLaw(period=1e-3, assumed_delay_ticks=1), POSTURES)
    assert report.rate_bound is None and all(row.rate_reason == "no rate bound" for row in report.axes)
    assert ee.law.profiles[0].max_force == 150 and ee.law.options(0).restart_rate == 0.0


@pytest.mark.parametrize("field, value", [("max_torque_rate", 0.0), ("rate_share", 1.5), ("max_band_rotation", -1.0)])
def test_bad_rate_bound_settings_name_the_field(field, value):
    with pytest.raises(ag.ConfigError, match=field):
        SampledDataLaw(period=1e-3, **{field: value})
