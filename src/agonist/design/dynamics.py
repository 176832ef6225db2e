"""The two quantities of the arm's dynamics that the sizing rests on, each computed here only:

- m_eff = 1 / diag(J M^-1 J^T), the mass [kg] or inertia [kg m^2] a task row moves (paper 000's
  Fig. 3 reasoning: a force along a row accelerates the arm as this mass would);
- a_loop = lambda_max(M^-1 sum_i J_i^T K_i J_i) T^2, the discrete loop gain of stiffnesses K_i on
  rows J_i sampled at period T [s]: the superimposed axes' gain, which must stay below the bound
  of one axis (docs/theory.md, "The sampled-data law").

Both take arrays (one posture, or a stack of them) and know nothing of tasks or robots. (The
core's ``loop_gain(k, T, m)`` is the one-axis case of the second: k T^2 / m; the task-level
``agonist.control.effective_masses(task, postures)`` is the first over a task's postures.)"""

from __future__ import annotations

import numpy as np


def effective_masses(jacobian: np.ndarray, mass_matrix: np.ndarray) -> np.ndarray:
    """m_eff = 1 / diag(J M^-1 J^T) of each row of ``jacobian`` (rows x n, or P x rows x n) with
    ``mass_matrix`` M (n x n, or P x n x n) [kg or kg m^2]: rows, or P x rows."""
    jacobian, mass_matrix = np.asarray(jacobian, dtype=float), np.asarray(mass_matrix, dtype=float)
    inverse = np.linalg.inv(mass_matrix)
    return 1.0 / np.einsum("...ij,...jk,...ik->...i", jacobian, inverse, jacobian)


def superimposed_loop_gain(stiffness, mass_matrix, period: float) -> float:
    """a_loop = lambda_max(M^-1 K_q) T^2 for the joint-space stiffness K_q = sum_i J_i^T K_i J_i
    [N m/rad] (n x n, or P x n x n: the largest over the postures) and M (the same shape), at
    period T [s]."""
    stiffness, mass_matrix = np.asarray(stiffness, dtype=float), np.asarray(mass_matrix, dtype=float)
    eigenvalues = np.linalg.eigvals(np.linalg.solve(mass_matrix, stiffness))
    return float(np.max(eigenvalues.real)) * period**2
