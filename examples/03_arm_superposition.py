"""Rung 3: an arm with two FIC tasks superposed, simulated in MuJoCo. The KUKA LWR 4+ (7 joints,
bundled MJCF model) starts at rest; its end effector ("flange") is sent 5 cm sideways and 3 cm
down [m] while its orientation is held, and its elbow ("link4") is held where it starts. Each
task is an FIC on its frame (h = FIC(x_d - x), a wrench [N, N m]) mapped to joint torques by its
Jacobian, and the torques are summed (superposition, paper 000 eq. 8):

    tau = J_ee^T h_ee + J_elbow^T h_elbow

The arm compensates its own gravity, as KUKA's and Franka's torque interfaces do. The loop runs
at 1 kHz [Hz]: read q [rad] and dq [rad/s], compute tau [N m], hold it over the physics steps of
one tick. Every 100 ms it prints the true errors (MuJoCo's kinematics, not the controller's
model) [mm] and the largest joint torque [N m]. The two tasks compete (the elbow has to move for
the hand to reach its target), so both settle a few millimetres off, where their torques
balance. 03_arm_superposition.cpp is the same program in C++ and prints the same lines."""

import mujoco
import numpy as np

import agonist as ag
from agonist import sim

RATE, DURATION = 1000.0, 1.5  # control rate [Hz], simulated time [s]
Q0 = np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0])  # start posture [rad]
STEP = np.array([0.0, 0.05, -0.03])  # the end effector's target, from where it starts [m]

path = ag.models.path("kuka_lwr4")
robot = ag.Robot.from_mjcf(path)  # the controller's model (Pinocchio)
world = sim.World(path, robot_gravity_compensation=True)  # the simulated truth (MuJoCo)

# End effector: 6 axes (x, y, z [m], then rotation [rad]); elbow: 3 (position only). A Sigmoid
# is (stiffness K_0, linear_limit x_0, saturation x_b, max_force F_max), as in rung 1.
ee = ag.FrameTask(robot, "flange", ag.FractalImpedance.pose(
    translation=ag.Sigmoid(2000.0, 0.01, 0.012, 60.0),  # N/m, m, m, N
    rotation=ag.Sigmoid(60.0, 0.1, 0.6, 20.0),  # N m/rad, rad, rad, N m
    damping=[20.0] * 3 + [2.0] * 3))  # D [N s/m] and [N m s/rad]
elbow = ag.FrameTask(robot, "link4", ag.FractalImpedance.position(ag.Sigmoid(1000.0, 0.02, 0.022, 30.0), damping=10.0))
controller = ag.Superposition([ee, elbow])

# The targets, from the model at the start posture.
robot.update(Q0)
ee_target = robot.frame_position("flange") + STEP
elbow_target = robot.frame_position("link4")
ee.set_target(ee_target, robot.frame_rotation("flange"))
elbow.set_target(elbow_target)

world.reset(Q0)
steps = sim.physics_steps_per_tick(RATE, world.timestep)
print(f"{'t [s]':>6} {'end effector error x y z [mm]':>30} {'elbow error x y z [mm]':>27} {'max |tau| [N m]':>16}")
for k in range(int(RATE * DURATION) + 1):
    q, dq = world.data.qpos.copy(), world.data.qvel.copy()  # the sensors: ideal here
    tau = controller.torque(q, dq)
    if k % 100 == 0:
        ee_error = (ee_target - world.frame_poses("flange", q)[0][0]) * 1e3
        elbow_error = (elbow_target - world.frame_poses("elbow", q)[0][0]) * 1e3
        print(f"{k / RATE:6.2f} {ee_error[0]:10.3f}{ee_error[1]:10.3f}{ee_error[2]:10.3f} "
              f"{elbow_error[0]:9.3f}{elbow_error[1]:9.3f}{elbow_error[2]:9.3f} {np.abs(tau).max():16.3f}")
    world.data.ctrl[:] = tau
    for _ in range(steps):
        mujoco.mj_step(world.model, world.data)
