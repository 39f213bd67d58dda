"""Off-policy agents from stable-baselines3 (and sb3-contrib), built from one config.

The method fits any off-policy algorithm (the paper's claim), so the agent is the library's,
unforked: the learned reward reaches it through the env wrapper and replay-buffer relabelling.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from custom_behaviors.errors import UserError
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.replay_checkpoint import filled_rows
from custom_behaviors.training.rewards import LearnedReward

# sb3-contrib's, by --algorithm name. CrossQ (Bhatt et al. 2024) has no target networks and puts
# batch norm in its critic; its own sizes (a 1024-wide critic) cost 8x SAC's update here, so it
# gets make_agent's widths like the others (benchmarks/sac_speed.py: 0.74x SB3 SAC's env steps/s).
CONTRIB_ALGORITHMS = {"tqc": "TQC", "crossq": "CrossQ"}
NO_TARGET_NETWORKS = ("crossq",)  # no tau to give


def algorithm_class(name: str) -> type[OffPolicyAlgorithm]:
    if name == "sac":
        # SB3's SAC with the same update and less overhead around it (env steps/s 1.1-1.3x at
        # one thread, 1.08x at two: benchmarks/sac_speed.py); it reads and writes SB3 SAC
        # checkpoints.
        from custom_behaviors.training.lean_sac import LeanSAC

        return LeanSAC
    if name == "td3":
        from stable_baselines3 import TD3

        return TD3
    if name in CONTRIB_ALGORITHMS:
        try:
            import sb3_contrib
        except ImportError:
            raise UserError(
                f"--algorithm {name} needs sb3-contrib: pip install 'custom-behaviors[contrib]'"
            ) from None
        return getattr(sb3_contrib, CONTRIB_ALGORITHMS[name])
    raise UserError(f"unknown algorithm {name!r}; expected sac, td3, tqc or crossq")


def make_agent(config: TrainConfig, env: gym.Env | object) -> OffPolicyAlgorithm:
    """A fresh agent with the paper's settings.

    gamma 0.99, tau 0.005, lr 3e-4, batch 256, hidden layers 256x256.
    """
    agent = algorithm_class(config.algorithm)("MlpPolicy", env, **agent_settings(config, env))
    return with_config_precision(without_sb3_log(agent), config)


def with_config_precision(agent: BaseAlgorithm, config: TrainConfig) -> BaseAlgorithm:
    """The run's --sac-precision on a LeanSAC (the config refuses bf16 for the others)."""
    if hasattr(agent, "update_precision"):
        agent.update_precision = config.sac_precision
    return agent


def without_sb3_log(agent: BaseAlgorithm) -> BaseAlgorithm:
    """Give the agent a logger that writes nothing. Unasked, SB3's `learn` makes an empty
    /tmp/SB3-<time> folder for every agent; a run's own log is its metrics.jsonl."""
    agent.set_logger(Logger(folder=None, output_formats=[]))
    return agent


def agent_settings(config: TrainConfig, env: gym.Env | object) -> dict[str, Any]:
    """The keyword arguments `make_agent` gives the algorithm (benchmarks reuse them)."""
    # Fused Adam: ~10% more env steps per second than SB3's default Adam here (measured on
    # Pendulum, 2 cores; DESIGN.md's speed facts).
    policy_kwargs = {
        "net_arch": [config.net_width, config.net_width],
        "optimizer_kwargs": {"fused": True},
    }
    kwargs = dict(
        learning_rate=config.learning_rate,
        buffer_size=config.buffer_size,
        batch_size=config.batch_size,
        tau=config.tau,
        gamma=config.gamma,
        learning_starts=config.warmup_steps,
        policy_kwargs=policy_kwargs,
        seed=config.seed,
        verbose=0,
        device="cpu",
    )
    if config.feedback == "preferences" and config.pretrain_steps > 0:
        # PEBBLE's pre-training samples a k-NN state-entropy reward from the buffer.
        from custom_behaviors.training.state_entropy import EntropyReplayBuffer

        kwargs["replay_buffer_class"] = EntropyReplayBuffer
    if config.algorithm in NO_TARGET_NETWORKS:
        del kwargs["tau"]
    if config.algorithm == "td3":
        action_dim = env.action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(action_dim), 0.1 * np.ones(action_dim))
    return kwargs


def load_agent(config: TrainConfig, path: Path, env: gym.Env | object) -> BaseAlgorithm:
    try:
        agent = algorithm_class(config.algorithm).load(path, env=env, device="cpu")
    except (OSError, ValueError, KeyError, EOFError) as error:
        raise UserError(f"the agent checkpoint {path} could not be read: {error}") from None
    # The logger is not part of a checkpoint; the precision is the config's, as when made.
    return with_config_precision(without_sb3_log(agent), config)


def relabel_replay_buffer(buffer: ReplayBuffer, reward: LearnedReward) -> int:
    """Overwrite every stored reward with the learned one (PEBBLE); returns how many."""
    count = filled_rows(buffer)
    if count == 0:
        return 0
    if buffer.optimize_memory_usage:
        raise UserError(
            "relabelling needs the replay buffer's next_observations; do not optimise its memory"
        )
    states = buffer.next_observations[:count, 0]
    buffer.rewards[:count, 0] = reward.predict_rewards(states, buffer.actions[:count, 0])
    return count
