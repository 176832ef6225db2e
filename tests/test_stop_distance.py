"""The bound on the flange's motion after the safe mode takes over (agonist.design.stop_distance),
against real runs on the LWR 4+ without its own gravity compensation: a stop held on the measured
state and a frozen state released to the brakes stay within their bounds and do not sag."""

import numpy as np
import pytest

import agonist as ag
from agonist import sim
from agonist.design import stop_bound

RATE = 1000.0
Q0 = np.array([0.1, 0.6, -0.2, -1.2, 0.3, 0.7, 0.0])
AMPLITUDE, FREQUENCY = 0.3, 1.0  # [rad], [rad/s] of the joint sinusoid the arm follows
FAULT_S, DURATION = 0.8, 3.0


def reference(t):
    """q_ref(t), dq_ref(t), ddq_ref(t) [rad, rad/s, rad/s^2] on joints 1, 2 and 4."""
    shape = np.array([0.0, 1.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    return (Q0 + shape * AMPLITUDE * np.sin(FREQUENCY * t), shape * AMPLITUDE * FREQUENCY * np.cos(FREQUENCY * t),
            -shape * AMPLITUDE * FREQUENCY**2 * np.sin(FREQUENCY * t))


def run(fault: str):
    """The arm on its sinusoid under a stiff joint impedance with the model's g(q), the output stage
    in front of an interface without gravity compensation, and the fault at FAULT_S."""
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    law = ag.LinearImpedance(np.full(7, 400.0), np.full(7, 20.0))
    joints = ag.JointTask(robot, law, target=Q0)
    stage = ag.OutputStage(rate_hz=RATE, interface_compensates_gravity=False, hold_time=0.5, settle_time=0.5)
    controller = ag.Controller(ag.Superposition([joints], gravity_compensation=True), output_stage=stage)
    world = sim.World(ag.models.path("kuka_lwr4"))
    sensors = sim.SensorModel(frozen_from=round(FAULT_S * RATE) if fault == "frozen" else None)
    events = [(FAULT_S, controller.stop)] if fault == "stop" else []

    def follow(k, t):
        q, dq, _ = reference(t)
        joints.set_target(q, dq)

    trace = sim.simulate(world, controller, RATE, DURATION, reference(0.0)[0], reference(0.0)[1], sensors=sensors,
                         events=events, before_tick=follow)
    built = stage.build(robot)
    q, dq, ddq = reference(FAULT_S)
    bound = stop_bound(robot, built, "flange", q, dq, ddq, built.stale_ticks / RATE if fault == "frozen" else 0.0,
                       released=fault == "frozen")
    return trace, controller, bound


def flange_path(trace):
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    positions = []
    for q in trace["q"]:
        robot.update(q)
        positions.append(robot.frame_placement("flange").translation)
    return np.array(positions)


@pytest.mark.parametrize("fault", ["stop", "frozen"])
def test_the_flange_stays_within_its_bound_and_does_not_sag(fault):
    trace, controller, bound = run(fault)
    positions = flange_path(trace)
    k = round(FAULT_S * RATE)
    motion = np.linalg.norm(positions[k:] - positions[k], axis=1)
    assert bound.released is (fault == "frozen")
    assert bound.speed_m_per_s > 0.05, "the arm was moving at the fault"
    assert 0.2 * bound.bound_m < motion.max() <= bound.bound_m, "within the bound, and the bound is not vacuous"
    last = round((DURATION - 0.5) * RATE)
    assert np.linalg.norm(positions[-1] - positions[last]) < 1e-3, "no sag once held (or braked)"
    reason = ag.FaultReason.stop_requested if fault == "stop" else ag.FaultReason.stale_state
    assert controller.fault_reason == reason
    phase = ag.SafePhase.settled if fault == "stop" else ag.SafePhase.released
    assert controller.safe_phase == phase


def test_a_hold_without_a_spring_on_a_joint_has_no_bound():
    robot = ag.Robot.from_mjcf(ag.models.path("kuka_lwr4"))
    stage = ag.OutputStage(rate_hz=RATE, hold_stiffness=[100.0, 100.0, 0.0, 100.0, 100.0, 100.0, 100.0]).build(robot)
    q, dq, ddq = reference(FAULT_S)
    with pytest.raises(ag.ConfigError, match="hold_stiffness > 0 on every joint"):
        stop_bound(robot, stage, "flange", q, dq, ddq, 0.0, released=False)
    assert stop_bound(robot, stage, "flange", q, dq, ddq, 0.01, released=True).bound_m > 0.0, "the brakes need none"
