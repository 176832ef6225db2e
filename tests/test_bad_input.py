"""The bad-input corpus: what a new user might type, each answered by a one-line error that names
the field and the value (exit code 2 from the CLI), never a traceback and never a silent run."""

import json
import math

import numpy as np
import pytest

import agonist as ag
from agonist import models, sim
from agonist.app import registry
from agonist.app.cli import main
from agonist.app.folders import STAMP, claim_folder
from agonist.app.outputs import replacing, write_json
from agonist.app.runs import write_run
from agonist.sim import Trace

# --- the command line: (argv, what the message must name) --------------------------------------

CLI_CASES = [
    (["check", "figure8", "--duration", "0"], ["run.duration_s", "0"]),
    (["check", "figure8", "--duration", "-1"], ["run.duration_s", "-1"]),
    (["check", "figure8", "--set", "run.duration_s=1e9"], ["run.duration_s", "1e+09"]),
    (["check", "figure8", "--set", "run.duration_s=abc"], ["run.duration_s", "abc"]),
    (["check", "figure8", "--set", "run.rate_hz=inf"], ["run.rate_hz", "inf"]),
    (["check", "figure8", "--set", "run.rate_hz=nan"], ["run.rate_hz", "nan"]),
    (["check", "figure8", "--rate", "-5"], ["run.rate_hz", "-5"]),
    (["check", "figure8", "--set", "run.rate_hz=1e9"], ["run.rate_hz", "1e+09"]),
    (["check", "crank", "--set", "run.physics_steps=0"], ["run.physics_steps", "0"]),
    (["check", "crank", "--set", "run.physics_steps=2.5"], ["run.physics_steps", "2.5"]),
    (["check", "figure8", "--set", "run.periods=1"], ["run.periods", "1"]),
    (["check", "figure8", "--seed", "-1"], ["run.seed", "-1"]),
    (["check", "figure8", "--set", "run.seed=1.5"], ["run.seed", "1.5"]),
    (["check", "crank", "--trials", "0"], ["sweep.trials", "0"]),
    (["check", "crank", "--set", "sweep.trials=100000"], ["sweep.trials", "100000"]),
    (["check", "figure8", "--set", "run.rules=[]"], ["run.rules", "[]"]),
    (["check", "figure8", "--set", 'run.rules=["original", "original"]'], ["run.rules", "original"]),
    (["check", "figure8", "--rule", "fastest"], ["--rule", "fastest"]),
    (["check", "figure8", "--set", "run.robot=kuka_lwr5"], ["run.robot", "kuka_lwr5"]),
    (["check", "figure8", "--robot", "no/such/arm.urdf"], ["run.robot", "no/such/arm.urdf"]),
    (["check", "figure8", "--robot", "panda", "--gains", "auto", "--set", "gains.torque_share=1.5"],
     ["gains.torque_share", "1.5"]),
    (["check", "figure8", "--set", "run.nominal_posture=[0.1, 0.2]", "--set", "trajectory.scale=-1"],
     ["trajectory.scale", "-1"]),
    (["check", "figure8", "--set", "end_effector.translation.stiffness=1e12"],
     ["end_effector.translation.stiffness", "1e+12"]),
    (["check", "figure8", "--set", "end_effector.translation.stiffness=-1"],
     ["end_effector.translation.stiffness", "-1"]),
    (["check", "figure8", "--set", "end_effector.translation.saturation=0.001"],
     ["end_effector.translation.saturation", "0.001"]),
    (["check", "figure8", "--set", "elbow.translation.max_force=0"], ["elbow.translation.max_force", "0"]),
    (["check", "figure8", "--set", "end_effector.rotation.shape=nan"], ["end_effector.rotation.shape", "nan"]),
    (["check", "figure8", "--set", "law.damping_translation=-3"], ["law.damping_translation", "-3"]),
    (["check", "figure8", "--set", "law.hold_period_s=5"], ["law.hold_period_s", "5"]),
    (["check", "figure8", "--set", "law.kind=magic"], ["law.kind", "magic"]),
    (["check", "figure8", "--set", "law.a_max=0"], ["law.a_max", "0"]),
    (["check", "figure8", "--set", "law.rest_band=-1"], ["law.rest_band", "-1"]),
    (["check", "figure8", "--set", "law.assumed_delay_ticks=-2"], ["law.assumed_delay_ticks", "-2"]),
    (["check", "figure8", "--set", "plant.preset=robot"], ["plant.preset", "robot"]),
    (["reproduce", "figure8", "--out", ""], ["--out", "''"]),
    (["reproduce", "figure8-hardware", "--set", "plant.physics_timestep_s=0.002", "--set", "run.duration_s=0.1"],
     ["physics_timestep_s = 0.002", "0.001 s", "500 Hz"]),
    (["check", "figure8", "--set", "plant.drop_rate=1"], ["plant.drop_rate", "1"]),
    (["check", "figure8", "--set", "plant.delay_ticks=-1"], ["plant.delay_ticks", "-1"]),
    (["check", "figure8", "--set", "plant.delay_ticks=1.5"], ["plant.delay_ticks", "1.5"]),
    (["check", "figure8", "--set", "plant.friction=[1]"], ["plant.friction", "[1]"]),
    (["check", "figure8", "--set", "plant.position_noise=nan"], ["plant.position_noise", "nan"]),
    (["check", "figure8", "--set", "plant.physics_timestep_s=1"], ["plant.physics_timestep_s", "1"]),
    (["check", "figure8", "--set", "trajectory.kind=circle"], ["trajectory.kind", "circle"]),
    (["check", "figure8", "--set", "trajectory.speed=0"], ["trajectory.speed", "0"]),
    (["check", "line", "--set", "trajectory.peak_speed=-0.5"], ["trajectory.peak_speed", "-0.5"]),
    (["check", "line-pushes", "--set", "pushes.magnitude_n=[60, 20]"], ["pushes.magnitude_n", "[60, 20]"]),
    (["check", "line-pushes", "--set", "pushes.duration_s=[0.1]"], ["pushes.duration_s", "[0.1]"]),
    (["check", "line-pushes", "--set", "pushes.mean_interval_s=0"], ["pushes.mean_interval_s", "0"]),
    (["check", "figure8", "--set", "model_error.lengths=0"], ["model_error.lengths", "0"]),
    (["check", "figure8", "--set", "stability.max_error_m=-1"], ["stability.max_error_m", "-1"]),
    (["check", "figure8", "--set", "run.nosuch=1"], ["run.nosuch"]),
    (["check", "figure8", "--set", "run.rate_hz"], ["--set", "run.rate_hz"]),
    (["check", "figure8-hardware", "--set", "grid.laws=[]"], ["grid.laws", "[]"]),
    (["check", "figure8-hardware", "--set", 'grid.a_max=["auto", 0]'], ["grid.a_max", "0"]),
    (["check", "crank", "--set", "run.q0_deg=[nan, 0, 0, 0, 0, 0, 0]"], ["run.q0_deg", "nan"]),
    (["check", "crank", "--set", "run.q0_deg=[0, 0]"], ["run.q0_deg", "[0, 0]"]),
    (["check", "crank", "--set", "case.nullspace=2"], ["case.nullspace", "2"]),
    (["check", "planar", "--set", "case.nullspace=4"], ["case.nullspace", "4"]),
    (["check", "crank", "--set", "joints.stiffness=[1, 2, 3]"], ["joints.stiffness", "[1, 2, 3]"]),
    (["check", "crank", "--set", "case.composition=magic"], ["case.composition", "magic"]),
    (["check", "crank", "--set", 'sweep.compositions=["mass", "mass"]'], ["sweep.compositions", "mass"]),
    (["check", "rotary", "--set", "run.sigma=2"], ["run.sigma", "2"]),
    (["check", "rotary", "--set", "run.control_periods_s=[0]"], ["run.control_periods_s", "[0]"]),
    (["check", "rotary", "--set", "run.duration_s=full"], ["run.duration_s", "full"]),
    (["check", "rotary", "--set", "case.kind=magic"], ["case.kind", "magic"]),
    (["check", "rotary", "--set", "welded.stiffnesses=[100, -1]"], ["welded.stiffnesses", "-1"]),
    (["check", "nosuch"], ["nosuch"]),
    (["reproduce", "figure8", "--duration", "abc"], ["--duration", "abc"]),
    (["reproduce", "figure8", "--seed", "x"], ["--seed", "x"]),
    (["reproduce", "figure8", "--duration", "0"], ["run.duration_s", "0"]),
    (["reproduce", "figure8", "--set", "run.rate_hz=inf"], ["run.rate_hz", "inf"]),
    (["reproduce", "figure8", "--rate", "-5"], ["run.rate_hz", "-5"]),
    (["reproduce", "crank", "--backend", "slurm"], ["--backend", "slurm"]),
]


