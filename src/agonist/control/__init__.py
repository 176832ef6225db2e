"""The control layer: tasks on frames or joints, compositions into joint torques, and the
per-tick root controller, all nodes of the C++ control tree."""

from agonist.control.compositions import (
    WEIGHTINGS,
    CartesianImpedance,
    GravityCompensation,
    Hierarchy,
    NullspaceProjection,
    Superposition,
    critical_damping,
    effective_masses,
)
from agonist.control.controller import Controller
from agonist.control.force import ForceFeedback
from agonist.control.joint_limits import JointLimitBarrier
from agonist.control.output_stage import OutputStage
from agonist.control.tasks import FRAME_AXES, FrameTask, JointTask, Task
from agonist.control.zones import ZoneBarrier
from agonist.design.gain_design import GainDesign, design_gains

__all__ = ["CartesianImpedance", "Controller", "FRAME_AXES", "ForceFeedback", "FrameTask", "GainDesign",
           "GravityCompensation", "Hierarchy", "JointLimitBarrier", "JointTask", "NullspaceProjection", "OutputStage",
           "Superposition", "Task", "WEIGHTINGS", "ZoneBarrier", "critical_damping", "design_gains", "effective_masses"]
