"""The any-arm experiment on short runs: each arm gets figure8-hardware's metrics and the quick
fault suite's passes under the new law with designed gains, and an arm that cannot be made is
refused with its reason while the others go on."""

import pytest

from agonist.app import registry
from agonist.app.studies import any_arm


def test_an_arm_runs_both_experiments_and_a_bad_one_is_refused_with_its_reason(tmp_path):
    config = registry.resolve("any-arm", {"new_law.duration_s": 4.0})
    config["arms"] = [{"name": "kuka_lwr4", "scale": "auto"}, {"name": "kuka_iiwa7", "scale": 9.0}]
    result = any_arm.run("any-arm", config, tmp_path, workers=1)
    good, bad = result.metrics["kuka_lwr4"], result.metrics["kuka_iiwa7"]
    assert good["figure8"]["law"] == "sampled-data" and good["figure8"]["rule"] == "continuous"
    quick = len(registry.resolve("faults", {})["suite"]["quick"]) + 1  # the quick faults and the fault-free run
    assert good["faults"]["total"] == quick and good["faults"]["passed"] >= quick - 1
    assert "refused" in bad and "reach" in bad["refused"], bad
    text = (tmp_path / "report.md").read_text()
    assert "| kuka_iiwa7 | refused:" in text and "| kuka_lwr4 | " in text


def test_the_overrides_name_the_arm_and_the_new_law():
    config = registry.resolve("any-arm", {})
    changes = any_arm.overrides(config, {"name": "kinova", "scale": 0.8})
    assert changes["run.robot"] == "kinova" and changes["trajectory.scale"] == 0.8
    assert changes["run.rules"] == ["continuous"] and changes["law.max_torque_rate_nm_per_s"] == pytest.approx(1000)
    assert "trajectory.scale" not in any_arm.overrides(config, {"name": "panda", "scale": "auto"})
