"""Which new trajectories to ask the teacher to score.

"kmeans" (default, the paper "Boosting Feedback Efficiency of Interactive RL by Adaptive
Learning from Scores"): cluster the reward net's predicted returns (1-D) into k groups and
ask about the trajectory nearest each centroid, so the k queries spread over the range of
returns instead of piling up where most trajectories are. "random" is the baseline.
"""

from __future__ import annotations

import warnings
from typing import Literal, get_args

import numpy as np

QuerySelection = Literal["kmeans", "random"]
QUERY_SELECTIONS: tuple[str, ...] = get_args(QuerySelection)

KMEANS_N_INIT = 10  # fixed restarts so a seed gives one answer (scikit-learn's old default)


def _kmeans_picks(returns: np.ndarray, k: int, seed: int) -> np.ndarray:
    from sklearn.cluster import KMeans
    from sklearn.exceptions import ConvergenceWarning

    with warnings.catch_warnings():
        # Fewer distinct returns than k: some centroids coincide; the picks below still
        # give k distinct trajectories.
        warnings.simplefilter("ignore", ConvergenceWarning)
        kmeans = KMeans(n_clusters=k, n_init=KMEANS_N_INIT, random_state=seed).fit(
            returns.reshape(-1, 1)
        )
    centroids = np.sort(kmeans.cluster_centers_.ravel())
    picked: list[int] = []
    taken = np.zeros(returns.shape[0], dtype=bool)
    for centroid in centroids:
        # Nearest first; ties by index. If a nearer one is taken, the next nearest unpicked.
        order = np.argsort(np.abs(returns - centroid), kind="stable")
        choice = int(order[~taken[order]][0])
        taken[choice] = True
        picked.append(choice)
    return np.asarray(picked, dtype=np.int64)


def select_queries(
    predicted_returns: np.ndarray,
    k: int,
    rng: np.random.Generator,
    method: QuerySelection = "kmeans",
) -> np.ndarray:
    """Indices (k,) of distinct candidates to score, from their predicted returns (N,).

    With N <= k every candidate is chosen. "kmeans" gives the picks in order of their
    cluster's centroid, lowest return first; "random" in the order drawn.
    """
    returns = np.asarray(predicted_returns, dtype=np.float64).ravel()
    n = returns.shape[0]
    if not np.all(np.isfinite(returns)):
        raise ValueError("predicted returns must be finite; the reward net gave NaN or inf")
    if k < 0:
        raise ValueError(f"k, the number of trajectories to score, must be >= 0, got {k}")
    if n <= k:
        return np.arange(n, dtype=np.int64)
    if k == 0:
        return np.zeros(0, dtype=np.int64)
    if method == "random":
        return rng.choice(n, size=k, replace=False).astype(np.int64)
    if method == "kmeans":
        return _kmeans_picks(returns, k, seed=int(rng.integers(0, 2**31 - 1)))
    raise ValueError(f"unknown query selection {method!r}; expected one of {QUERY_SELECTIONS}")
