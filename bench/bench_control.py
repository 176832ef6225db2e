"""Cost of one Python control tick of paper 000's controller on the LWR 4+ (Robot update,
end-effector 6-axis FIC, elbow 3-axis FIC, superposition) as a ratio to the Pinocchio work it
cannot avoid, measured in the same run: joint Jacobians, frame placements and the two frame
Jacobians. Also the nullspace projection tick with W = M(q). Run: python bench/bench_control.py
"""

import json

import numpy as np
import pinocchio as pin

import agonist as ag
from timing import report

ROUNDS, CALLS = 15, 2000


def main():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    q = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
    dq = np.full(7, 0.05)
    robot.update(q)
    ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(ag.Sigmoid(5000, 0.005, 0.006, 150),
                                                                ag.Sigmoid(100, 0.057, 0.63, 100)))
    elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ag.Sigmoid(5000, 0.01, 0.011, 50)))
    ee.set_target(robot.frame_placement("flange"))
    elbow.set_target(robot.frame_position("link4"))
    superposition = ag.Superposition([ee, elbow])
    joints = ag.JointTask(robot, ag.LinearImpedance(np.full(7, 10.0), np.full(7, 2.0)), target=q)
    projection = ag.NullspaceProjection(ee, joints, weighting="mass")
    model = pin.buildModelFromMJCF(ag.models.path("kuka_lwr4"))
    data = model.createData()
    flange, link4 = model.getFrameId("flange"), model.getFrameId("link4")

    def pinocchio_only():
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pin.getFrameJacobian(model, data, flange, pin.LOCAL_WORLD_ALIGNED)
        pin.getFrameJacobian(model, data, link4, pin.LOCAL_WORLD_ALIGNED)

    cases = {
        "baseline: Pinocchio kinematics + 2 frame Jacobians": pinocchio_only,
        "Superposition([ee 6-D FIC, elbow 3-D FIC]).torque": lambda: superposition.torque(q, dq),
        "NullspaceProjection(ee, joints, 'mass').torque": lambda: projection.torque(q, dq),
    }
    ratios = report("agonist control-tick benchmark", cases, ROUNDS, CALLS, unit="us").ratios
    print(json.dumps({"ratios": ratios}))


if __name__ == "__main__":
    main()