def assert_one_line_error(capsys, code, names):
    """Exit code 2, one line on stderr naming every one of ``names``, no traceback."""
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured
    assert len(lines) == 1, lines
    assert "Traceback" not in captured.err
    for name in names:
        assert name in lines[0], (name, lines[0])
    return lines[0]


@pytest.mark.parametrize("argv, names", CLI_CASES, ids=[" ".join(argv) for argv, _ in CLI_CASES])
def test_the_command_line_answers_a_bad_input_in_one_line(capsys, tmp_path, argv, names):
    if argv[0] == "reproduce":
        argv = [*argv, "--out", str(tmp_path / "out"), "--no-progress"]
    assert_one_line_error(capsys, main(argv), names)
    assert not (tmp_path / "out" / "report.md").exists()  # nothing ran


# --- TOML files: (file content, what the message must name) --------------------------------------

OBSTACLE = 'shape = "box"\nsize = [0.06, 0.2, 0.1]\n'
TOML_CASES = [
    ('experiment = "figure8"\n[run]\nduration_s = 0\n', ["run.duration_s", "0"]),
    ('experiment = "figure8"\n[run]\nrate_hz = "fast"\n', ["run.rate_hz", "fast"]),
    ('experiment = "figure8"\n[run]\nrules = ["original", "original"]\n', ["run.rules", "original"]),
    ('experiment = "figure8"\n[run\nrate_hz = 5\n', ["config.toml", "not valid TOML"]),
    ('[run]\nrate_hz = 500.0\n', ["config.toml", "experiment"]),
    ('experiment = "figure9"\n', ["figure9"]),
    ('experiment = "figure8"\n[[obstacles]]\n' + OBSTACLE + 'position = [nan, 0.0, 0.31]\n',
     ["obstacles[0].position", "nan"]),
    ('experiment = "figure8"\n[[obstacles]]\n' + OBSTACLE + 'position = [0.39, 0.0, 0.31]\ncolour = "red"\n',
     ["obstacles[0].colour"]),
    ('experiment = "figure8"\n[[obstacles]]\n' + OBSTACLE, ["obstacles[0].position"]),
    ('experiment = "figure8"\n[[obstacles]]\nshape = "cube"\nsize = [0.1]\nposition = [0.4, 0, 0.3]\n',
     ["obstacles[0].shape", "cube"]),
    ('experiment = "figure8"\n[[obstacles]]\nshape = "box"\nsize = [0.1, -1, 0.1]\nposition = [0.4, 0, 0.3]\n',
     ["obstacles[0].size", "-1"]),
    ('experiment = "figure8"\n[[obstacles]]\n' + OBSTACLE + 'position = [0.39, 0.0, 0.31]\nfriction = -1\n',
     ["obstacles[0].friction", "-1"]),
    ('experiment = "figure8"\nobstacles = 3\n', ["obstacles", "3"]),
    ('experiment = "crank"\n[run]\nq0_deg = [0, 0, 0, inf, 0, 0, 0]\n', ["run.q0_deg", "inf"]),
    ('experiment = "figure8-hardware"\n[grid]\nrobot_gravity_compensation = [true, true]\n',
     ["grid.robot_gravity_compensation", "true"]),
]


