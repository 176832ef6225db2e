"""The design layer: what sizes a controller for a robot and a loop once, at setup (the tick itself
stays model-free): m_eff and a_loop (``dynamics``, their one home), the rate bound
(``rate_bound``), the sampled-data law (``sampled_data``), the gain design (``gain_design``; also
``agonist.design_gains``) and what an arm can track (``tracking``)."""

from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, size_for_rate

__all__ = ["RateBound", "force_rate_demand", "joint_rate_demand", "size_for_rate"]
