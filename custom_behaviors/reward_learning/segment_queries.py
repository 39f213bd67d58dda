"""Which segment pairs to ask a teacher about (PEBBLE's query selection).

Candidates are pairs of segments drawn at random from recent training episodes, each side its
own episode and start. "disagreement" (PEBBLE's) draws `CANDIDATE_FACTOR` times more than it
asks and keeps those on which the reward ensemble disagrees most; "uniform" (the ablation)
asks about the first draws as they come.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

CANDIDATE_FACTOR = 10  # B-Pref's large_batch: candidates drawn per query asked


def sample_segment_pairs(
    lengths: Sequence[int], num: int, length: int, rng: np.random.Generator
) -> np.ndarray:
    """(num, 4) int rows (episode a, start a, episode b, start b): positions into `lengths`
    (the episodes' step counts) and segment starts, each segment `length` steps inside its
    episode. Episodes shorter than `length` are never drawn."""
    usable = np.flatnonzero(np.asarray(lengths) >= length)
    if usable.size == 0:
        raise ValueError(f"no episode has {length} steps for a segment")
    rows = np.empty((num, 4), dtype=np.int64)
    for side in (0, 2):
        episodes = rng.choice(usable, size=num)
        rows[:, side] = episodes
        rows[:, side + 1] = rng.integers(0, np.asarray(lengths)[episodes] - length + 1)
    return rows


def choose_queries(
    lengths: Sequence[int],
    k: int,
    length: int,
    rng: np.random.Generator,
    method: str,
    disagreement: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """The k pairs to ask about, rows as in `sample_segment_pairs`. `disagreement(rows)` gives
    the ensemble's disagreement per candidate row; without it (an untrained ensemble, as in
    PEBBLE's first round) or with method "uniform" the pairs are uniform draws."""
    if method not in ("disagreement", "uniform"):
        raise ValueError(f"unknown preference selection {method!r}")
    if method == "uniform" or disagreement is None:
        return sample_segment_pairs(lengths, k, length, rng)
    candidates = sample_segment_pairs(lengths, k * CANDIDATE_FACTOR, length, rng)
    spread = np.asarray(disagreement(candidates))
    # The k largest, largest first; a stable sort keeps equal ones in draw order.
    order = np.argsort(-spread, kind="stable")[:k]
    return candidates[order]