@pytest.mark.parametrize("content, names", TOML_CASES, ids=[str(i) for i in range(len(TOML_CASES))])
def test_a_bad_toml_file_is_answered_in_one_line(capsys, tmp_path, content, names):
    path = tmp_path / "config.toml"
    path.write_text(content)
    assert_one_line_error(capsys, main(["check", str(path)]), names)
    assert_one_line_error(capsys, main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]), names)


# --- the Python API: (what raises, what the message must name) ----------------------------------

@pytest.fixture(scope="module")
def robot():
    return ag.Robot.from_mjcf(models.path("kuka_lwr4"))


def _frame_task(robot):
    profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0, shape=20.0)
    task = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(profile, profile))
    task.set_target(position=np.zeros(3), rotation=np.eye(3))
    return task


def _joint_model(tmp_path, joint_range: str) -> str:
    text = open(models.path("kuka_lwr4")).read()
    start = text.index('range="', text.index("<joint"))
    end = text.index('"', start + len('range="'))
    path = tmp_path / "arm.xml"
    path.write_text(text[:start] + f'range="{joint_range}"' + text[end + 1:])
    return str(path)


def _urdf_model(tmp_path, lower: str, upper: str) -> str:
    """A one-joint URDF arm whose joint limits are ``lower`` and ``upper``."""
    inertial = ('<inertial><mass value="1"/>'
                '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>')
    path = tmp_path / "arm.urdf"
    path.write_text(f'<robot name="arm"><link name="base">{inertial}</link><link name="link1">{inertial}</link>'
                    f'<joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/>'
                    f'<axis xyz="0 0 1"/><limit lower="{lower}" upper="{upper}" effort="10" velocity="1"/>'
                    f'</joint></robot>')
    return str(path)


