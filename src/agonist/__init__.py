"""agonist: passive, composable impedance control of torque-controlled redundant robots.

Layers, each importing only those below it: the C++ core (force profiles, the fractal impedance
controller, linear impedance, pose errors, composition; ``agonist._core``), the model
(:class:`Robot`, Pinocchio C++), the control layer (tasks and compositions, a tree ticked in
C++), planning (:mod:`agonist.planning`: reference trajectories, postural optimisation) and the
simulation (:mod:`agonist.sim`: MuJoCo worlds, sensors, the fixed-rate loop, traces in memory).
They need NumPy, Pinocchio and MuJoCo only; the reproduction app (``agonist.app``, the
analysis, the sweeps and the ``agonist`` command) comes with ``pip install "agonist[experiments]"``.
"""

import sys as _sys
from importlib import metadata as _metadata

import agonist._build_info as _build_info


def _check_pinocchio() -> None:
    """The extension links the Pinocchio libraries of the `pin` wheel it was built against."""
    try:
        installed = _metadata.version("pin")
    except _metadata.PackageNotFoundError:
        return
    if installed != _build_info.PINOCCHIO_VERSION:
        raise ImportError(f"agonist was built against Pinocchio {_build_info.PINOCCHIO_VERSION} but pin {installed} "
                          f"is installed: reinstall agonist (pip install --force-reinstall agonist) or install "
                          f"pin=={_build_info.PINOCCHIO_VERSION}")


_check_pinocchio()

from agonist import _moved, control, planning, sim
from agonist._core import (
    Admittance,
    Band,
    Bands,
    ConvergenceRule,
    DampedNullspaceProjector,
    FaultReason,
    FicOptions,
    ForceObserver,
    FractalImpedance,
    HapticExploration,
    Linear,
    LinearImpedance,
    NullspaceProjector,
    OrientationError,
    Profile,
    RestPhase,
    RobotModel,
    SafePhase,
    Sigmoid,
    SuccessiveProjector,
    Weighting,
    Widening,
    __version__,
    euler_xyz,
    linear_region_slope,
    loop_gain,
    max_axis_slope,
    max_convergence_stiffness,
    orientation_error,
    pose_error,
    rotation_log,
    widen_for_sampling,
    wrap_angle,
)
from agonist.arm import ArmDescription, Robot, describe_arm, models
from agonist.control import *  # noqa: F403 (the control layer's names are its __all__)
from agonist.errors import AgonistError, ConfigError, RobotError, SweepPointError, UnreachableTargetError

_sys.modules.setdefault("agonist.models", models)  # ``agonist.models`` stays the packaged models' name
_moved.install()  # the import paths before 0.2 (agonist.experiments, agonist.cli, agonist.robot, ...), deprecated

__all__ = [
    "Admittance",
    "AgonistError",
    "ArmDescription",
    "Band",
    "Bands",
    "describe_arm",
    "ConfigError",
    "ConvergenceRule",
    "DampedNullspaceProjector",
    "FaultReason",
    "SafePhase",
    "FicOptions",
    "ForceObserver",
    "OrientationError",
    "RestPhase",
    "RobotModel",
    "Weighting",
    "FractalImpedance",
    "HapticExploration",
    "Linear",
    "LinearImpedance",
    "NullspaceProjector",
    "Profile",
    "Robot",
    "RobotError",
    "Sigmoid",
    "SuccessiveProjector",
    "SweepPointError",
    "UnreachableTargetError",
    "Widening",
    "__version__",
    "euler_xyz",
    "linear_region_slope",
    "loop_gain",
    "max_axis_slope",
    "max_convergence_stiffness",
    "models",
    "orientation_error",
    "planning",
    "pose_error",
    "rotation_log",
    "sim",
    "widen_for_sampling",
    "wrap_angle",
]
__all__ += control.__all__
