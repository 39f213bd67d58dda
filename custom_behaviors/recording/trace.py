"""What a recording shows of one episode: the learned per-step reward beside the teacher's intent.

An `EpisodeTrace` is the unit every other module of the package passes around: the writer draws
it, the sidecar stores it, the viewer merges it. Each trace lives under its own entity root
`/<recording name>/episode_<k>` (`trace_root`), so traces from several recordings sit side by
side in one merged view.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.teacher import ScriptedTeacher, Teacher


@dataclass(frozen=True)
class EpisodeTrace:
    """One finished episode with the learned reward and the teacher's intent at each step."""

    label: str  # e.g. "eval 20000 steps / episode 3"
    teacher: str  # the teacher whose scores trained the reward (and whose intent is shown)
    episode: EpisodeRecord
    learned_reward: np.ndarray  # (T,) r_theta per step
    # (T,) the teacher's per-step intent in [0, 1]; None for a teacher that has none to show
    # (a person at the scoring page): the recording then shows the learned reward alone.
    intent: np.ndarray | None


def traces_for_episodes(
    episodes: Sequence[EpisodeRecord],
    teacher: ScriptedTeacher | Teacher,
    learned_reward: Callable[[EpisodeRecord], np.ndarray],
    label_prefix: str,
) -> list[EpisodeTrace]:
    """One trace per episode, labelled "<label_prefix> / episode <k>".

    Args:
        episodes: the finished episodes, in the order their roots will be numbered.
        teacher: the teacher the reward learned from; a scripted one's per-step intent is shown
            beside the reward, any other's episodes show the learned reward alone.
        learned_reward: the episode's (T,) r_theta, one value per step (raw, not standardized:
            the plots fit it to the intent's scale anyway).
        label_prefix: what the episodes share, e.g. "eval 20000 steps".
    """
    return [
        EpisodeTrace(
            label=f"{label_prefix} / episode {index}",
            teacher=teacher.name,
            episode=episode,
            learned_reward=learned_reward(episode),
            intent=teacher.intent(episode) if isinstance(teacher, ScriptedTeacher) else None,
        )
        for index, episode in enumerate(episodes)
    ]


def check_trace(trace: EpisodeTrace) -> None:
    """Raise ValueError if the trace's arrays do not give one finite value per step."""
    steps = len(trace.episode)
    for name in ("learned_reward", "intent"):
        if getattr(trace, name) is None and name == "intent":
            continue
        values = np.asarray(getattr(trace, name))
        if values.shape != (steps,) or not np.all(np.isfinite(values)):
            raise ValueError(
                f"trace {trace.label!r}: {name} must hold one finite value per step, shape "
                f"({steps},); got shape {values.shape}"
            )


def entity_part(name: str) -> str:
    """`name` as one plain entity-path part (letters, digits, '_', '-')."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", name).strip("_") or "recording"


def trace_root(recording_name: str, index: int) -> str:
    """The entity root of trace `index` of the recording called `recording_name`."""
    return f"/{entity_part(recording_name)}/episode_{index}"
