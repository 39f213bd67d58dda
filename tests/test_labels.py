"""Label formulas against hand-computed values (paper: adaptive learning from scores)."""

import numpy as np
import pytest

from custom_behaviors.reward_learning.labels import LabelConstants, label_pairs, preference_labels


def test_adaptive_label_by_hand() -> None:
    # s_i = 3, s_j = 7: alpha = 1 / (4 + 2)^2 = 1/36; mu_j = (1 - 1/36) * 1 + (1/36) / 2.
    mu = preference_labels(np.array([3.0]), np.array([7.0]), "adaptive")
    assert mu[0] == pytest.approx((1 - 1 / 36) + 1 / 72, abs=1e-12)
    # The other way round, j is the worse one: mu_j = (1 - 1/36) * 0 + (1/36) / 2.
    mu = preference_labels(np.array([7.0]), np.array([3.0]), "adaptive")
    assert mu[0] == pytest.approx(1 / 72, abs=1e-12)


def test_adaptive_alpha_shrinks_with_the_gap() -> None:
    # s_i = 0, s_j = 10: alpha = 1/144; s_j = 0.5: alpha = 1/6.25.
    mu = preference_labels(np.zeros(3), np.array([0.5, 1.0, 10.0]), "adaptive")
    expected = [(1 - a) + a / 2 for a in (1 / 2.5**2, 1 / 3**2, 1 / 12**2)]
    np.testing.assert_allclose(mu, expected, rtol=0, atol=1e-12)
    assert np.all(np.diff(mu) > 0)


def test_soft_and_hard_labels_by_hand() -> None:
    s_i, s_j = np.array([2.0, 5.0]), np.array([5.0, 2.0])
    np.testing.assert_allclose(preference_labels(s_i, s_j, "soft"), [0.95 + 0.025, 0.025])
    np.testing.assert_array_equal(preference_labels(s_i, s_j, "hard"), [1.0, 0.0])


@pytest.mark.parametrize("mode", ["hard", "soft", "adaptive"])
def test_equality_band_gives_half_in_every_mode(mode: str) -> None:
    s_i = np.array([4.0, 4.0, 4.0, 4.0])
    s_j = np.array([4.0, 4.1, 3.85, 4.25])  # gaps 0, 0.1, 0.15 (ties) and 0.25 (not a tie)
    mu = preference_labels(s_i, s_j, mode)
    np.testing.assert_array_equal(mu[:3], [0.5, 0.5, 0.5])
    assert mu[3] > 0.5


def test_band_width_comes_from_the_constants() -> None:
    wide = LabelConstants(equality_band=1.0)
    assert preference_labels(np.array([4.0]), np.array([4.9]), "hard", wide)[0] == 0.5
    assert preference_labels(np.array([4.0]), np.array([4.9]), "hard")[0] == 1.0


def test_pair_labels_are_distributions_and_symmetric() -> None:
    rng = np.random.default_rng(0)
    s_i, s_j = np.round(rng.uniform(0, 10, 500) * 2) / 2, np.round(rng.uniform(0, 10, 500) * 2) / 2
    for mode in ("hard", "soft", "adaptive"):
        labels = label_pairs(s_i, s_j, mode)
        assert labels.shape == (500, 2)
        np.testing.assert_allclose(labels.sum(axis=1), 1.0)
        np.testing.assert_allclose(label_pairs(s_j, s_i, mode), labels[:, ::-1])


def test_unknown_mode_and_shape_mismatch_are_refused() -> None:
    with pytest.raises(ValueError, match="label mode"):
        preference_labels(np.zeros(2), np.ones(2), "fuzzy")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shape"):
        preference_labels(np.zeros(2), np.ones(3))
