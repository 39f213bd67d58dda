"""PEBBLE's unsupervised pre-training: SAC on a k-NN state-entropy reward, then a fresh critic.

Before its first query PEBBLE trains the agent to visit states unlike those it has seen: the
intrinsic reward of a state is its distance to its k-th nearest neighbour among the states in
the replay buffer (a particle estimate of state entropy, Liu and Abbeel 2021), divided by a
running standard deviation of those rewards (B-Pref's code; k = 5). The reward is computed when
SAC samples a batch, against the buffer as it is then, so it falls as a region fills up. When
pre-training ends the critic is reinitialised: its values are of the intrinsic reward.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from torch import nn

from custom_behaviors.training.replay_checkpoint import filled_rows

KNN_K = 5  # B-Pref: compute_state_entropy(..., k=5)
MAX_REFERENCE = 10_000  # states the neighbours are searched among: a random subset beyond this


def knn_state_entropy(
    states: torch.Tensor, reference: torch.Tensor, k: int = KNN_K
) -> torch.Tensor:
    """(B,) distance of each state (B, dim) to its k-th nearest neighbour in `reference`
    (N, dim). A state that is itself in `reference` is its own nearest (distance 0), as in
    B-Pref, so k-th counts it."""
    distances = torch.cdist(states, reference)
    k = min(k, reference.shape[0])
    return distances.kthvalue(k, dim=1).values


class RunningStd:
    """Running mean and variance over batches (Chan et al.'s parallel update)."""

    def __init__(self) -> None:
        self.count, self.mean, self.var = 1e-4, 0.0, 1.0

    def update(self, values: np.ndarray) -> None:
        batch_count, batch_mean, batch_var = values.size, float(values.mean()), float(values.var())
        total = self.count + batch_count
        delta = batch_mean - self.mean
        self.mean += delta * batch_count / total
        self.var = (
            self.var * self.count
            + batch_var * batch_count
            + delta**2 * self.count * batch_count / total
        ) / total
        self.count = total

    @property
    def std(self) -> float:
        return float(np.sqrt(self.var)) + 1e-8


class EntropyReplayBuffer(ReplayBuffer):
    """SB3's replay buffer; while `intrinsic` is on, a sampled batch's rewards are the k-NN
    state entropy of its next states (the state each action reached, as every reward here)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.intrinsic = False  # set by the trainer at each step: on during pre-training
        self.entropy_stats = RunningStd()

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        samples = super()._get_samples(batch_inds, env)
        if not self.intrinsic:
            return samples
        count = filled_rows(self)
        rows = np.arange(count)
        if count > MAX_REFERENCE:
            rows = np.random.choice(count, MAX_REFERENCE, replace=False)  # SB3's own generator
        reference = self.to_torch(self.next_observations[rows, 0])
        entropy = knn_state_entropy(samples.next_observations, reference)
        self.entropy_stats.update(entropy.cpu().numpy())
        rewards = (entropy / self.entropy_stats.std).reshape(-1, 1)
        return samples._replace(rewards=rewards.to(samples.rewards.dtype))


def reset_critic(agent: OffPolicyAlgorithm) -> None:
    """Fresh critic weights, its target a copy, its optimiser state cleared (PEBBLE resets the
    critic after pre-training; the actor keeps its exploring behaviour)."""
    critic, target = agent.policy.critic, agent.policy.critic_target
    for module in critic.modules():
        if isinstance(module, nn.Linear):
            module.reset_parameters()
    target.load_state_dict(critic.state_dict())
    critic.optimizer.state.clear()
