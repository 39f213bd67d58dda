"""Preference labels from two scores: how sure we are that trajectory j beats trajectory i.

The reward net is trained on pairs (i, j) of scored trajectories with a Bradley-Terry model;
its target is the label mu = P(j preferred over i). Three modes, from the paper "Boosting
Feedback Efficiency of Interactive RL by Adaptive Learning from Scores" (Liu et al., 2023):

- "hard": one-hot, mu = 1 if s_j > s_i else 0;
- "soft": label smoothing with a fixed alpha, mu~ = (1 - alpha) mu + alpha / K;
- "adaptive" (default): the same smoothing with alpha = 1 / (|s_i - s_j| + lambda)^2, so
  close scores, which a teacher is least sure of, give the least confident labels.

In every mode, scores closer than the equality band give 0.5 / 0.5.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

LabelMode = Literal["hard", "soft", "adaptive"]
LABEL_MODES: tuple[str, ...] = get_args(LabelMode)


@dataclass(frozen=True)
class LabelConstants:
    """The label formulas' constants (defaults: the paper's values)."""

    soft_alpha: float = 0.05  # paper: fixed smoothing of the "soft" baseline
    adaptive_lambda: float = 2.0  # paper: lambda in alpha = 1 / (|s_i - s_j| + lambda)^2
    num_classes: int = 2  # paper: K, two outcomes of a pair (i preferred, j preferred)
    equality_band: float = 0.2  # paper: |s_i - s_j| below this counts as a tie, 0.5 / 0.5


def smoothing_alpha(
    scores_i: np.ndarray, scores_j: np.ndarray, mode: LabelMode, constants: LabelConstants
) -> np.ndarray:
    """The smoothing weight alpha per pair, shape (N,): 0 for "hard"."""
    gap = np.abs(np.asarray(scores_j, dtype=np.float64) - np.asarray(scores_i, dtype=np.float64))
    if mode == "hard":
        return np.zeros_like(gap)
    if mode == "soft":
        return np.full_like(gap, constants.soft_alpha)
    if mode == "adaptive":
        return 1.0 / (gap + constants.adaptive_lambda) ** 2
    raise ValueError(f"unknown label mode {mode!r}; expected one of {LABEL_MODES}")


def preference_labels(
    scores_i: np.ndarray,
    scores_j: np.ndarray,
    mode: LabelMode = "adaptive",
    constants: LabelConstants = LabelConstants(),
) -> np.ndarray:
    """P(j preferred over i) for each pair, shape (N,), from scores of shape (N,) on 0-10.

    Scores closer than `constants.equality_band` give exactly 0.5.
    """
    s_i = np.asarray(scores_i, dtype=np.float64)
    s_j = np.asarray(scores_j, dtype=np.float64)
    if s_i.shape != s_j.shape:
        raise ValueError(f"scores_i {s_i.shape} and scores_j {s_j.shape} must have one shape")
    alpha = smoothing_alpha(s_i, s_j, mode, constants)
    one_hot = (s_j > s_i).astype(np.float64)
    smoothed = (1.0 - alpha) * one_hot + alpha / constants.num_classes
    return np.where(np.abs(s_j - s_i) < constants.equality_band, 0.5, smoothed)


def label_pairs(
    scores_i: np.ndarray,
    scores_j: np.ndarray,
    mode: LabelMode = "adaptive",
    constants: LabelConstants = LabelConstants(),
) -> np.ndarray:
    """Labels as a distribution over (i preferred, j preferred), shape (N, 2), rows sum to 1."""
    mu_j = preference_labels(scores_i, scores_j, mode, constants)
    return np.stack([1.0 - mu_j, mu_j], axis=-1)