API_CASES = {
    "a 3x3 matrix of ones as a target rotation": (
        lambda robot, tmp: _frame_task(robot).set_target(rotation=np.ones((3, 3))), ["rotation", "1."]),
    "a reflection as a target rotation": (
        lambda robot, tmp: _frame_task(robot).set_target(rotation=-np.eye(3)), ["rotation", "-1."]),
    "a NaN target rotation": (
        lambda robot, tmp: _frame_task(robot).set_target(rotation=np.full((3, 3), np.nan)), ["rotation", "nan"]),
    "a NaN target position": (
        lambda robot, tmp: _frame_task(robot).set_target(np.array([0.1, np.nan, 0.2])), ["position", "nan"]),
    "a NaN target velocity": (
        lambda robot, tmp: _frame_task(robot).set_target(velocity=np.array([np.nan, 0.0, 0.0])),
        ["velocity", "nan"]),
    "a schedule of scaled rotations": (
        lambda robot, tmp: sim.TargetSchedule(_frame_task(robot), np.zeros((3, 3)), 2.0 * np.eye(3)),
        ["rotation", "2.0"]),
    "simulate from a NaN posture": (
        lambda robot, tmp: sim.simulate(sim.World(models.path("kuka_lwr4")), ag.Superposition([ag.JointTask(
            robot, ag.LinearImpedance(np.zeros(7), np.zeros(7)), target=np.zeros(7))]), 1000.0, 0.01,
            np.full(7, np.nan)), ["q", "nan"]),
    "a start velocity of inf": (
        lambda robot, tmp: sim.World(models.path("kuka_lwr4")).reset(np.zeros(7), np.full(7, np.inf)),
        ["dq", "inf"]),
    "a joint range that is not numbers": (
        lambda robot, tmp: ag.Robot.from_mjcf(_joint_model(tmp, "abc def")), ["range", "abc def"]),
    "a joint range upside down": (
        lambda robot, tmp: ag.Robot.from_mjcf(_joint_model(tmp, "1 -1")), ["range", "1 -1"]),
    "a URDF joint whose limits are upside down": (
        lambda robot, tmp: ag.Robot.from_urdf(_urdf_model(tmp, "1", "-1")), ["joint1", "lower = 1", "upper = -1"]),
    "a URDF joint limit that is not a number": (
        lambda robot, tmp: ag.Robot.from_urdf(_urdf_model(tmp, "abc", "1")), ["URDF", "arm.urdf"]),
    "a joint named twice": (
        lambda robot, tmp: ag.JointTask(robot, ag.LinearImpedance(np.ones(2), np.ones(2)),
                                        joints=["joint1", "joint1"]), ["joints", "joint1"]),
    "resolve with a zero duration": (
        lambda robot, tmp: registry.resolve("figure8", {"run.duration_s": 0.0}), ["run.duration_s", "0.0"]),
    "resolve with an infinite rate": (
        lambda robot, tmp: registry.resolve("planar", {"run.rate_hz": math.inf}), ["run.rate_hz", "inf"]),
    "merge_overrides with a NaN obstacle": (
        lambda robot, tmp: registry.merge_overrides(registry.resolve("figure8"), {"obstacles": [
            {"shape": "sphere", "size": [0.1], "position": [0.4, math.nan, 0.3]}]}),
        ["obstacles[0].position", "nan"]),
}


