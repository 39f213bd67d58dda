"""Query selection: k-means picks spread over predicted returns; random baseline."""

import numpy as np
import pytest

from custom_behaviors.reward_learning.query_selection import select_queries


def _clustered_returns(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    centres = np.array([-50.0, -20.0, 0.0, 30.0, 80.0])
    sizes = np.array([40, 5, 30, 3, 12])  # uneven: random picks would favour the big clusters
    cluster = np.repeat(np.arange(5), sizes)
    returns = centres[cluster] + rng.normal(scale=1.0, size=cluster.size)
    order = rng.permutation(cluster.size)
    return returns[order], cluster[order]


def test_kmeans_picks_one_trajectory_per_cluster() -> None:
    rng = np.random.default_rng(0)
    returns, cluster = _clustered_returns(rng)
    picks = select_queries(returns, 5, np.random.default_rng(1), "kmeans")
    assert picks.shape == (5,) and len(set(picks.tolist())) == 5
    assert sorted(cluster[picks].tolist()) == [0, 1, 2, 3, 4]
    assert np.all(np.diff(returns[picks]) > 0)  # in order of centroid, lowest first


def test_random_baseline_misses_small_clusters_more_often() -> None:
    returns, cluster = _clustered_returns(np.random.default_rng(0))
    rng = np.random.default_rng(2)
    covered = [len(set(cluster[select_queries(returns, 5, rng, "random")])) for _ in range(200)]
    assert np.mean(covered) < 4.5


def test_kmeans_takes_the_trajectory_nearest_each_centroid() -> None:
    returns = np.array([9.0, 100.0, 10.0, 11.0, 99.0, 101.0])
    picks = select_queries(returns, 2, np.random.default_rng(0), "kmeans")
    np.testing.assert_array_equal(picks, [2, 1])


def test_picks_are_distinct_when_centroids_share_a_nearest_trajectory() -> None:
    returns = np.array([1.0, 1.0, 1.0, 1.0, 5.0, 5.0, 5.0])  # 2 distinct values, k = 4
    picks = select_queries(returns, 4, np.random.default_rng(0), "kmeans")
    assert len(set(picks.tolist())) == 4
    assert {1.0, 5.0} <= set(returns[picks].tolist())


@pytest.mark.parametrize("method", ["kmeans", "random"])
def test_few_candidates_are_all_taken(method: str) -> None:
    picks = select_queries(np.array([3.0, 1.0, 2.0]), 5, np.random.default_rng(0), method)
    np.testing.assert_array_equal(picks, [0, 1, 2])
    assert select_queries(np.arange(4.0), 0, np.random.default_rng(0), method).size == 0


@pytest.mark.parametrize("method", ["kmeans", "random"])
def test_same_seed_same_picks(method: str) -> None:
    returns = np.random.default_rng(3).normal(size=200)
    a = select_queries(returns, 10, np.random.default_rng(4), method)
    b = select_queries(returns, 10, np.random.default_rng(4), method)
    np.testing.assert_array_equal(a, b)
    assert len(set(a.tolist())) == 10


def test_misuse_is_refused() -> None:
    with pytest.raises(ValueError, match="finite"):
        select_queries(np.array([1.0, np.nan, 2.0]), 1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="k"):
        select_queries(np.arange(3.0), -1, np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown query selection"):
        select_queries(np.arange(9.0), 2, np.random.default_rng(0), "best")  # type: ignore[arg-type]
