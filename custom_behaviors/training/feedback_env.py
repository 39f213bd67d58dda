"""The env as the agent sees it in training: its reward replaced, its episodes kept for scoring."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.training.rewards import StepReward


class FeedbackEnv(gym.Wrapper):
    """Replaces the reward with `reward` and hands every finished episode to `finished`."""

    def __init__(self, env: gym.Env, reward: StepReward) -> None:
        super().__init__(env)
        self.reward = reward
        self.finished: list[EpisodeRecord] = []
        self._observations: list[np.ndarray] = []
        self._actions: list[np.ndarray] = []
        self._infos: list[dict[str, Any]] = []
        # The env's generator as the last unseeded reset began: a checkpoint comes after that
        # reset has drawn the next layout, and a resumed run must draw it again (exact_resume).
        self.rng_before_reset: dict[str, Any] | None = None

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        self._observations, self._actions, self._infos = [], [], []
        if kwargs.get("seed") is None:  # a seeded reset does not depend on the state before it
            self.rng_before_reset = dict(self.env.unwrapped.np_random.bit_generator.state)
        return self.env.reset(**kwargs)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        observation, env_reward, terminated, truncated, info = self.env.step(action)
        action = np.asarray(action, dtype=np.float32)
        reward = self.reward(observation, action, info, float(env_reward))
        self._observations.append(observation)
        self._actions.append(action)
        self._infos.append(info)
        if terminated or truncated:
            self.finished.append(
                EpisodeRecord.from_steps(self._observations, self._actions, self._infos)
            )
        return observation, reward, terminated, truncated, info

    def pop_finished(self) -> list[EpisodeRecord]:
        episodes, self.finished = self.finished, []
        return episodes
