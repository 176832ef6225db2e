"""The arm: its model for the controller (:class:`Robot`, Pinocchio through the compiled
``RobotModel``), its description from a URDF or MJCF file (:func:`describe_arm`: the arm's joints,
the locked fingers, the end-effector and elbow frames, the torque limits, one file for the world
and the controller) and the packaged models and arm names (:mod:`agonist.arm.models`: one name or
path to one model file)."""

from agonist.arm import models
from agonist.arm.description import ArmDescription, describe_arm
from agonist.arm.robot import Robot

__all__ = ["ArmDescription", "Robot", "describe_arm", "models"]
