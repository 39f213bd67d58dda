"""What a checkpoint keeps, beyond each component's own state, so that a resumed run goes on
exactly as the unbroken run would have: the same seed gives the same run across a kill too.

- The process-wide random generators. SB3 draws replay batches from numpy's and SAC its
  actions from torch's, and loading an agent reseeds both (and Python's) from the run's seed.
- The training env's generator as it was before its last reset. A checkpoint comes after an
  episode's last step, when the env has already reset and drawn the next layout; the resumed
  run resets again and must draw that same layout. SB3's load also queues the run's seed for
  the next reset, which would start the layouts over: the queue is cleared.
- The action space's generator (SB3's random actions of the warm-up).
- The feedback loop's candidate episodes: a round chooses among the episodes since the last
  one (or a wider pool), and a resumed run without them would choose among fewer.

Exact when the checkpoint falls at an episode's end (every checkpoint does at the defaults:
5,000 env steps, 100 an episode) and no feedback came after it. A run killed after a later
round keeps those answers, which the unbroken run got at other moments, so it goes on from
them instead; its old candidates are then left out, so that no episode is asked about twice
(as they are when a round the kill cut short had stored episodes).
"""

from __future__ import annotations

import pickle
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.training.feedback_env import FeedbackEnv

RESUME_STATE_FILE = "resume_state.pkl"


@dataclass
class ResumeState:
    python_rng: Any  # random.getstate()
    numpy_rng: Any  # np.random.get_state()
    torch_rng: torch.Tensor  # torch.get_rng_state()
    env_rng: dict[str, Any] | None  # the training env's generator before its last reset
    action_space_rng: dict[str, Any] | None
    candidates: list[tuple[int, EpisodeRecord]]  # the feedback loop's, by episode index
    feedback_used: int  # feedback items given by the checkpoint
    stored: int = -1  # items (episodes or queries) in the feedback buffer then; -1: not kept


def capture(env: FeedbackEnv, action_space: gym.Space, loop: Any) -> ResumeState:
    """The state as it is now; `loop` is the feedback loop (scores or preferences)."""
    return ResumeState(
        python_rng=random.getstate(),
        numpy_rng=np.random.get_state(),
        torch_rng=torch.get_rng_state(),
        env_rng=env.rng_before_reset,
        action_space_rng=dict(action_space.np_random.bit_generator.state),
        candidates=list(loop.candidates),
        feedback_used=loop.feedback_used,
        stored=len(loop.buffer),
    )


def save(path: Path, state: ResumeState) -> None:
    with path.open("wb") as file:
        pickle.dump(state, file, protocol=pickle.HIGHEST_PROTOCOL)


def load(path: Path) -> ResumeState | None:
    """The state `save` wrote; None for a checkpoint written before this file existed."""
    if not path.is_file():
        return None
    try:
        with path.open("rb") as file:
            state = pickle.load(file)  # noqa: S301 - our own file, in the run's own checkpoint
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError) as error:
        raise UserError(
            f"the checkpoint's resume state {path} could not be read ({error}); move it away "
            "to resume from the rest of the checkpoint, without the exact continuation"
        ) from None
    if not isinstance(state, ResumeState):
        raise UserError(f"{path} is not a custom-behaviors resume state")
    return state


def restore(
    state: ResumeState,
    env: FeedbackEnv,
    vec_env: Any,
    action_space: gym.Space,
    loop: Any,
) -> None:
    """Put every generator back as `capture` found it, after the agent was loaded (which
    reseeds them), and the loop's candidates if nothing came after the checkpoint: no answer,
    and no episode stored by a round the kill cut short (a candidate it stored could be chosen
    again)."""
    random.setstate(state.python_rng)
    np.random.set_state(state.numpy_rng)
    torch.set_rng_state(state.torch_rng)
    # SB3's DummyVecEnv keeps the seed its load queued until the next reset; drop it, or that
    # reset would start the layouts over from the run's seed.
    vec_env._reset_seeds()
    if state.env_rng is not None:
        env.unwrapped.np_random.bit_generator.state = state.env_rng
    if state.action_space_rng is not None:
        action_space.np_random.bit_generator.state = state.action_space_rng
    if not feedback_since(state, loop):
        loop.candidates = list(state.candidates)


def feedback_since(state: ResumeState, loop: Any) -> bool:
    """Whether the feedback buffer changed after the checkpoint: an answer, a revision or a
    stored episode or query."""
    return loop.feedback_used != state.feedback_used or len(loop.buffer) != state.stored
