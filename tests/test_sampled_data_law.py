"""The sampled-data law (agonist.design.sampled_data) on the project's LWR 4+ model: the sizing
keeps Table 1's gains, meets each axis's bound or says infeasible, uses m_eff from the model, and
sets the hold, the rest band and the damping; and the hold-averaged force itself."""

import numpy as np
import pytest

import agonist as ag
from agonist.design.sampled_data import (
    INFEASIBLE_BAND_MARGIN,
    MAX_DAMPING_GAIN,
    REST_BAND_FLOOR,
    REST_BAND_SIGMAS,
    SampledDataLaw,
    apply_sampled_data_law,
)
from lwr_tree import LWR, POSTURES, table1_tree


def effective_masses(robot, task):
    """1 / diag(J M^-1 J^T), the smallest over POSTURES, computed here independently."""
    masses = np.full(task.rows, np.inf)
    for q in POSTURES:
        robot.update(q)
        jacobian = task.jacobian()
        inverse = np.linalg.inv(robot.mass_matrix())
        masses = np.minimum(masses, 1.0 / np.diag(jacobian @ inverse @ jacobian.T))
    return masses


@pytest.mark.parametrize("rule", ["original", "antagonist", "continuous"])
def test_sizing_keeps_the_gains_and_meets_each_bound(rule):
    robot, ee, elbow, tree = table1_tree(rule)
    before = {id(task): list(task.law.profiles) for task in (ee, elbow)}
    law = SampledDataLaw(period=1e-3, assumed_delay_ticks=1)
    report = apply_sampled_data_law(tree, law, POSTURES)
    rows = iter(report.axes)
    for task in (ee, elbow):
        masses = effective_masses(robot, task)
        for i, (old, new) in enumerate(zip(before[id(task)], task.law.profiles)):
            row = next(rows)
            assert row.effective_mass == pytest.approx(masses[i], rel=1e-9)
            for field in ("stiffness", "linear_limit", "max_force", "shape"):
                assert getattr(new, field) == getattr(old, field), (task.name, i, field)
            assert new.saturation >= old.saturation
            gain = ag.loop_gain(ag.max_axis_slope(new, rule), law.period, masses[i])
            assert gain == pytest.approx(row.gain_after)
            if row.feasible:
                assert gain <= row.max_gain * (1 + 1e-9)
            else:  # no band meets a_max: the band is made no steeper than the linear region
                linear = ag.loop_gain(ag.linear_region_slope(old.stiffness, rule), law.period, masses[i])
                assert linear >= row.max_gain and gain <= INFEASIBLE_BAND_MARGIN * linear * (1 + 1e-9)
    assert report.loop_gain_after < report.loop_gain_before
    assert "a_loop" in report.table() and "| ee | x |" in report.table()


def test_options_set_by_the_law():
    robot, ee, elbow, tree = table1_tree()
    law = SampledDataLaw(period=2e-3, assumed_delay_ticks=2, velocity_noise=4e-3, damping_translation=30.0,
                         damping_rotation=50.0)
    report = apply_sampled_data_law(tree, law, POSTURES)
    assert ee.law.hold_period == 2e-3 and ee.law.delay_ticks == 2
    noise = np.zeros(6)
    for q in POSTURES:
        robot.update(q)
        noise = np.maximum(noise, 4e-3 * np.linalg.norm(ee.jacobian(), axis=1))
    assert np.allclose(ee.law.rest_band, np.maximum(REST_BAND_SIGMAS * noise, REST_BAND_FLOOR))
    assert np.any(REST_BAND_SIGMAS * noise > REST_BAND_FLOOR), "the noise sets some bands, the floor others"
    masses = effective_masses(robot, ee)
    assert np.allclose(ee.law.damping[:3], np.minimum(30.0, MAX_DAMPING_GAIN * masses[:3] / 2e-3))
    assert np.allclose(ee.law.damping[3:], MAX_DAMPING_GAIN * masses[3:] / 2e-3), "50 N m s/rad is capped"
    assert all("capped" in row.damping_reason for row in report.axes if row.task == "ee" and row.kind == "rotation")


def test_the_passivity_damping_is_a_floor_of_c_k0_t_over_two_under_the_given_damping_and_the_cap():
    robot, ee, elbow, tree = table1_tree("continuous")
    law = SampledDataLaw(period=1e-3, assumed_delay_ticks=1, damping_translation=2.0, passivity_damping=1.0,
                         max_torque_rate=1000.0)
    report = apply_sampled_data_law(tree, law, POSTURES)
    for task in (ee, elbow):
        rows = [row for row in report.axes if row.task == task.name]
        for i, (row, profile) in enumerate(zip(rows, task.law.profiles)):
            given = 2.0 if row.kind == "translation" else 0.0
            expected = min(max(given, profile.stiffness * 1e-3 / 2.0), MAX_DAMPING_GAIN * row.effective_mass / 1e-3)
            assert task.law.damping[i] == pytest.approx(expected, rel=1e-12), (task.name, i)
            assert ("passivity" in row.damping_reason) == (profile.stiffness * 1e-3 / 2.0 > given
                                                           and "capped" not in row.damping_reason)
    assert any("passivity" in row.damping_reason for row in report.axes)
    assert any(row.damping_reason == "given" for row in report.axes)
    with pytest.raises(ag.ConfigError, match="passivity_damping.*-1"):
        SampledDataLaw(period=1e-3, passivity_damping=-1.0)


