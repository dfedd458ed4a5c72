"""Baseline agents for tether_gym: rule-based winch controllers and trained SB3 policies.

    >>> import agents
    >>> agents.list_agents()
    >>> agent = agents.make_agent("tension-limited", task="retrieve")
    >>> policy = agents.load_policy("ppo-deploy")   # acts on raw observations

Every agent has ``name``, ``reset(seed=None)`` and ``act(observation) -> action`` (float32
``[winch, vent]`` in [-1, 1]^2). ``agents.evaluation`` runs the fixed seed suites; training is
``agents.training`` (``scripts/train.py``).
"""

from agents.base import Agent
from agents.policy import PolicyAgent, load_policy, shipped_policies
from agents.registry import list_agents, make_agent
from agents.rule_based import ConstantRate, RandomAgent, TensionLimited

__all__ = [
    "Agent",
    "ConstantRate",
    "PolicyAgent",
    "RandomAgent",
    "TensionLimited",
    "list_agents",
    "load_policy",
    "make_agent",
    "shipped_policies",
]