@pytest.mark.parametrize("case", list(API_CASES))
def test_the_python_api_refuses_a_bad_input_in_one_line(robot, tmp_path, case):
    call, names = API_CASES[case]
    with pytest.raises(ValueError) as raised:
        call(robot, tmp_path)
    message = str(raised.value)
    assert "\n" not in message
    for name in names:
        assert name in message, (name, message)


def test_a_profile_whose_linear_region_ends_above_max_force_is_built_with_a_warning_naming_the_peak():
    with pytest.warns(UserWarning, match=r"stiffness x linear_limit = 25 .* above max_force = 1.*peak_force = 25"):
        profile = ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=1.0)
    assert profile.peak_force == pytest.approx(25.0) and profile.force(0.0065) == pytest.approx(1.0, rel=1e-3)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ag.Sigmoid(stiffness=5000.0, linear_limit=0.005, saturation=0.006, max_force=150.0)  # Table 1's: no warning


def test_a_composition_reports_the_fault_of_its_own_tick(robot):
    task = _frame_task(robot)
    composed = ag.Superposition([task])
    composed.torque(np.full(7, np.nan), np.zeros(7))
    assert composed.fault_reason == ag.FaultReason.non_finite_input and composed.fault
    composed.reset()
    assert composed.fault_reason == ag.FaultReason.none and not composed.fault


def test_the_corpus_is_large_enough():
    assert len(CLI_CASES) + len(TOML_CASES) + len(API_CASES) >= 60


# --- what is accepted -----------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(registry.experiments()))
def test_every_packaged_configuration_passes_the_schema(capsys, name):
    assert main(["check", name]) == 0
    assert capsys.readouterr().out.strip().startswith("agonist: OK")


def test_every_packaged_field_is_declared_in_the_schema():
    from agonist.app.config import flatten
    from agonist.app.config.schema import field

    for experiment in registry.experiments().values():
        for path in flatten(experiment.defaults()):
            assert field(path, experiment.config_name) is not None, (experiment.name, path)


def test_a_full_duration_is_the_ramp_and_the_periods(robot):
    from agonist.app.harness.arm_on_path import plan

    config = registry.resolve("figure8", {"run.duration_s": "full", "run.periods": 2})
    assert config["run"]["duration_s"] == "full"
    assert registry.resolve("figure8", {"run.duration_s": 2.5})["run"]["duration_s"] == 2.5
    planned = plan(config, robot)
    assert planned.period > 0
    assert len(planned.times) == round((config["run"]["ramp_s"] + 2 * planned.period) * planned.rate)


def test_frame_placement_is_a_copy(robot):
    robot.update(np.zeros(7))
    placement = robot.frame_placement("flange")
    before = placement.translation.copy(), placement.rotation.copy()
    robot.update(np.full(7, 0.4))
    assert np.array_equal(placement.translation, before[0]) and np.array_equal(placement.rotation, before[1])
    assert not np.allclose(robot.frame_placement("flange").translation, before[0])


def test_a_rotation_within_the_tolerance_is_accepted(robot):
    task = _frame_task(robot)
    angle = 0.3
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0.0, 0.0, 1.0]])
    task.set_target(rotation=rotation)
    assert np.allclose(task.target_rotation, rotation)


