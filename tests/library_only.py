"""The library alone: run by scripts/test.sh with the Python of a fresh virtual environment that
holds the agonist wheel and its own dependencies (NumPy, Pinocchio, MuJoCo) and nothing else.

It checks that none of the reproduction app's dependencies can be imported, that a control tick
(a Robot from a packaged MJCF, an FIC FrameTask, Controller.torque) gives a finite torque, that a
0.2 s simulation after a plain ``import agonist`` gives a finite trace, and that the ``agonist``
command exits 2 with a one-line hint to install ``agonist[experiments]``. Exits non-zero, naming
what failed, otherwise prints one line per check."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

#: What the app's extras (experiments, ray) add to the library's dependencies.
APP_DEPENDENCIES = ("pandas", "statsmodels", "scipy", "pyarrow", "matplotlib", "tqdm", "ray", "tomli")
Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])


def fail(message: str) -> None:
    sys.exit(f"library-only: FAILED: {message}")


def check_no_app_dependency() -> None:
    importable = [name for name in APP_DEPENDENCIES if importlib.util.find_spec(name) is not None]
    if importable:
        fail(f"the app's dependencies are importable next to the library alone: {', '.join(importable)}")
    print(f"library-only: none of {', '.join(APP_DEPENDENCIES)} is importable")


def check_control_tick(ag) -> None:
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(
        ag.Sigmoid(stiffness=5000, linear_limit=0.005, saturation=0.006, max_force=150)))
    robot.update(Q0)
    ee.set_target(robot.frame_position("flange") + np.array([0.0, 0.0, 0.01]))
    controller = ag.Superposition([ee])
    torque = np.asarray(controller.torque(Q0, np.zeros(7)))
    if torque.shape != (7,) or not np.all(np.isfinite(torque)) or not np.any(torque):
        fail(f"a control tick gave the torque {torque}")
    print(f"library-only: a control tick gives a finite torque, |tau| = {np.linalg.norm(torque):.3g} N m")


def check_simulation(ag) -> None:
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    hold = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 50.0), np.full(7, 5.0)), target=Q0)
    world = ag.sim.World(ag.models.path("kuka_lwr4"), robot_gravity_compensation=True)
    trace = ag.sim.simulate(world, ag.Superposition([hold]), rate=1000, duration=0.2, initial_q=Q0)
    if len(trace) != 200 or trace.meta["interrupted"]:
        fail(f"a 0.2 s simulation at 1 kHz recorded {len(trace)} ticks, meta {trace.meta}")
    for name in ("q", "dq", "torque_command", "torque_applied"):
        if not np.all(np.isfinite(trace[name])):
            fail(f"the simulation's column {name} is not finite")
    print(f"library-only: a 0.2 s simulation ({trace.meta['loop']} loop) gives a finite trace of {len(trace)} ticks")


def check_command() -> None:
    command = Path(sys.executable).parent / "agonist"
    if not command.is_file():
        fail(f"the wheel installed no agonist command at {command}")
    answer = subprocess.run([str(command), "list"], capture_output=True, text=True)
    lines = answer.stderr.splitlines()
    if answer.returncode != 2 or len(lines) != 1 or "Traceback" in answer.stderr or \
            'pip install "agonist[experiments]"' not in lines[0]:
        fail(f"`agonist list` exited {answer.returncode} with stderr {answer.stderr!r}; expected exit 2 and one "
             f"line saying to install agonist[experiments]")
    print(f"library-only: `agonist list` exits 2: {lines[0]}")


def main() -> None:
    check_no_app_dependency()
    import agonist as ag

    loaded = sorted(name for name in sys.modules if name.startswith(("agonist.app", "agonist.app.analysis",
                                                                      "agonist.app.sweep", "agonist.app.cli")))
    if loaded:
        fail(f"import agonist loaded app modules: {loaded}")
    check_control_tick(ag)
    check_simulation(ag)
    check_command()


if __name__ == "__main__":
    main()
