"""Which pairs (i, j) of scored trajectories the reward net trains on.

Three methods over the N trajectories of the scoring buffer, all seeded by the numpy
Generator passed in, all giving i != j:

- "uniform": both sides uniformly at random;
- "entropy": PEBBLE style (Lee et al., 2021): draw `candidate_factor` times more pairs
  uniformly, keep those whose Bradley-Terry prediction by the current reward net is least
  certain (highest entropy);
- "priority" (default, the paper "Boosting Feedback Efficiency of Interactive RL by Adaptive
  Learning from Scores"): one side drawn with P(i) = s_i^beta / sum_n s_n^beta, the other
  uniformly, so high-scoring trajectories, the rare ones early in training, are seen often.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, get_args

import numpy as np

PairSampling = Literal["uniform", "entropy", "priority"]
PAIR_SAMPLINGS: tuple[str, ...] = get_args(PairSampling)

PRIORITY_BETA = 3.0  # paper: beta in P(i) = s_i^beta / sum s_n^beta
# Not in the paper: a score of 0 would never be drawn (and all-zero scores divide by 0),
# so scores below this floor count as the floor. 0.1 on the 0-10 scale.
PRIORITY_FLOOR = 0.1
ENTROPY_CANDIDATE_FACTOR = 10  # PEBBLE: large_batch = 10 candidate pairs per kept pair

# Maps indices into the scored set, shape (M,), to the reward net's predicted returns, (M,).
ReturnPredictor = Callable[[np.ndarray], np.ndarray]


def priority_probabilities(
    scores: np.ndarray, beta: float = PRIORITY_BETA, floor: float = PRIORITY_FLOOR
) -> np.ndarray:
    """P(i) = max(s_i, floor)^beta / sum_n max(s_n, floor)^beta, shape (N,), sums to 1."""
    if floor <= 0:
        raise ValueError(f"priority floor must be > 0 so every score can be drawn, got {floor}")
    weights = np.maximum(np.asarray(scores, dtype=np.float64), floor) ** beta
    return weights / weights.sum()


def _other_side(first: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """For each index in `first`, one index drawn uniformly from the other n - 1."""
    other = rng.integers(0, n - 1, size=first.shape[0])
    return other + (other >= first)


def _uniform_pairs(n: int, num_pairs: int, rng: np.random.Generator) -> np.ndarray:
    first = rng.integers(0, n, size=num_pairs)
    return np.stack([first, _other_side(first, n, rng)], axis=1)


def bradley_terry_entropy(returns_i: np.ndarray, returns_j: np.ndarray) -> np.ndarray:
    """Entropy (nats) of P(j preferred) = sigmoid(R_j - R_i), shape (N,); max ln 2 at a tie."""
    logit = np.asarray(returns_j, dtype=np.float64) - np.asarray(returns_i, dtype=np.float64)
    # -p log p - (1-p) log(1-p), written with log-sigmoids so large |logit| stays finite.
    log_p = -np.logaddexp(0.0, -logit)
    log_q = -np.logaddexp(0.0, logit)
    return -(np.exp(log_p) * log_p + np.exp(log_q) * log_q)


def sample_pairs(
    scores: np.ndarray,
    num_pairs: int,
    rng: np.random.Generator,
    method: PairSampling = "priority",
    *,
    beta: float = PRIORITY_BETA,
    floor: float = PRIORITY_FLOOR,
    predict_returns: ReturnPredictor | None = None,
    candidate_factor: int = ENTROPY_CANDIDATE_FACTOR,
) -> np.ndarray:
    """Draw `num_pairs` pairs of indices into `scores` (shape (N,), 0-10), shape (num_pairs, 2).

    Column 0 is i, column 1 is j, never equal. "entropy" needs `predict_returns`.
    """
    n = int(np.asarray(scores).shape[0])
    if n < 2:
        raise ValueError(f"pairs need at least 2 scored trajectories, got {n}")
    if method == "uniform":
        return _uniform_pairs(n, num_pairs, rng)
    if method == "priority":
        first = rng.choice(n, size=num_pairs, p=priority_probabilities(scores, beta, floor))
        return np.stack([first, _other_side(first, n, rng)], axis=1)
    if method == "entropy":
        if predict_returns is None:
            raise ValueError("entropy pair sampling needs predict_returns (the reward net)")
        candidates = _uniform_pairs(n, num_pairs * candidate_factor, rng)
        returns = np.asarray(predict_returns(np.arange(n)), dtype=np.float64)
        entropy = bradley_terry_entropy(returns[candidates[:, 0]], returns[candidates[:, 1]])
        keep = np.argsort(-entropy, kind="stable")[:num_pairs]
        return candidates[keep]
    raise ValueError(f"unknown pair sampling {method!r}; expected one of {PAIR_SAMPLINGS}")
