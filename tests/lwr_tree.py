"""The LWR 4+ tree the law tests size: Table 1's end-effector pose FIC and an elbow position FIC,
superimposed, and three postures of paper 000's workspace."""

import numpy as np

import agonist as ag

LWR = ag.models.path("kuka_lwr4")
POSTURES = np.array([[0.0, 0.7, 0.0, -1.4, 0.0, 0.9, 0.0], [0.3, 0.8, 0.1, -1.2, 0.2, 0.5, -0.3],
                     [-0.2, 0.5, -0.1, -1.6, 0.1, 1.0, 0.4]])
#: Table 1's elbow profile (K_0, x_0, x_b, F_max).
TABLE1_ELBOW = (5000, 0.01, 0.011, 50)


def table1_tree(rule="antagonist", elbow=TABLE1_ELBOW):
    """(robot, end-effector task "ee", elbow task "elbow", their Superposition) with ``rule``;
    ``elbow`` the elbow profile's (K_0, x_0, x_b, F_max)."""
    robot = ag.Robot.from_mjcf(LWR)
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(
        ag.Sigmoid(5000, 0.005, 0.006, 150), ag.Sigmoid(100, 0.057, 0.63, 100), rule=rule), name="ee")
    elbow_task = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ag.Sigmoid(*elbow), rule=rule), name="elbow")
    return robot, ee, elbow_task, ag.Superposition([ee, elbow_task])
