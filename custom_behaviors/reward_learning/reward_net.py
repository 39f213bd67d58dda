"""r_theta's shape and settings: its config, the MLP, and masked returns of padded trajectories.

The paper's network: 3 hidden layers of 256, LeakyReLU, a tanh output, so each step's reward
lies in [-1, 1] and a trajectory's return is the sum over its real (unpadded) steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np
import torch
from torch import nn

from custom_behaviors.errors import UserError
from custom_behaviors.precision import PRECISIONS, Precision
from custom_behaviors.reward_learning.labels import LABEL_MODES, LabelConstants, LabelMode
from custom_behaviors.reward_learning.pair_sampling import PAIR_SAMPLINGS, PairSampling

# Steps over which `RewardModelConfig.fit_accuracy` is judged (10 batches of 128 pairs), and
# the loss compared with the window before.
FIT_WINDOW = 10

RewardInput = Literal["state", "state_action"]
REWARD_INPUTS: tuple[str, ...] = get_args(RewardInput)


@dataclass(frozen=True)
class RewardModelConfig:
    """How r_theta is built and trained. Defaults: the paper's values."""

    input: RewardInput = "state"
    """What r_theta sees at each step: the state, or the state and the action."""
    hidden_sizes: tuple[int, ...] = (256, 256, 256)
    """Widths of the MLP's hidden layers (paper: 3 x 256)."""
    leaky_relu_slope: float = 0.01
    """Negative slope of the LeakyReLU between hidden layers (PyTorch's default)."""
    lr: float = 1e-3
    """Adam learning rate (paper: 1e-3)."""
    batch_size: int = 128
    """Pairs of trajectories per gradient step (paper: 128)."""
    label_mode: LabelMode = "adaptive"
    """Labels from two scores: "hard", "soft" (fixed alpha) or "adaptive" (paper's default)."""
    soft_alpha: float = 0.05
    """Smoothing of "soft" labels (paper: 0.05)."""
    adaptive_lambda: float = 2.0
    """lambda in the adaptive alpha = 1 / (|s_i - s_j| + lambda)^2 (paper: 2)."""
    equality_band: float = 0.2
    """Scores closer than this are a tie, label 0.5 / 0.5 (paper: 0.2)."""
    pair_sampling: PairSampling = "priority"
    """Pairs to train on: "uniform", "entropy" (PEBBLE) or "priority" (paper's default)."""
    priority_beta: float = 3.0
    """beta in the priority P(i) = s_i^beta / sum s_n^beta (paper: 3)."""
    priority_floor: float = 0.1
    """Scores below this count as this in the priority, so a 0 can still be drawn."""
    entropy_candidate_factor: int = 10
    """"entropy" sampling draws this many candidate pairs per kept pair (PEBBLE: 10)."""
    precision: Precision = "fp32"
    """Arithmetic of the training steps' forward and backward passes: fp32, or bf16 autocast
    (the weights, Adam and every prediction stay fp32; `training_precision`)."""
    normalize_inputs: bool = True
    """Standardise each input dimension by the scored steps' mean and std, refit per update."""
    fit_accuracy: float = 0.0
    """Stop an update early once the last `FIT_WINDOW` steps' batches ordered this share of
    their decided pairs and their loss no longer fell (0: every step). B-Pref stops at 0.97
    training accuracy alone, for preferences."""
    seed: int = 0
    """Seed of the initial weights: the same seed (and update rng) gives the same model."""

    def __post_init__(self) -> None:
        for name, value, allowed in (
            ("input", self.input, REWARD_INPUTS),
            ("label_mode", self.label_mode, LABEL_MODES),
            ("pair_sampling", self.pair_sampling, PAIR_SAMPLINGS),
            ("precision", self.precision, PRECISIONS),
        ):
            if value not in allowed:
                raise UserError(f"reward model {name} {value!r} is not one of {allowed}")
        if not 0.0 <= self.fit_accuracy <= 1.0:
            raise UserError(f"reward model fit_accuracy {self.fit_accuracy}: expected 0 (off) to 1")
        if self.batch_size < 1 or not self.hidden_sizes or min(self.hidden_sizes) < 1:
            raise UserError(
                f"reward model needs batch_size >= 1 (got {self.batch_size}) and at least one "
                f"hidden layer of width >= 1 (got {self.hidden_sizes})"
            )

    @property
    def label_constants(self) -> LabelConstants:
        """The label formulas' constants from this config."""
        return LabelConstants(
            soft_alpha=self.soft_alpha,
            adaptive_lambda=self.adaptive_lambda,
            equality_band=self.equality_band,
        )


class RewardNet(nn.Module):
    """r_theta: per-step input (..., in_dim) -> reward (...) in [-1, 1]."""

    def __init__(self, in_dim: int, hidden_sizes: Sequence[int], leaky_relu_slope: float) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = in_dim
        for hidden in hidden_sizes:
            layers += [nn.Linear(width, hidden), nn.LeakyReLU(leaky_relu_slope)]
            width = hidden
        layers += [nn.Linear(width, 1), nn.Tanh()]  # paper: tanh bounds the per-step reward
        self.body = nn.Sequential(*layers)
        # Input standardisation, saved with the weights.
        self.register_buffer("input_mean", torch.zeros(in_dim))
        self.register_buffer("input_std", torch.ones(in_dim))

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.body((inputs - self.input_mean) / self.input_std).squeeze(-1)


def masked_returns(net: RewardNet, inputs: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Returns (B,) of padded trajectories (B, T_max, in_dim); mask (B, T_max): 1 on real steps."""
    # .float(): under bf16 autocast the per-step rewards are bf16, and a return sums 100 of them.
    return (net(inputs).float() * mask).sum(dim=-1)


def pad_steps(steps: Sequence[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-trajectory inputs (T_n, in_dim) zero-padded to (B, T_max, in_dim), and their mask."""
    lengths = [s.shape[0] for s in steps]
    padded = np.zeros((len(steps), max(lengths), steps[0].shape[1]), dtype=np.float32)
    mask = np.zeros((len(steps), max(lengths)), dtype=np.float32)
    for n, (s, length) in enumerate(zip(steps, lengths)):
        padded[n, :length] = s
        mask[n, :length] = 1.0
    return torch.from_numpy(padded), torch.from_numpy(mask)
