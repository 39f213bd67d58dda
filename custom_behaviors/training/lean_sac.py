"""SB3's SAC with the same update and less overhead around it (issue 11, part 2).

`LeanSAC.train` does what `stable_baselines3.SAC.train` does, step for step and in the same
order (the same replay samples, the same random draws, the same losses and optimiser steps), so
a run gives the same parameters as SB3's SAC from the same seed (tests/test_lean_sac.py). What
it leaves out is work whose result SAC throws away or that only costs interpreter time:

- the actor's backward pass stops at the critic's input: SB3 also computes the critic's weight
  gradients there, which the next critic step zeroes unread;
- the action distribution is sampled with plain tensor ops instead of a fresh
  `torch.distributions.Normal` (and its argument checks) on every forward pass;
- losses are read with one `.item()` per `train` call, not four per gradient step;
- the target networks' Polyak average is two `torch._foreach_*` calls, not a loop over tensors;
- acting in the env skips `predict`'s input checks and mode switches (collect_rollouts already
  put the policy in eval mode).

`update_precision = "bf16"` (`--sac-precision`) runs the gradient steps under bf16 autocast:
the one thing here that changes results, so it is off unless asked for.

Measured in benchmarks/sac_speed.py. Checkpoints are SB3 SAC checkpoints: either class loads
the other's.
"""

from __future__ import annotations

import math

import numpy as np
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.noise import ActionNoise
from torch.nn import functional as F

from custom_behaviors.precision import Precision, training_precision

# torch.distributions.Normal.log_prob's constant, computed as it does.
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))


class LeanSAC(SAC):
    """stable_baselines3.SAC with a leaner `train` and action sampling; same results."""

    # An attribute, not a constructor argument, so that SB3's load() and either class's
    # checkpoints keep working; `make_agent` and `load_agent` set it from the run's config.
    update_precision: Precision = "fp32"

    def _actor_sample(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Tanh-squashed Gaussian action and its log-probability (B, 1), as SB3's
        `Actor.action_log_prob` computes them, op for op (bitwise the same values)."""
        mean, log_std, _ = self.actor.get_action_dist_params(obs)
        # DiagGaussianDistribution: std = ones_like(mean) * exp(log_std); Normal.rsample.
        std = th.ones_like(mean) * log_std.exp()
        gaussian = mean + th.empty_like(mean).normal_() * std
        action = th.tanh(gaussian)
        # Normal.log_prob, summed over action dims, then the tanh correction (SB3's epsilon).
        log_prob = -((gaussian - mean) ** 2) / (2 * std**2) - std.log() - _LOG_SQRT_2PI
        log_prob = log_prob.sum(dim=1)
        log_prob -= th.sum(th.log(1 - action**2 + self.actor.action_dist.epsilon), dim=1)
        return action, log_prob.reshape(-1, 1)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        with training_precision(self.update_precision):
            if self.use_sde:  # gSDE draws its noise differently: leave it to SB3
                super().train(gradient_steps, batch_size)
            else:
                self._lean_train(gradient_steps, batch_size)

    def _lean_train(self, gradient_steps: int, batch_size: int) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)

        actor_params = list(self.actor.parameters())
        critic_params = list(self.critic.parameters())
        target_params = list(self.critic_target.parameters())
        losses: list[list[th.Tensor]] = []  # per step: ent_coef, critic, actor[, ent_coef loss]
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            actions_pi, log_prob = self._actor_sample(data.observations)

            step_losses = []
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                # Detached: the temperature must not move with the other losses
                # (rail-berkeley/softlearning#60).
                ent_coef = th.exp(self.log_ent_coef.detach())
                ent_coef_loss = -(
                    self.log_ent_coef * (log_prob + self.target_entropy).detach()
                ).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
                step_losses.append(ent_coef_loss.detach())
            else:
                ent_coef = self.ent_coef_tensor

            with th.no_grad():
                next_actions, next_log_prob = self._actor_sample(data.next_observations)
                next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
                next_q = next_q - ent_coef * next_log_prob
                target_q = data.rewards + (1 - data.dones) * discounts * next_q

            current_q = self.critic(data.observations, data.actions)
            critic_loss = 0.5 * sum(F.mse_loss(q, target_q) for q in current_q)
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()

            q_pi = th.cat(self.critic(data.observations, actions_pi), dim=1)
            min_q_pi, _ = th.min(q_pi, dim=1, keepdim=True)
            actor_loss = (ent_coef * log_prob - min_q_pi).mean()
            self.actor.optimizer.zero_grad()
            # Only the actor's gradients: SB3 also fills the critic's, which are never used.
            actor_loss.backward(inputs=actor_params)
            self.actor.optimizer.step()

            if gradient_step % self.target_update_interval == 0:
                # SB3's polyak_update, the same two ops per tensor, in two calls.
                with th.no_grad():
                    th._foreach_mul_(target_params, 1 - self.tau)
                    th._foreach_add_(target_params, critic_params, alpha=self.tau)
                    for stat, target_stat in zip(
                        self.batch_norm_stats, self.batch_norm_stats_target, strict=True
                    ):
                        target_stat.copy_(stat)
            losses.append(
                [
                    ent_coef.detach().reshape(()),
                    critic_loss.detach(),
                    actor_loss.detach(),
                    *step_losses,
                ]
            )

        self._n_updates += gradient_steps
        means = th.stack([th.stack(step) for step in losses]).mean(dim=0).tolist()
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", means[0])
        self.logger.record("train/actor_loss", means[2])
        self.logger.record("train/critic_loss", means[1])
        if len(means) > 3:
            self.logger.record("train/ent_coef_loss", means[3])

    def _sample_action(
        self, learning_starts: int, action_noise: ActionNoise | None = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        warming_up = self.num_timesteps < learning_starts
        flat = isinstance(self._last_obs, np.ndarray) and len(self.observation_space.shape) == 1
        if warming_up or self.use_sde or not flat:  # random actions, gSDE, images, dicts
            return super()._sample_action(learning_starts, action_noise, n_envs)
        # SB3's predict without its checks: collect_rollouts has set eval mode already.
        obs = th.as_tensor(self._last_obs, device=self.device).reshape(n_envs, -1)
        with th.no_grad():
            mean, log_std, _ = self.actor.get_action_dist_params(obs)
            std = th.ones_like(mean) * log_std.exp()
            squashed = th.tanh(mean + th.empty_like(mean).normal_() * std)
        unscaled = self.policy.unscale_action(squashed.numpy().reshape(n_envs, -1))
        # As SB3's _sample_action goes on: rescale, add noise, store the scaled action.
        scaled = self.policy.scale_action(unscaled)
        if action_noise is not None:
            scaled = np.clip(scaled + action_noise(), -1, 1)
        return self.policy.unscale_action(scaled), scaled