def test_given_bound_and_infeasible_axes():
    robot = ag.Robot.from_mjcf(LWR)
    stiff = ag.FrameTask(robot, "flange", ag.FractalImpedance([ag.Sigmoid._sized(1e5, 0.01, 0.5, 500)] * 3),
                         axes=("rx", "ry", "rz"))
    report = apply_sampled_data_law(stiff, SampledDataLaw(period=1e-3, max_gain=0.03), POSTURES)
    assert not report.feasible
    assert all(not row.feasible and "INFEASIBLE" in row.saturation_reason for row in report.axes)
    assert [p.saturation for p in stiff.law.profiles] == [0.5] * 3, "a band no steeper than the linear region is kept"
    assert all(row.max_gain == 0.03 and row.max_gain_reason == "given" for row in report.axes)


@pytest.mark.parametrize("field, value", [("period", 0.0), ("assumed_delay_ticks", -1), ("assumed_delay_ticks", 0.5),
                                          ("max_gain", -0.1), ("velocity_noise", float("nan")),
                                          ("rest_band", -1.0), ("rest_phase", "maybe")])
def test_bad_law_settings_name_the_field(field, value):
    settings = dict(period=1e-3)
    settings[field] = value
    with pytest.raises(ag.ConfigError, match=field):
        SampledDataLaw(**settings)


def test_bad_postures():
    _, _, _, tree = table1_tree()
    with pytest.raises(ag.ConfigError, match="postures"):
        apply_sampled_data_law(tree, SampledDataLaw(period=1e-3), np.zeros((2, 5)))


def test_hold_averaged_force_is_the_energy_quotient_and_tends_to_F():
    profile = ag.Sigmoid(5000, 0.005, 0.08, 150)
    for e, de in [(0.004, 0.3), (0.0052, -0.8), (0.03, 2.0), (-0.01, 0.5)]:
        held = []
        for period in (1e-2, 1e-3, 1e-4, 1e-5):
            fic = ag.FractalImpedance([profile], hold_period=period)
            h = fic.update([e], [de], [0.0])[0]
            quotient = (profile.energy(e + period * de) - profile.energy(e)) / (period * de)
            assert h == pytest.approx(quotient, rel=1e-9, abs=1e-9)
            held.append(abs(h - profile.force(e)))
        assert held[-1] < 0.2 * held[-2] < 0.04 * held[-3] + 1e-12, "tends to F(e) like T as T -> 0"


def test_delayed_hold_predicts_the_error_now():
    """With d ticks of delay the hold averages over [e - d T v, e - d T v + T de]."""
    profile = ag.Sigmoid(5000, 0.005, 0.08, 150)
    e, de, v, period = 0.006, -0.2, 0.3, 1e-3
    fic = ag.FractalImpedance([profile], hold_period=period, delay_ticks=2)
    h = fic.update([e], [de], [v])[0]
    start = e - 2 * period * v
    assert h == pytest.approx((profile.energy(start + period * de) - profile.energy(start)) / (period * de), rel=1e-9)


def test_phase_statistics_count_switches_and_the_storage_an_episode_creates():
    from agonist.app.analysis import phase_statistics

    profile = ag.Sigmoid(5000, 0.005, 0.08, 150)
    fic = ag.FractalImpedance([profile])
    rows = []
    for e, de in [(0.004, 1), (0.006, 1), (0.006, 1e-9), (0.0055, -1), (0.005, -1), (0.0055, 1), (0.006, 1)]:
        fic.update([e], [de])
        rows.append((e, fic.diverging[0], fic.peak_error[0], fic.convergence_stiffness[0], fic.force[0], 0.0))
    column = [np.array([[row[i]] for row in rows]) for i in range(6)]
    state = dict(zip(("diverging", "peak_error", "convergence_stiffness", "spring_force", "storage_stiffness"),
                     [column[1].astype(bool), *column[2:]]))
    stats = phase_statistics([profile], column[0], state, 1000.0)
    k_c = column[3][3, 0]
    spring = [0.5 * k_c * e * (e - 0.006) for e in (0.0055, 0.005)]
    entering = spring[0] - profile.energy(0.006)
    leaving = profile.energy(0.0055) - spring[1]
    assert stats["exits"] == [1] and stats["switches_per_s"][0] == pytest.approx(2 / 0.007, abs=0.01)
    assert stats["exit_energy_above_x0_j"][0] == pytest.approx(entering + leaving, abs=1e-6)
    assert stats["convergence_stiffness_max"][0] == pytest.approx(k_c, rel=1e-3)
