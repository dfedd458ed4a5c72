"""Wrappers: safety-gymnasium's six-tuple step API."""

from __future__ import annotations

import gymnasium as gym


class SafetyGymnasiumWrapper(gym.Wrapper):
    """Return safety-gymnasium's ``(obs, reward, cost, terminated, truncated, info)`` from step.

    The cost is ``info["cost"]``: 1.0 in a step whose peak tension/strength ratio reaches the
    environment's ``cost_threshold`` (default 0.8), else 0.0.
    """

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, float(info["cost"]), terminated, truncated, info
