"""Which of a round's scores are surprising enough to ask about again.

An imperfect teacher's occasional wild score (BPref's "mistake": a uniform draw on 0-10) is
what traps a run in stage 1 (benchmarks/README.md, "Asking again about surprising scores"): the
early episodes' true scores span about a point, so a mistaken 6 among them is the strongest
signal in the buffer, and the s^beta priorities (beta = 3) draw it into nearly every batch.
r_theta then learns which random episodes happened to be misjudged. Asking again is what a
person would be asked ("you gave this one 6, the ones like it got 0-1: look again?"), and an
imperfect teacher's second answer is a fresh draw, so a mistake rarely survives it.

A score is surprising when it lies far from what the other scores lead one to expect of the
episode: r_theta's predicted return mapped onto the scores by an isotonic fit over the other
scored episodes (the median of their scores while r_theta is untrained or they are few), "far"
being more than SURPRISE_MADS robust standard deviations of the fit's residuals and at least
SURPRISE_MIN_POINTS. The first real press also surprises; it then costs one more score, which
confirms it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.isotonic import IsotonicRegression

SURPRISE_MADS = 3.0  # robust z beyond which a score is asked about again
SURPRISE_MIN_POINTS = 2.0  # never closer than this to the expected score (0-10 scale)
AGREE_POINTS = SURPRISE_MIN_POINTS  # two answers within this agree: no third ask
MIN_FIT_SCORES = 8  # fewer other scores than this: expect their median, not a fit
MAX_ASKS = 3  # answers about one episode at most: the first, a recheck and a decider
MAD_TO_STD = 1.4826  # MAD of a normal distribution times this is its standard deviation


def expected_score(
    predicted: float, other_predicted: np.ndarray, other_scores: np.ndarray, fit: bool
) -> tuple[float, float]:
    """What the other scores lead one to expect of an episode with r_theta return `predicted`,
    and how far from it a score may lie before it surprises (0-10 points)."""
    if fit and len(other_scores) >= MIN_FIT_SCORES and np.ptp(other_predicted) > 0:
        iso = IsotonicRegression(out_of_bounds="clip").fit(other_predicted, other_scores)
        expected = float(iso.predict([predicted])[0])
        residuals = other_scores - iso.predict(other_predicted)
    else:
        expected = float(np.median(other_scores))
        residuals = other_scores - expected
    spread = MAD_TO_STD * float(np.median(np.abs(residuals - np.median(residuals))))
    return expected, max(SURPRISE_MADS * spread, SURPRISE_MIN_POINTS)


def surprising(
    episodes: Sequence[tuple[int, float | None, float]],
    buffer_ids: np.ndarray,
    buffer_scores: np.ndarray,
    buffer_predicted: np.ndarray,
    trained: bool,
) -> list[bool]:
    """For each of a round's episodes (trajectory id, answer, r_theta return; a None answer is a
    skip, never surprising), whether its answer lies too far from what the scoring buffer's other
    scores expect. `buffer_*`: every scored trajectory's id, current score and r_theta return;
    each episode is judged against all of them but itself."""
    flags = []
    for trajectory_id, score, predicted in episodes:
        others = buffer_ids != trajectory_id
        if score is None or int(others.sum()) < 3:
            flags.append(False)
            continue
        expected, tolerance = expected_score(
            predicted, buffer_predicted[others], buffer_scores[others], trained
        )
        flags.append(abs(score - expected) > tolerance)
    return flags
