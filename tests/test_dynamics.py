"""m_eff and a_loop (agonist.design.dynamics) on the LWR 4+'s model: m_eff is the mass a force
along a row accelerates (f = m_eff a for the arm's response J M^-1 J^T f along that row), a_loop of
one row's stiffness k is k T^2 / m_eff (the rank-one case), and a stack of postures gives the
per-posture values."""

import numpy as np

from agonist import Robot, models
from agonist.design.dynamics import effective_masses, superimposed_loop_gain

rng = np.random.default_rng(3)
ROBOT = Robot.load(models.path("kuka_lwr4"))


def _posture():
    return ROBOT.lower_limits + (ROBOT.upper_limits - ROBOT.lower_limits) * rng.uniform(0.2, 0.8, ROBOT.nq)


def test_effective_mass_is_what_a_force_along_the_row_accelerates():
    for _ in range(5):
        ROBOT.update(_posture())
        jacobian, mass = ROBOT.frame_jacobian("flange")[:3], ROBOT.mass_matrix()
        masses = effective_masses(jacobian, mass)
        for row in range(3):
            force = 7.0  # [N] along the row
            acceleration = jacobian[row] @ np.linalg.solve(mass, jacobian[row] * force)
            assert np.isclose(force / acceleration, masses[row], rtol=1e-10)


def test_the_loop_gain_of_one_row_is_k_t_squared_over_its_effective_mass():
    period, stiffness = 1e-3, 5000.0
    ROBOT.update(_posture())
    row, mass = ROBOT.frame_jacobian("flange")[1:2], ROBOT.mass_matrix()
    expected = stiffness * period**2 / effective_masses(row, mass)[0]
    assert np.isclose(superimposed_loop_gain(stiffness * row.T @ row, mass, period), expected, rtol=1e-9)


def test_a_stack_of_postures_gives_each_postures_values():
    jacobians, masses = [], []
    for _ in range(4):
        ROBOT.update(_posture())
        jacobians.append(ROBOT.frame_jacobian("flange"))
        masses.append(ROBOT.mass_matrix())
    stacked = effective_masses(np.array(jacobians), np.array(masses))
    assert stacked.shape == (4, 6)
    for k in range(4):
        np.testing.assert_allclose(stacked[k], effective_masses(jacobians[k], masses[k]), rtol=1e-12)
    stiffness = np.array([jacobian.T @ jacobian * 100.0 for jacobian in jacobians])
    each = [superimposed_loop_gain(s, m, 1e-3) for s, m in zip(stiffness, masses)]
    assert superimposed_loop_gain(stiffness, np.array(masses), 1e-3) == max(each)
