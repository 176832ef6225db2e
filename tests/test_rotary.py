"""Paper 001's bench in short runs: contact after impact, saturation, the direction of the
haptic search, the switch, and the bench's config checks."""

import numpy as np
import pytest

import agonist as ag
from agonist.app import registry
from agonist.app.studies.paper001 import Case, measure, measure_switch, run_case, switch_run


@pytest.fixture(scope="module")
def config():
    return registry.resolve("rotary", {"run.duration_s": 6.0})


def contact_case(damping):
    return Case("contact", "antagonist", 1e-3, 100.0, 5.0, 500.0, damping, 0.5)


def test_contact_is_kept_after_impact_on_an_overdamped_stop_and_lost_on_an_undamped_one(config):
    kept = run_case(config, contact_case(300.0))
    torque = kept["force_reading"]
    first = np.argmax(torque > 0)
    assert first > 0 and np.all(torque[first:] > 0), "pressed from the impact on"
    assert not measure(config, contact_case(300.0), kept)["contact_lost_after_impact"]
    bouncing = measure(config, contact_case(0.0), run_case(config, contact_case(0.0)))
    assert bouncing["contact_lost_after_impact"] and bouncing["separations"] >= 1


def test_desired_torque_above_max_force_saturates_at_max_force(config):
    case = Case("welded", "antagonist", 1e-3, 100.0, 20.0, 100.0, 189.7, 0.0)
    trace = run_case(config, case)
    max_force = config["fic"]["max_force"]
    assert np.all(np.abs(trace["torque_command"]) <= max_force + 1e-9)
    assert measure(config, case, trace)["final_torque_error_nm"] == pytest.approx(20.0 - max_force, abs=0.05)


@pytest.mark.parametrize("rule", ["original", "antagonist"])
def test_reference_moves_in_the_direction_that_reduces_the_force_error(config, rule):
    case = Case("welded", rule, 1e-3, 100.0, 5.0, 100.0, 189.7, 0.0)
    trace = run_case(config, case)
    reference = trace["task.axis.haptic_reference"]  # after each tick's update
    # tick k >= 1 explores (its first tick reached for the contact) with the torque sensed at k-1
    step = np.diff(reference)
    error = 5.0 - trace["force_reading"][:-1]
    moving = np.abs(error) > 1e-9
    assert np.all(np.sign(step[moving]) == np.sign(error[moving]))
    assert measure(config, case, trace)["nmse_last5s"] < 1e-3, "and the force converges to T_d"


def test_switch_antagonist_has_no_jump_original_jumps_as_predicted(config):
    for peak in (0.1005, 0.1025, 0.105):
        original = measure_switch(config, "original", peak, switch_run(config, "original", peak, 1e-3))
        antagonist = measure_switch(config, "antagonist", peak, switch_run(config, "antagonist", peak, 1e-3))
        assert original["max_force_jump_at_switch"] == pytest.approx(original["predicted_jump_nm"], rel=1e-3, abs=1e-3)
        assert original["max_force_jump_at_switch"] > 1.0
        # only what the first hold moved the axis: K_c x (F T^2 / 2 I), about 2e-4 N m here
        assert antagonist["max_force_jump_at_switch"] < 1e-3


@pytest.mark.parametrize("override, field", [
    ({"run.inertia": -10.0}, "run.inertia"),
    ({"run.sigma": 0.0}, "run.sigma"),
    ({"run.sigma": 1.5}, "run.sigma"),
    ({"welded.desired_torques": [5.0, 0.0]}, "welded.desired_torques"),
    ({"contact.desired_torque": -1.0}, "contact.desired_torque"),
    ({"run.duration_s": 4.0}, "run.duration_s"),
])
def test_bad_bench_configs_name_the_field(override, field, tmp_path):
    with pytest.raises(ag.ConfigError, match=field):
        registry.get("rotary").run(registry.resolve("rotary", override), tmp_path, False)


def test_rotary_report_checks_every_claim(tmp_path):
    config = registry.resolve("rotary-contact", {"run.duration_s": 5.5, "run.rules": ["antagonist"],
                                                 "contact.environment_stiffnesses": [500.0],
                                                 "contact.environment_dampings": [0.0]})
    result = registry.get("rotary-contact").run(config, tmp_path, False)
    assert "contact: never lost after the impact" in result.report and "separations" in result.report
    assert (tmp_path / "nmse.png").is_file() and (tmp_path / "case00" / "summary.json").is_file()
    for metrics in result.metrics.values():
        for key in ("nmse", "nmse_last5s", "contact_lost_after_impact", "final_torque_error_nm",
                    "max_force_jump_at_switch"):
            assert key in metrics
