"""The design layer: what sizes a controller for a robot and a loop once, at setup (the tick itself
stays model-free): m_eff and a_loop (``dynamics``, their one home), the rate bound and what an arm
can track. The sampled-data law and the gain design (today in ``agonist.control``) join it."""

from agonist.design.dynamics import effective_masses, loop_gain
from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, size_for_rate

__all__ = ["RateBound", "effective_masses", "force_rate_demand", "joint_rate_demand", "loop_gain", "size_for_rate"]
