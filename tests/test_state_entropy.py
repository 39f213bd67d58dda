"""PEBBLE's pre-training: a k-NN state-entropy reward sampled from the replay buffer."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import SAC

from custom_behaviors.training.state_entropy import (
    EntropyReplayBuffer,
    knn_state_entropy,
    reset_critic,
)


def test_the_intrinsic_reward_grows_with_the_distance_to_the_kth_neighbour() -> None:
    reference = torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    states = torch.tensor([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    # k = 2: the second nearest of the reference points.  (0, 0): 1; (3, 0): 3 (to (0, 0));
    # (10, 0): 10.
    np.testing.assert_allclose(knn_state_entropy(states, reference, k=2).numpy(), [1.0, 3.0, 10.0])
    far = knn_state_entropy(torch.tensor([[x, 0.0] for x in range(1, 8)]), reference, k=3)
    assert bool((far.diff() > 0).all())


def test_the_buffer_samples_entropy_only_while_pretraining() -> None:
    space = gym.spaces.Box(-10, 10, (2,), np.float32)
    buffer = EntropyReplayBuffer(100, space, gym.spaces.Box(-1, 1, (1,), np.float32), "cpu")
    for x in range(20):
        state = np.array([[float(x), 0.0]], np.float32)
        buffer.add(state, state, np.zeros((1, 1)), np.array([7.0]), np.array([False]), [{}])
    assert bool((buffer.sample(8).rewards == 7.0).all())  # stored rewards when off
    buffer.intrinsic = True
    np.random.seed(0)
    batch = buffer.sample(64)
    distance = knn_state_entropy(
        batch.next_observations, torch.tensor(buffer.next_observations[:20, 0])
    )
    expected = distance / buffer.entropy_stats.std
    np.testing.assert_allclose(batch.rewards.squeeze(1).numpy(), expected.numpy(), rtol=1e-5)


def test_reset_critic_gives_fresh_weights_and_a_matching_target() -> None:
    agent = SAC("MlpPolicy", "Pendulum-v1", policy_kwargs={"net_arch": [16, 16]}, seed=0)
    with torch.no_grad():  # as if trained: the critic away from its target
        for p in agent.critic.parameters():
            p.add_(0.5)
    agent.critic.optimizer.state[next(agent.critic.parameters())] = {"step": torch.tensor(3.0)}
    before = [p.detach().clone() for p in agent.critic.parameters()]
    actor = [p.detach().clone() for p in agent.actor.parameters()]
    reset_critic(agent)
    after = list(agent.critic.parameters())
    assert all(not torch.equal(b, a) for b, a in zip(before, after))
    for p, q in zip(agent.critic.parameters(), agent.critic_target.parameters()):
        assert torch.equal(p, q)
    assert all(torch.equal(a, p) for a, p in zip(actor, agent.actor.parameters()))
    assert len(agent.critic.optimizer.state) == 0
