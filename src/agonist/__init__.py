"""agonist: passive, composable impedance control of torque-controlled redundant robots.

Layers, each importing only those below it: the C++ core (force profiles, the fractal impedance
controller, linear impedance, pose errors, composition; ``agonist._core``), the model
(:class:`Robot`, Pinocchio), and the control layer (tasks and compositions).
"""

from agonist._core import (
    ConfigError,
    FractalImpedance,
    HapticExploration,
    Linear,
    LinearImpedance,
    NullspaceProjector,
    Profile,
    Sigmoid,
    SuccessiveProjector,
    __version__,
    Widening,
    euler_xyz,
    loop_gain,
    max_axis_slope,
    max_convergence_stiffness,
    orientation_error,
    pose_error,
    rotation_log,
    widen_for_sampling,
    wrap_angle,
)
from agonist import models
from agonist.robot import Robot
from agonist.control import ForceFeedback, FrameTask, Hierarchy, JointTask, NullspaceProjection, Superposition

__all__ = [
    "ConfigError",
    "ForceFeedback",
    "FractalImpedance",
    "FrameTask",
    "HapticExploration",
    "Hierarchy",
    "JointTask",
    "Linear",
    "LinearImpedance",
    "NullspaceProjection",
    "NullspaceProjector",
    "Profile",
    "Robot",
    "Sigmoid",
    "SuccessiveProjector",
    "Superposition",
    "Widening",
    "__version__",
    "euler_xyz",
    "loop_gain",
    "max_axis_slope",
    "max_convergence_stiffness",
    "models",
    "orientation_error",
    "pose_error",
    "rotation_log",
    "widen_for_sampling",
    "wrap_angle",
]
