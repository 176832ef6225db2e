"""Real arms' loops, each behind an optional extra: ``agonist.robots.franka`` (a Franka through
pylibfranka, ``pip install "agonist[franka]"``). Importing this package needs no extra."""

from agonist.robots.franka import FRANKA_RATE_HZ, FRANKA_TORQUE_RATE, FrankaLoop, FrankaRun, franka_output_stage

__all__ = ["FRANKA_RATE_HZ", "FRANKA_TORQUE_RATE", "FrankaLoop", "FrankaRun", "franka_output_stage"]
