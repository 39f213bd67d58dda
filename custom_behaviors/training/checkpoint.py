"""A run's resume point, RUN/checkpoint/: the agent, its replay buffer, r_theta, and state.json.

`CheckpointState` is state.json as one typed record. Each component writes its own part
(`state_dict()`): the feedback loop (episode counter, query rng, schedule), the learned reward
(scaling, liveness) and an imperfect teacher (its noise generator). The trainer keeps only
what is its own (steps, wall time, evaluations, the early-stop streak).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

AGENT_FILE = "agent.zip"
REPLAY_BUFFER_FILE = "replay_buffer.npz"  # the filled rows only: replay_checkpoint
PICKLED_REPLAY_BUFFER_FILE = "replay_buffer.pkl"  # SB3's whole-capacity pickle, in older runs
REWARD_MODEL_FILE = "reward_model.pt"
STATE_FILE = "state.json"
STATE_FORMAT = 2  # 1: the flat keys written before components kept their own state


@dataclass(frozen=True)
class CheckpointState:
    env_steps: int
    wall_seconds: float
    evaluations: int  # evaluations so far: which one is recorded next
    satisfied_streak: int  # evaluations in a row that met the stop threshold
    loop: dict[str, Any]  # FeedbackLoop.state_dict()
    reward: dict[str, Any]  # LearnedReward.state_dict()
    teacher: dict[str, Any] | None  # the imperfect teacher's state_dict(), None for a plain one
    confirm_at: int | None = None  # env steps of the evaluation due to confirm a met threshold
    format: int = STATE_FORMAT

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, values: dict[str, Any]) -> CheckpointState:
        if values.get("format") == STATE_FORMAT:
            return cls(**values)
        # Format 1 (runs from before): the same facts under flat names; some came later.
        return cls(
            env_steps=values["env_steps"],
            wall_seconds=values["wall_seconds"],
            evaluations=values["evaluations"],
            satisfied_streak=0,
            loop={
                "episode_index": values["episode_index"],
                "rng": values["rng"],
                "schedule": {
                    "stage": values["stage"],
                    "episodes_since_round": values["episodes_since_round"],
                },
            },
            reward={
                "trained": values["reward_trained"],
                "offset": values.get("reward_offset", 0.0),
                "scale": values.get("reward_scale", 1.0),
            },
            teacher={"rng": values["noise_rng"]} if "noise_rng" in values else None,
        )


def read_state(folder: Path) -> CheckpointState:
    return CheckpointState.from_json(json.loads((folder / STATE_FILE).read_text()))
