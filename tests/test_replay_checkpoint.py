"""The compact replay-buffer checkpoint: only the filled rows are written, and loading them
gives back the buffer SB3's own pickle would."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from custom_behaviors.errors import UserError
from custom_behaviors.training.replay_checkpoint import load_replay_buffer, save_replay_buffer
from custom_behaviors.training.state_entropy import EntropyReplayBuffer

FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def agent(capacity: int, **kwargs: object) -> SAC:
    env = gym.make("Pendulum-v1")
    return SAC("MlpPolicy", env, buffer_size=capacity, seed=0, device="cpu", **kwargs)


def fill(model: SAC, transitions: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(transitions):
        obs, next_obs = rng.normal(size=(2, 1, 3)).astype(np.float32)
        done = rng.random() < 0.1
        model.replay_buffer.add(
            obs,
            next_obs,
            rng.uniform(-2, 2, size=(1, 1)),
            rng.normal(size=1),
            np.array([done]),
            [{"TimeLimit.truncated": bool(done and rng.random() < 0.5)}],
        )


def assert_same_buffer(a: SAC, b: SAC) -> None:
    first, second = a.replay_buffer, b.replay_buffer
    assert (first.pos, first.full) == (second.pos, second.full)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


@pytest.mark.parametrize("transitions", [0, 37, 64, 150])  # empty, part-filled, just full, wrapped
def test_a_saved_buffer_loads_back_row_for_row(tmp_path: Path, transitions: int) -> None:
    original = agent(64)
    fill(original, transitions)
    save_replay_buffer(original.replay_buffer, tmp_path / "buffer.npz")
    restored = agent(64)
    load_replay_buffer(restored, tmp_path / "buffer.npz")
    assert_same_buffer(original, restored)
    # SB3's pickle of the same buffer loads to the same thing.
    original.save_replay_buffer(tmp_path / "buffer.pkl")
    pickled = agent(64)
    pickled.load_replay_buffer(tmp_path / "buffer.pkl")
    assert_same_buffer(pickled, restored)


def test_only_the_filled_rows_reach_the_disk(tmp_path: Path) -> None:
    model = agent(100_000)
    fill(model, 10)
    save_replay_buffer(model.replay_buffer, tmp_path / "buffer.npz")
    with np.load(tmp_path / "buffer.npz") as saved:
        assert all(len(saved[name]) == 10 for name in FIELDS)
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    # 10 rows against 100,000: the pickle carries the capacity, the checkpoint does not.
    assert (tmp_path / "buffer.npz").stat().st_size * 100 < (tmp_path / "buffer.pkl").stat().st_size


def test_the_entropy_buffer_keeps_its_running_std(tmp_path: Path) -> None:
    original = agent(64, replay_buffer_class=EntropyReplayBuffer)
    fill(original, 20)
    original.replay_buffer.entropy_stats.update(np.array([1.0, 3.0, 8.0]))
    save_replay_buffer(original.replay_buffer, tmp_path / "buffer.npz")
    restored = agent(64, replay_buffer_class=EntropyReplayBuffer)
    load_replay_buffer(restored, tmp_path / "buffer.npz")
    assert_same_buffer(original, restored)
    before, after = original.replay_buffer.entropy_stats, restored.replay_buffer.entropy_stats
    assert (after.count, after.mean, after.var) == (before.count, before.mean, before.var)


def test_another_capacity_or_a_damaged_file_is_refused_by_name(tmp_path: Path) -> None:
    model = agent(64)
    fill(model, 10)
    save_replay_buffer(model.replay_buffer, tmp_path / "buffer.npz")
    with pytest.raises(UserError, match="holds 64 transitions at most.*buffer_size is 32"):
        load_replay_buffer(agent(32), tmp_path / "buffer.npz")
    (tmp_path / "damaged.npz").write_bytes(b"not a checkpoint")
    with pytest.raises(UserError, match="damaged.npz could not be read"):
        load_replay_buffer(agent(64), tmp_path / "damaged.npz")
