"""PEBBLE's reward: an ensemble of r_theta networks trained by Bradley-Terry on segment pairs.

Lee, Smith and Abbeel, "PEBBLE" (ICML 2021), as B-Pref's code runs it: each member is the same
MLP as the score method's (`reward_net`), with its own initial weights and its own draws of
answered queries; for a query (a, b) with answer y (the probability that b is preferred: 0,
0.5 for equal, 1), P(b > a) = exp(R_b) / (exp(R_a) + exp(R_b)), R a segment's summed reward,
and the loss is the cross-entropy against (1 - y, y), trained in epochs until the members fit
the answers (B-Pref's `learn_reward`). The agent's reward is the members'
mean; their disagreement, the standard deviation of P(b > a) over members, picks the queries.

With scores, an ensemble serves the exploration bonus (`training.exploration`): each member
then trains as the score method's single r_theta does, on its own draws of scored pairs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from custom_behaviors.errors import UserError
from custom_behaviors.precision import training_precision
from custom_behaviors.reward_learning.preference_buffer import PreferenceSet
from custom_behaviors.reward_learning.reward_model import (
    RewardModel,
    RewardModelConfig,
    read_reward_state,
)
from custom_behaviors.reward_learning.scoring_records import ScoredSet

FIT_ACCURACY = 0.97  # B-Pref stops a reward update once training accuracy exceeds this
_FORMAT_NAME = "custom-behaviors reward ensemble"
_FORMAT_VERSION = 1


class RewardEnsemble:
    """`size` reward models; the same calls as `RewardModel` where the agent needs them."""

    def __init__(
        self, obs_dim: int, act_dim: int, config: RewardModelConfig | None = None, size: int = 3
    ) -> None:
        config = config or RewardModelConfig()
        if size < 1:
            raise UserError(f"--ensemble-size {size}: expected a positive number")
        self.obs_dim, self.act_dim, self.config = int(obs_dim), int(act_dim), config
        # Member n's weights from seed + n: different members, one seed for the run.
        self.members = [
            RewardModel(obs_dim, act_dim, replace(config, seed=config.seed + n))
            for n in range(size)
        ]

    def _inputs(self, states: np.ndarray, actions: np.ndarray) -> torch.Tensor:
        """(N, L, in_dim) net inputs of N segments (N, L, dim); every member reads the same."""
        n, length = states.shape[:2]
        flat = self.members[0]._step_inputs(
            states.reshape(n * length, -1), actions.reshape(n * length, -1)
        )
        return torch.from_numpy(flat.reshape(n, length, -1))

    def update(
        self, answered: PreferenceSet | ScoredSet, max_epochs: int, rng: np.random.Generator
    ) -> dict[str, float]:
        """Train on answered queries (`max_epochs` at most) or on scored trajectories
        (`max_epochs` is then each member's number of steps, as `RewardModel.update`)."""
        if isinstance(answered, ScoredSet):
            return self._update_from_scores(answered, max_epochs, rng)
        return self._update_from_preferences(answered, max_epochs, rng)

    def _update_from_scores(
        self, scored: ScoredSet, num_steps: int, rng: np.random.Generator
    ) -> dict[str, float]:
        """Each member `num_steps` steps on its own pairs drawn from `scored` (one generator,
        drawn in turn); the members' mean loss and accuracy."""
        results = [member.update(scored, num_steps, rng) for member in self.members]
        return {key: float(np.mean([r[key] for r in results])) for key in results[0]}

    def _update_from_preferences(
        self, answered: PreferenceSet, max_epochs: int, rng: np.random.Generator
    ) -> dict[str, float]:
        """Train as B-Pref's `learn_reward` does: epochs over every answered query, each member
        its own shuffle in batches of `config.batch_size`, until the members' training accuracy
        over an epoch exceeds `FIT_ACCURACY` or `max_epochs` are done. Input normalisation is
        refitted to the answered segments first. Returns loss (nats per query, mean over the
        last epoch's batches), accuracy (the last epoch's, over decided answers: an "equal"
        has no side to agree with), epochs and num_trajectories (answered queries)."""
        n = len(answered)
        if n < 1:
            raise ValueError("the reward ensemble needs at least 1 answered query")
        steps = [
            self.members[0]._step_inputs(s, a) for s, a in zip(answered.states, answered.actions)
        ]
        for member in self.members:
            member._fit_normalisation(steps)
        inputs_a = self._inputs(answered.states_a, answered.actions_a)
        inputs_b = self._inputs(answered.states_b, answered.actions_b)
        labels = torch.from_numpy(answered.labels.astype(np.float32))
        targets = torch.stack([1.0 - labels, labels], dim=1)
        losses: list[float] = []
        accuracy, epochs = float("nan"), 0
        for member in self.members:
            member.net.train()
        while epochs < max_epochs:
            epochs += 1
            losses, agreed, decided = [], 0, 0
            for member in self.members:
                order = torch.from_numpy(rng.permutation(n))
                for batch in order.split(self.config.batch_size):
                    with training_precision(self.config.precision):
                        return_a = member.net(inputs_a[batch]).float().sum(-1)
                        return_b = member.net(inputs_b[batch]).float().sum(-1)
                    logits = torch.stack([return_a, return_b], dim=1)
                    loss = F.cross_entropy(logits, targets[batch])
                    member.optimizer.zero_grad(set_to_none=True)
                    loss.backward()
                    member.optimizer.step()
                    with torch.no_grad():
                        target = labels[batch]
                        sure = target != 0.5
                        agree = (logits[:, 1] > logits[:, 0]) == (target > 0.5)
                        agreed += int(agree[sure].sum())
                        decided += int(sure.sum())
                    losses.append(loss.item())
            accuracy = agreed / decided if decided else float("nan")
            if not decided or accuracy > FIT_ACCURACY:
                break
        for member in self.members:
            member.net.eval()
        return {
            "loss": float(np.mean(losses)) if losses else float("nan"),
            "accuracy": accuracy,
            "epochs": float(epochs),
            "num_trajectories": float(n),
        }

    def preference_probabilities(
        self,
        states_a: np.ndarray,
        actions_a: np.ndarray,
        states_b: np.ndarray,
        actions_b: np.ndarray,
    ) -> np.ndarray:
        """P(b > a) of N segment pairs ((N, L, dim) arrays) by each member: (size, N)."""
        out = []
        inputs_a, inputs_b = self._inputs(states_a, actions_a), self._inputs(states_b, actions_b)
        with torch.inference_mode():
            for member in self.members:
                return_a = member.net(inputs_a).sum(-1)
                return_b = member.net(inputs_b).sum(-1)
                out.append(torch.sigmoid(return_b - return_a).double().numpy())
        return np.stack(out)

    def disagreement(
        self,
        states_a: np.ndarray,
        actions_a: np.ndarray,
        states_b: np.ndarray,
        actions_b: np.ndarray,
    ) -> np.ndarray:
        """(N,) standard deviation over members of P(b > a): PEBBLE's query uncertainty."""
        return self.preference_probabilities(states_a, actions_a, states_b, actions_b).std(axis=0)

    def member_rewards(
        self, states: np.ndarray, actions: np.ndarray | None = None, *, batch_size: int = 2048
    ) -> np.ndarray:
        """Each member's reward per transition, (size, N) float32."""
        return np.stack(
            [m.predict_rewards(states, actions, batch_size=batch_size) for m in self.members]
        )

    def predict_rewards(
        self, states: np.ndarray, actions: np.ndarray | None = None, *, batch_size: int = 2048
    ) -> np.ndarray:
        """The members' mean reward per transition, (N,) float32."""
        rewards = self.member_rewards(states, actions, batch_size=batch_size)
        return rewards.mean(axis=0).astype(np.float32)

    def predict_returns(
        self, states: Sequence[np.ndarray], actions: Sequence[np.ndarray] | None = None
    ) -> np.ndarray:
        """The members' mean return of each of N trajectories, (N,) float64."""
        return np.mean([m.predict_returns(states, actions) for m in self.members], axis=0)

    def state_dict(self) -> dict[str, Any]:
        return {
            "format": _FORMAT_NAME,
            "version": _FORMAT_VERSION,
            "members": [member.state_dict() for member in self.members],
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> RewardEnsemble:
        if state.get("version") != _FORMAT_VERSION:
            raise UserError(f"reward ensemble checkpoint version {state.get('version')}")
        members = [RewardModel.from_state_dict(member) for member in state["members"]]
        ensemble = cls.__new__(cls)  # the members as saved, not freshly initialised ones
        ensemble.obs_dim, ensemble.act_dim = members[0].obs_dim, members[0].act_dim
        ensemble.config, ensemble.members = members[0].config, members
        return ensemble

    def save(self, path: str | Path) -> None:
        torch.save(self.state_dict(), Path(path))


def load_reward_model(path: str | Path) -> RewardModel | RewardEnsemble:
    """The reward model or ensemble saved at `path` (RUN/reward_model.pt, a checkpoint's)."""
    path = Path(path)
    state = read_reward_state(path)
    if isinstance(state, dict) and state.get("format") == _FORMAT_NAME:
        return RewardEnsemble.from_state_dict(state)
    try:
        return RewardModel.from_state_dict(state)
    except UserError as error:
        raise UserError(f"{path}: {error}") from None
