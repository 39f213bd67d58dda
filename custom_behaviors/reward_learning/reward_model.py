"""The learned reward r_theta and its training from scored trajectories.

From the paper "Boosting Feedback Efficiency of Interactive RL by Adaptive Learning from
Scores" (Liu et al., 2023): an MLP gives a per-step reward in [-1, 1]; a trajectory's return
R is the sum over its steps. For a pair (i, j) of scored trajectories the Bradley-Terry model
P(i < j) = exp(R_j) / (exp(R_i) + exp(R_j)) is trained by cross-entropy against the label
from their scores (`labels`), on pairs drawn by `pair_sampling`; the network is `reward_net`.

Trajectories of different lengths are padded and masked; padding never changes a return.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from custom_behaviors.errors import UserError
from custom_behaviors.precision import training_precision
from custom_behaviors.reward_learning.labels import label_pairs
from custom_behaviors.reward_learning.pair_sampling import sample_pairs
from custom_behaviors.reward_learning.reward_net import (
    FIT_WINDOW,
    REWARD_INPUTS,
    RewardInput,
    RewardModelConfig,
    RewardNet,
    masked_returns,
    pad_steps,
)
from custom_behaviors.reward_learning.scoring_records import ScoredSet

__all__ = [
    "REWARD_INPUTS",
    "RewardInput",
    "RewardModel",
    "RewardModelConfig",
    "RewardNet",
    "masked_returns",
]

_FORMAT_NAME = "custom-behaviors reward model"
_FORMAT_VERSION = 1


class RewardModel:
    """r_theta with its Adam optimiser: trains on a `ScoredSet`, relabels transitions."""

    def __init__(self, obs_dim: int, act_dim: int, config: RewardModelConfig | None = None) -> None:
        if config is None:
            config = RewardModelConfig()
        self.obs_dim, self.act_dim, self.config = int(obs_dim), int(act_dim), config
        in_dim = self.obs_dim + (self.act_dim if config.input == "state_action" else 0)
        # The weights depend on the seed only, and the caller's global torch RNG is untouched.
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            self.net = RewardNet(in_dim, config.hidden_sizes, config.leaky_relu_slope)
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=config.lr)

    # Inputs

    def _step_inputs(self, states: np.ndarray, actions: np.ndarray | None) -> np.ndarray:
        """Net inputs (T, in_dim) float32 from states (T, obs_dim) and actions (T, act_dim).

        The one place that decides what the net reads: a state model ignores the actions, so
        every caller passes them and none branches on the input kind.
        """
        # Contiguous rows: a replay buffer hands over strided views (N, n_envs, obs_dim)[:, 0].
        states = np.ascontiguousarray(states, dtype=np.float32)
        if states.ndim != 2 or states.shape[1] != self.obs_dim:
            raise ValueError(f"states must have shape (T, {self.obs_dim}), got {states.shape}")
        if self.config.input == "state":
            return states
        if actions is None:
            raise ValueError("this reward model's input is state_action: pass the actions too")
        actions = np.ascontiguousarray(actions, dtype=np.float32)
        if actions.shape != (states.shape[0], self.act_dim):
            raise ValueError(
                f"actions must have shape ({states.shape[0]}, {self.act_dim}), got {actions.shape}"
            )
        return np.concatenate([states, actions], axis=1)

    def _fit_normalisation(self, steps: Sequence[np.ndarray]) -> None:
        if not self.config.normalize_inputs:
            return
        flat = np.concatenate(steps, axis=0).astype(np.float64)
        std = flat.std(axis=0)
        # A constant input dimension is left unscaled rather than divided by ~0.
        std = np.where(std < 1e-6, 1.0, std)
        self.net.input_mean.copy_(torch.from_numpy(flat.mean(axis=0)).float())
        self.net.input_std.copy_(torch.from_numpy(std).float())

    # Training

    def update(
        self, scored: ScoredSet, num_steps: int, rng: np.random.Generator
    ) -> dict[str, float]:
        """Take `num_steps` Adam steps, each on `config.batch_size` pairs drawn from `scored`.

        Input normalisation is refitted to `scored` first. Returns "loss" (cross-entropy, nats
        per pair, mean over the steps), "accuracy" (of the pairs with a non-tie label, the
        fraction whose preferred side had the larger return when the step was taken; NaN if
        every label was a tie), "steps" (taken: fewer than `num_steps` where
        `config.fit_accuracy` stopped it) and "num_trajectories". "entropy" pair sampling ranks its
        candidates by the model as it is when the update starts.
        """
        n = len(scored)
        if num_steps < 0:
            raise ValueError(f"num_steps must be >= 0, got {num_steps}")
        if n < 2:
            raise ValueError(f"the reward model needs at least 2 scored trajectories, got {n}")
        cfg = self.config
        steps = [self._step_inputs(s, a) for s, a in zip(scored.states, scored.actions)]
        self._fit_normalisation(steps)
        inputs, mask = pad_steps(steps)
        lengths = mask.sum(dim=1).long()

        def predict_returns(indices: np.ndarray) -> np.ndarray:
            with torch.inference_mode():
                index = torch.from_numpy(np.asarray(indices, dtype=np.int64))
                return masked_returns(self.net, inputs[index], mask[index]).double().numpy()

        pairs = sample_pairs(
            scored.scores,
            num_steps * cfg.batch_size,
            rng,
            cfg.pair_sampling,
            beta=cfg.priority_beta,
            floor=cfg.priority_floor,
            predict_returns=predict_returns,
            candidate_factor=cfg.entropy_candidate_factor,
        ).reshape(num_steps, cfg.batch_size, 2)
        labels = label_pairs(
            scored.scores[pairs[..., 0]],
            scored.scores[pairs[..., 1]],
            cfg.label_mode,
            cfg.label_constants,
        )
        labels_t = torch.from_numpy(labels.astype(np.float32))

        losses: list[float] = []
        # Per step: pairs agreed with and decided (the accuracy, and the early stop's window).
        window: list[tuple[int, int]] = []
        self.net.train()
        for step in range(num_steps):
            # Each trajectory in the batch is run through the net once, cut to the batch's longest.
            unique, inverse = np.unique(pairs[step], return_inverse=True)
            index = torch.from_numpy(unique)
            t_max = int(lengths[index].max())
            with training_precision(cfg.precision):
                returns = masked_returns(self.net, inputs[index, :t_max], mask[index, :t_max])
            inverse_t = torch.from_numpy(inverse.reshape(-1, 2))
            logits = returns[inverse_t]  # (batch, 2): R_i, R_j
            loss = F.cross_entropy(logits, labels_t[step])
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            self.optimizer.step()
            with torch.no_grad():
                target = labels_t[step, :, 1]
                decided = target != 0.5
                agree = (logits[:, 1] > logits[:, 0]) == (target > 0.5)
                window.append((int(agree[decided].sum()), int(decided.sum())))
            losses.append(loss.item())
            if cfg.fit_accuracy and _fitted(window, losses, cfg.fit_accuracy):
                break
        self.net.eval()
        agreed, decided_pairs = (sum(column) for column in zip(*window)) if window else (0, 0)
        return {
            "loss": float(np.mean(losses)) if losses else float("nan"),
            "accuracy": agreed / decided_pairs if decided_pairs else float("nan"),
            "steps": float(len(losses)),
            "num_trajectories": float(n),
        }

    # Prediction

    def predict_rewards(
        self, states: np.ndarray, actions: np.ndarray | None = None, *, batch_size: int = 2048
    ) -> np.ndarray:
        """r_theta per transition, (N,) float32 in [-1, 1], from states (N, obs_dim) and, for a
        state_action model, actions (N, act_dim). For relabelling a whole replay buffer."""
        states = np.asarray(states)
        if states.ndim != 2:
            raise ValueError(f"states must have shape (N, {self.obs_dim}), got {states.shape}")
        out = np.empty(states.shape[0], dtype=np.float32)
        with torch.inference_mode():
            for start in range(0, states.shape[0], batch_size):
                stop = start + batch_size
                chunk = self._step_inputs(
                    states[start:stop], None if actions is None else actions[start:stop]
                )
                out[start:stop] = self.net(torch.from_numpy(chunk)).numpy()
        return out

    def predict_returns(
        self,
        states: Sequence[np.ndarray],
        actions: Sequence[np.ndarray] | None = None,
        *,
        batch_trajectories: int = 256,
    ) -> np.ndarray:
        """Predicted returns R (N,) float64 of N trajectories, states[n] of shape (T_n, obs_dim)
        (and actions[n] (T_n, act_dim) for a state_action model); lengths may differ."""
        actions_seq: Sequence[np.ndarray | None] = (
            [None] * len(states) if actions is None else actions
        )
        returns = np.empty(len(states), dtype=np.float64)
        with torch.inference_mode():
            for start in range(0, len(states), batch_trajectories):
                stop = start + batch_trajectories
                steps = [
                    self._step_inputs(s, a)
                    for s, a in zip(states[start:stop], actions_seq[start:stop])
                ]
                inputs, mask = pad_steps(steps)
                returns[start:stop] = masked_returns(self.net, inputs, mask).double().numpy()
        return returns

    # Saving

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to rebuild this model: dims, config, weights, optimiser state."""
        config = asdict(self.config)
        config["hidden_sizes"] = list(self.config.hidden_sizes)
        return {
            "format": _FORMAT_NAME,
            "version": _FORMAT_VERSION,
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "config": config,
            "net": self.net.state_dict(),
            "optimizer": self.optimizer.state_dict(),
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> RewardModel:
        """The model `state_dict()` described."""
        if not isinstance(state, dict) or state.get("format") != _FORMAT_NAME:
            raise UserError("not a custom-behaviors reward model checkpoint")
        if state.get("version") != _FORMAT_VERSION:
            raise UserError(
                f"reward model checkpoint version {state.get('version')}; this custom-behaviors "
                f"reads version {_FORMAT_VERSION}"
            )
        known = {f.name for f in fields(RewardModelConfig)}
        config = {k: v for k, v in state["config"].items() if k in known}
        config["hidden_sizes"] = tuple(config["hidden_sizes"])
        model = cls(state["obs_dim"], state["act_dim"], RewardModelConfig(**config))
        model.net.load_state_dict(state["net"])
        model.optimizer.load_state_dict(state["optimizer"])
        model.net.eval()
        return model

    def save(self, path: str | Path) -> None:
        """Write the model to `path` (torch.save of `state_dict()`)."""
        torch.save(self.state_dict(), Path(path))

    @classmethod
    def load(cls, path: str | Path) -> RewardModel:
        """Read a model written by `save`."""
        path = Path(path)
        state = read_reward_state(path)
        try:
            return cls.from_state_dict(state)
        except UserError as error:
            raise UserError(f"{path}: {error}") from None


def _fitted(window: list[tuple[int, int]], losses: list[float], fit_accuracy: float) -> bool:
    """Whether an update may stop: the last `FIT_WINDOW` steps ordered at least `fit_accuracy`
    of their decided pairs (each judged before its own step), and their mean loss is no lower
    than the window's before. Both, because a net orders its training pairs long before its
    returns' gaps settle where the labels put them (the loss still falls then)."""
    if len(losses) < 2 * FIT_WINDOW:
        return False
    agreed, decided = (sum(column) for column in zip(*window[-FIT_WINDOW:]))
    if decided == 0 or agreed / decided < fit_accuracy:
        return False
    return np.mean(losses[-FIT_WINDOW:]) >= np.mean(losses[-2 * FIT_WINDOW : -FIT_WINDOW])


def read_reward_state(path: Path) -> Any:
    """The saved state at `path`, as torch stored it; UserError for a missing or foreign file."""
    if not path.is_file():
        raise UserError(f"no reward model file at {path}")
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for a file that is not its own
        raise UserError(f"{path} is not a reward model checkpoint ({error})") from None
