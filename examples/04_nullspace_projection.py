"""Rung 4: nullspace projection, at one posture. Two tasks on the KUKA LWR 4+ disagree: the end
effector is pulled 2 cm along x [m] by an FIC, and a posture task (a joint-space linear
impedance, paper 002 eq. 14) pulls joint 1 by 0.3 rad [rad]. Superposed (rung 3), the posture
torque tau_2 [N m] also pushes the end effector. Projected into the end effector's nullspace,

    tau = tau_1 + N tau_2,   N = I - J^T (J#)^T,   J# = W^-1 J^T (J W^-1 J^T)^-1   (paper 002)

the posture task keeps only what the end effector does not feel, in the sense the weighting W
chooses: with W = I the posture torque exerts no force at the end effector (f = (J J^T)^-1 J tau,
the force [N] whose J^T f best matches tau); with W = M(q), the mass matrix, it causes no
acceleration of the end effector (a = J M^-1 tau [m/s^2], from rest). This prints both for the
posture part tau - tau_1 of each composition. No simulation: one tick at q0 with dq = 0.
04_nullspace_projection.cpp is the same program in C++ and prints the same lines."""

import numpy as np

import agonist as ag

Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])  # the posture [rad]
EE_STEP = np.array([0.02, 0.0, 0.0])  # the end effector's target, from where it is [m]
POSTURE_STEP = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # the posture task's target, from q0 [rad]

robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
robot.update(Q0)
ee_target = robot.frame_position("flange") + EE_STEP


def end_effector():
    """The primary task: the flange's position, an FIC (K_0 [N/m], x_0 [m], x_b [m], F_max [N])."""
    task = ag.FrameTask(robot, "flange", ag.FractalImpedance.position(ag.Sigmoid(2000.0, 0.01, 0.012, 60.0),
                                                                      damping=20.0))
    task.set_target(ee_target)
    return task


def posture():
    """The secondary task: every joint towards q0 + POSTURE_STEP, K = 50 N m/rad, B = 5 N m s/rad."""
    return ag.JointTask(robot, ag.LinearImpedance(stiffness=[50.0] * 7, damping=[5.0] * 7), target=Q0 + POSTURE_STEP)


compositions = {
    "end effector alone": ag.Superposition([end_effector()]),
    "superposition": ag.Superposition([end_effector(), posture()]),
    "projection, W = I": ag.NullspaceProjection(end_effector(), posture(), weighting="identity"),
    "projection, W = M(q)": ag.NullspaceProjection(end_effector(), posture(), weighting="mass"),
}
torques = {name: composition.torque(Q0, np.zeros(7)) for name, composition in compositions.items()}
jacobian = robot.frame_jacobian("flange")[:3]  # translation rows [m/rad]
mass = robot.mass_matrix()  # M(q0) [kg m^2]
tau_1 = torques["end effector alone"]
print(f"{'composition':<22} {'|tau| [N m]':>12} {'|tau - tau_1|':>14} {'force [N]':>10} {'accel [m/s^2]':>14}")
for name, tau in torques.items():
    posture_part = tau - tau_1
    force = np.linalg.solve(jacobian @ jacobian.T, jacobian @ posture_part)
    acceleration = jacobian @ np.linalg.solve(mass, posture_part)
    print(f"{name:<22} {np.linalg.norm(tau):12.4f} {np.linalg.norm(posture_part):14.4f} "
          f"{np.linalg.norm(force):10.4f} {np.linalg.norm(acceleration):14.4f}")
