"""The design layer: what sizes a controller for a robot and a loop once, at setup (the tick itself
stays model-free): m_eff and a_loop (``dynamics``, their one home), the rate bound
(``rate_bound``), the sampled-data law (``sampled_data``), the gain design (``gain_design``; also
``agonist.design_gains``), what an arm can track (``tracking``) and how far it moves after the safe
mode takes over (``stop_distance``)."""

from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, size_for_rate
from agonist.design.stop_distance import StopBound, stop_bound

__all__ = ["RateBound", "StopBound", "force_rate_demand", "joint_rate_demand", "size_for_rate", "stop_bound"]
