"""The replay buffer in a checkpoint: only the transitions it holds, not its capacity.

SB3's `save_replay_buffer` pickles the whole preallocated buffer. At the default capacity of
1e6 transitions that is 236 MB per checkpoint for this env, whether the run has taken 1,000
steps or 100,000 (numpy's zeros are lazy in memory, but not on disk). Here the filled rows go
into one .npz, so a checkpoint grows with the run: ~24 MB at 100k steps. Loading copies them
into the agent's freshly built buffer of the configured capacity, so training goes on exactly
as from SB3's pickle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from custom_behaviors.errors import UserError

REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def filled_rows(buffer: ReplayBuffer) -> int:
    """Transitions the buffer holds: its capacity once it has wrapped, else its write position."""
    return buffer.buffer_size if buffer.full else buffer.pos


def save_replay_buffer(buffer: ReplayBuffer, path: Path) -> None:
    if buffer.optimize_memory_usage:
        raise UserError("the compact checkpoint needs next_observations; do not optimise memory")
    rows = filled_rows(buffer)
    arrays = {name: getattr(buffer, name)[:rows] for name in REPLAY_ARRAYS}
    stats = getattr(buffer, "entropy_stats", None)  # PEBBLE's buffer: its running std
    if stats is not None:
        arrays["entropy_stats"] = np.array([stats.count, stats.mean, stats.var])
    with path.open("wb") as file:  # a file object: np.savez would append .npz to a path
        np.savez(file, capacity=buffer.buffer_size, pos=buffer.pos, full=buffer.full, **arrays)


def load_replay_buffer(agent: OffPolicyAlgorithm, path: Path) -> None:
    """Fill `agent.replay_buffer` (built at the configured capacity) from `path`."""
    buffer = agent.replay_buffer
    try:
        with np.load(path) as saved:
            capacity, pos, full = int(saved["capacity"]), int(saved["pos"]), bool(saved["full"])
            if capacity != buffer.buffer_size:
                # The write position wraps at the capacity: another capacity would reorder it.
                raise UserError(
                    f"the replay buffer in {path} holds {capacity} transitions at most, but this "
                    f"run's buffer_size is {buffer.buffer_size}"
                )
            for name in REPLAY_ARRAYS:
                rows = saved[name]
                getattr(buffer, name)[: len(rows)] = rows
            if "entropy_stats" in saved and hasattr(buffer, "entropy_stats"):
                stats = buffer.entropy_stats
                stats.count, stats.mean, stats.var = (float(v) for v in saved["entropy_stats"])
    except (OSError, ValueError, KeyError, EOFError) as error:
        raise UserError(f"the replay buffer checkpoint {path} could not be read: {error}") from None
    buffer.pos, buffer.full = pos, full
