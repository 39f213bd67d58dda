"""The 4 scored episodes shown beside an episode to score, so a person scores consistently.

As the paper's interface does: the 2 scored episodes whose fingertip paths are nearest by
dynamic time warping (DTW, from dtaidistance), and the 2 whose returns under the learned reward
are nearest its own. All are read from the scoring buffer, so they survive a restart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.scoring_records import ScoredSet

PER_KIND = 2  # references by path and by learned return, each


@dataclass(frozen=True)
class Reference:
    trajectory_id: int
    score: float  # its current (latest) score
    kind: str  # "path": nearest fingertip path by DTW; "return": nearest learned return
    distance: float  # DTW distance (metres) or |learned return difference|


def fingertip_path(states: np.ndarray, labels: Sequence[str]) -> np.ndarray:
    """(T, 3) fingertip positions, metres, world: the button's place minus where it lies
    from the fingertip (both in the observation)."""
    at = {label: i for i, label in enumerate(labels)}
    try:
        button = states[:, [at[f"button_{axis}"] for axis in "xyz"]]
        offset = states[:, [at[f"button_from_fingertip_{axis}"] for axis in "xyz"]]
    except KeyError as missing:
        raise UserError(
            f"the scoring page needs the observation entries button_x/y/z and "
            f"button_from_fingertip_x/y/z to compare fingertip paths; {missing} is missing "
            f"(entries: {', '.join(labels)})"
        ) from None
    return np.ascontiguousarray(button - offset, dtype=np.float64)


def dtw_distance(path_a: np.ndarray, path_b: np.ndarray) -> float:
    """DTW distance between two (T, 3) paths, dtaidistance's C implementation."""
    from dtaidistance import dtw_ndim

    return float(dtw_ndim.distance_fast(path_a, path_b))


def choose_references(
    path: np.ndarray,
    predicted: float,
    scored_ids: Sequence[int],
    scored_paths: Sequence[np.ndarray],
    scored_returns: Sequence[float],
    scored_scores: Sequence[float],
) -> list[Reference]:
    """Up to 4 distinct references: 2 nearest by DTW of the fingertip path, then 2 nearest by
    learned return among the rest. Fewer when fewer are scored."""
    distances = np.array([dtw_distance(path, other) for other in scored_paths])
    by_path = [int(i) for i in np.argsort(distances, kind="stable")[:PER_KIND]]
    gaps = np.abs(np.asarray(scored_returns, dtype=np.float64) - predicted)
    rest = [int(i) for i in np.argsort(gaps, kind="stable") if int(i) not in by_path]
    chosen = [(i, "path", float(distances[i])) for i in by_path]
    chosen += [(i, "return", float(gaps[i])) for i in rest[:PER_KIND]]
    return [
        Reference(int(scored_ids[i]), float(scored_scores[i]), kind, distance)
        for i, kind, distance in chosen
    ]


def references_for(
    episodes: Sequence[tuple[int, np.ndarray, np.ndarray]],
    scored: ScoredSet,
    labels: Sequence[str],
    predicted_return: Callable[[np.ndarray, np.ndarray], float],
) -> list[list[Reference]]:
    """References for each (trajectory id, states, actions) of a round, among `scored` (the
    buffer's `scored()`: every trajectory whose current answer is a score) but the episode
    itself, which a round asked again (`--recheck-scores`) finds scored."""
    ids = [int(i) for i in scored.ids]
    paths = [fingertip_path(states, labels) for states in scored.states]
    returns = [predicted_return(s, a) for s, a in zip(scored.states, scored.actions)]
    scores = [float(score) for score in scored.scores]
    references = []
    for own, states, actions in episodes:
        others = [k for k, i in enumerate(ids) if i != own]
        references.append(
            choose_references(
                fingertip_path(states, labels),
                predicted_return(states, actions),
                [ids[k] for k in others],
                [paths[k] for k in others],
                [returns[k] for k in others],
                [scores[k] for k in others],
            )
        )
    return references