# --- outputs --------------------------------------------------------------------------------------

def test_summary_json_is_valid_with_nan_as_null_and_the_reason(tmp_path):
    trace = Trace({"time": np.arange(3) / 1e3, "q": np.zeros((3, 2))}, {"interrupted": True})
    path = write_run(tmp_path, trace, {"experiment": "x"}, {"rmse": {"x": math.nan}, "peak": math.inf, "ok": 1.0})
    summary = json.loads(path.read_text(), parse_constant=lambda constant: pytest.fail(constant))
    assert summary["metrics"]["rmse"]["x"] is None and summary["metrics"]["peak"] is None
    nulls = {entry["field"]: entry for entry in summary["nulls"]}
    assert set(nulls) == {"metrics.rmse.x", "metrics.peak"}
    assert "interrupted" in nulls["metrics.peak"]["reason"] and summary["interrupted"] is True


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "figure.png"
    path.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with replacing(path) as temporary:
            temporary.write_bytes(b"half")
            raise KeyboardInterrupt
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figure.png"]
    write_json(path.with_suffix(".json"), {"a": 1})
    assert json.loads(path.with_suffix(".json").read_text()) == {"a": 1}


def test_an_interrupted_run_never_reads_as_a_pass():
    from agonist.app.harness.arm_on_path import interruption_note, verdict

    finished = {"stable": True, "interrupted": False}
    stopped = {"stable": True, "interrupted": True}
    assert verdict(finished, "stable") == "yes"
    assert verdict(stopped, "stable").startswith("NO")
    assert verdict({"stable": False, "interrupted": False}, "stable") == "NO"
    assert interruption_note({"a": finished}) == ""
    assert "Interrupted" in interruption_note({"a": finished, "b": stopped})


def test_an_output_folder_of_another_configuration_is_refused_unless_forced(tmp_path):
    identity = {"experiment": "figure8", "config": registry.resolve("figure8")}
    other = {"experiment": "figure8", "config": registry.resolve("figure8", {"run.rate_hz": 500.0})}
    claim_folder(tmp_path / "out", identity)
    (tmp_path / "out" / "report.md").write_text("old")
    assert claim_folder(tmp_path / "out", identity) == tmp_path / "out"  # a rerun of the same configuration
    with pytest.raises(ValueError, match="run.rate_hz"):
        claim_folder(tmp_path / "out", other)
    claim_folder(tmp_path / "out", other, force=True)
    assert json.loads((tmp_path / "out" / STAMP).read_text())["identity"]["config"]["run"]["rate_hz"] == 500.0
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="--force"):
        claim_folder(tmp_path / "foreign", identity)


def test_the_cli_refuses_a_folder_of_another_run_and_runs_with_force(capsys, tmp_path):
    out = str(tmp_path / "out")
    short = ["reproduce", "figure8", "--rule", "antagonist", "--duration", "0.05", "--out", out, "--no-progress"]
    assert main(short) == 0
    capsys.readouterr()
    assert_one_line_error(capsys, main([*short, "--rate", "500"]), ["out", "run.rate_hz", "--force"])
    assert main([*short, "--rate", "500", "--force"]) == 0
    summary = json.loads((tmp_path / "out" / "antagonist" / "summary.json").read_text())
    assert summary["config"]["run"]["rate_hz"] == 500.0 and summary["interrupted"] is False


def test_a_configured_profile_that_peaks_above_its_max_force_warns_naming_the_field():
    from agonist.app.harness import arm_on_path
    from agonist.app.harness.plant_law import plant_from

    config = registry.resolve("figure8", {"end_effector.translation.max_force": 1.0, "run.duration_s": 0.5})
    config, plan = arm_on_path.plan_arm(config)
    with pytest.warns(UserWarning, match=r"end_effector\.translation: Sigmoid: stiffness x linear_limit = 25"):
        arm_on_path.build_controller(config, ag.Robot.load(plan.arm.path), "antagonist", plan,
                                     plant_from(config["plant"]))
