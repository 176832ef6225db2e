"""Paper 000's figure-of-8 on arms no one here wrote, with gains designed for them, on the
hardware plant: example-robot-data's Panda and UR5 next to the project's three KUKA models, and a
Panda whose URDF this test perturbs, given only its frame names."""

import json
import xml.etree.ElementTree as ElementTree
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

import mujoco
import numpy as np
import pytest

from agonist.app import registry
from agonist.app.cli import main
from agonist.app.harness import arm_on_path
from agonist.app.studies import paper000
from agonist.sim import World
from extras import arm_file

#: The stated tracking bound of a designed arm on the hardware plant: every axis's RMSE of the
#: true end-effector position after the ramp at or below paper 000's own on the LWR [mm] (the
#: hardware grid's goal too).
TRACKING_BOUND_MM = dict(zip("xyz", paper000.PAPER_RMSE_MM["free"]))
#: The run: the ramp (1 s) and 2 s of the 8, one rule, the sampled-data law, designed gains.
SHORT = ["--duration", "3", "--rule", "antagonist", "--gains", "auto", "--set", "plant.preset=hardware",
         "--set", "law.kind=sampled-data", "--no-progress"]


def _run(capsys, out: Path, *arguments) -> tuple:
    """(stdout, the rule's summary) of `agonist reproduce figure8 ARGUMENTS` in this process."""
    assert main(["reproduce", "figure8", *arguments, "--out", str(out), *SHORT]) == 0
    summary = json.loads((out / "antagonist" / "summary.json").read_text())
    return capsys.readouterr().out, summary


@pytest.mark.parametrize("name", ["panda", "ur5", "kuka_lwr4", "kuka_iiwa7", "kuka_iiwa14"])
def test_each_arm_tracks_the_eight_with_designed_gains(name, capsys, tmp_path):
    arm_file(name)  # installed (or, outside CI, skipped)
    output, summary = _run(capsys, tmp_path, "--robot", name)
    metrics = summary["metrics"]
    assert all(metrics["ee_rmse_mm"][axis] <= TRACKING_BOUND_MM[axis] for axis in "xyz"), metrics["ee_rmse_mm"]
    assert metrics["stable"] and metrics["torque_within_limits"]
    assert metrics["gain_design"]["toml"] in output  # the design is printed, as it was run
    designed = tomllib.loads(metrics["gain_design"]["toml"])
    config = summary["config"]
    assert designed["end_effector"]["translation"] == config["end_effector"]["translation"]
    assert (metrics["elbow_rmse_mm"] is None) == (name == "ur5") == ("elbow" not in designed)
    assert metrics["arm"]["end_effector"] == config["end_effector"]["frame"]


def _perturbed_panda(folder: Path, lengths: float, masses: float) -> Path:
    """The Panda with every joint origin's offset x ``lengths`` and every link's mass x ``masses``
    (its inertia x masses x lengths^2, its centre of mass x lengths)."""
    tree = ElementTree.parse(str(arm_file("panda")))
    for origin in tree.getroot().iter("origin"):
        xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
        origin.set("xyz", " ".join(f"{v:.17g}" for v in xyz * lengths))
    for inertial in tree.getroot().iter("inertial"):
        mass = inertial.find("mass")
        mass.set("value", f"{float(mass.get('value')) * masses:.17g}")
        inertia = inertial.find("inertia")
        for key, value in inertia.attrib.items():
            inertia.set(key, f"{float(value) * masses * lengths**2:.17g}")
    path = folder / "perturbed_panda.urdf"
    tree.write(path)
    return path


def test_a_perturbed_arm_given_only_its_frames(capsys, tmp_path):
    """Its printed design meets its own torque constraint at every posture it was made over (with
    equality at one: the largest F_max), by MuJoCo's Jacobians of the simulated arm, and the arm
    tracks within the stated bound."""
    path = _perturbed_panda(tmp_path, lengths=1.08, masses=1.25)
    output, summary = _run(capsys, tmp_path / "out", "--robot", str(path), "--end-effector", "panda_hand",
                           "--elbow", "panda_link4")
    metrics = summary["metrics"]
    fragment = output[output.index("```toml") + len("```toml"):]
    design = tomllib.loads(fragment[:fragment.index("```")])
    assert design["end_effector"]["frame"] == "panda_hand" and design["elbow"]["frame"] == "panda_link4"
    config = registry.resolve("figure8", {"run.robot": str(path), "end_effector.frame": "panda_hand",
                                          "elbow.frame": "panda_link4", "gains.design": "auto",
                                          "plant.preset": "hardware", "law.kind": "sampled-data",
                                          "run.duration_s": 3.0, "run.rules": ["antagonist"]})
    _, plan = arm_on_path.plan_arm(config)
    world = World(plan.arm.path)
    share = config["gains"]["torque_share"]
    limits = world.torque_limits
    forces = {"end_effector": (design["end_effector"]["translation"]["max_force"],
                               design["end_effector"]["rotation"]["max_force"]),
              "elbow": (design["elbow"]["translation"]["max_force"], 0.0)}
    worst = 0.0
    for q in plan.track.q[::arm_on_path.LAW_POSTURE_STRIDE]:
        world.data.qpos[:] = q
        mujoco.mj_kinematics(world.model, world.data)
        mujoco.mj_comPos(world.model, world.data)
        load = np.zeros(world.model.nv)
        for task, frame in (("end_effector", "panda_hand"), ("elbow", "panda_link4")):
            linear, angular = np.zeros((3, world.model.nv)), np.zeros((3, world.model.nv))
            body = world.body_id(frame)
            mujoco.mj_jac(world.model, world.data, linear, angular, world.data.xpos[body], body)
            load += np.abs(linear).sum(axis=0) * forces[task][0] + np.abs(angular).sum(axis=0) * forces[task][1]
        worst = max(worst, float(np.max(load / (share * limits))))
    assert worst == pytest.approx(1.0, rel=1e-6)  # within the budget everywhere, at it somewhere
    assert all(metrics["ee_rmse_mm"][axis] <= TRACKING_BOUND_MM[axis] for axis in "xyz"), metrics["ee_rmse_mm"]
    assert metrics["stable"] and metrics["torque_within_limits"]
    assert any("no armature" in note for note in metrics["arm"]["notes"])


def test_designed_gains_on_the_papers_plant_bring_the_models_gravity(capsys, tmp_path):
    """The papers' plant leaves the arm's weight to the controller, and designed forces leave it
    out: the controller then compensates its model's g(q), says so, and the arm tracks."""
    assert main(["reproduce", "figure8", "--robot", "kuka_iiwa7", "--gains", "auto", "--duration", "3", "--rule",
                 "antagonist", "--out", str(tmp_path), "--no-progress"]) == 0
    summary = json.loads((tmp_path / "antagonist" / "summary.json").read_text())
    assert summary["config"]["plant"]["preset"] == "papers" and summary["config"]["run"]["gravity_compensation"]
    assert arm_on_path.DESIGNED_GRAVITY_NOTE in summary["metrics"]["gain_design"]["notes"]
    assert arm_on_path.DESIGNED_GRAVITY_NOTE in capsys.readouterr().out
    metrics = summary["metrics"]
    assert metrics["stable"] and all(metrics["ee_rmse_mm"][axis] <= TRACKING_BOUND_MM[axis] for axis in "xyz")
