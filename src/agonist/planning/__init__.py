"""The planning layer (paper 000 sec. 2.6): reference trajectories of the end-effector and the postural
optimisation that turns them into a joint reference q_ref(t), from which every task's reference
follows by forward kinematics.

Imports only the model (:class:`agonist.Robot`) and the core's errors.
"""

from agonist.planning.posture import (
    LWR4_FIGURE_EIGHT_POSTURE,
    LWR4_FIGURE_EIGHT_ROTATION,
    PosturalOptimizer,
    PostureTrack,
    TaskReference,
    task_references,
)
from agonist.planning.trajectories import Circle, Cosine, FigureEight, Hold, Line, Trajectory

__all__ = [
    "Circle",
    "Cosine",
    "FigureEight",
    "Hold",
    "LWR4_FIGURE_EIGHT_POSTURE",
    "LWR4_FIGURE_EIGHT_ROTATION",
    "Line",
    "PosturalOptimizer",
    "PostureTrack",
    "TaskReference",
    "Trajectory",
    "task_references",
]
