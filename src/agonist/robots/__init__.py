"""Real arms' loops, each behind an optional extra: ``agonist.robots.franka`` (a Franka through
pylibfranka) and ``agonist.robots.franky_sim`` (franky-sim, a MuJoCo FR3 behind libfranka's
protocol, as the robot), ``pip install "agonist[franka]"``. Importing this package needs no extra."""

from agonist.robots.franka import FRANKA_RATE_HZ, FRANKA_TORQUE_RATE, FrankaLoop, FrankaRun, franka_output_stage
from agonist.robots.franky_sim import FrankySim, fr3_urdf

__all__ = ["FRANKA_RATE_HZ", "FRANKA_TORQUE_RATE", "FrankaLoop", "FrankaRun", "FrankySim", "fr3_urdf",
           "franka_output_stage"]
