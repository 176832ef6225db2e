"""The design layer: what sizes a controller for a robot and a loop once, at setup (the tick itself
stays model-free). Today it holds the rate bound; the sampled-data law and the gain design join it."""

from agonist.design.rate_bound import RateBound, force_rate_demand, joint_rate_demand, size_for_rate

__all__ = ["RateBound", "force_rate_demand", "joint_rate_demand", "size_for_rate"]
