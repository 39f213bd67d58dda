"""Reward-model speed: gradient steps per second and relabelling throughput, 1 and 2 threads.

    python benchmarks/reward_speed.py [--threads 1 2] [--transitions 1000000]

Update: the default r_theta (3 x 256, state input, obs_dim 26), batches of 128 pairs of
100-step trajectories drawn by priority from a scoring buffer of --trajectories (each
trajectory of a batch is run through the net once, so a small buffer means fewer rows).
Relabelling: `predict_rewards` over --transitions states, as after every reward update.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np
import torch

from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet

OBS_DIM, ACT_DIM, STEPS = 26, 4, 100


def scored_set(num_trajectories: int, rng: np.random.Generator) -> ScoredSet:
    states = [rng.normal(size=(STEPS, OBS_DIM)).astype(np.float32) for _ in range(num_trajectories)]
    actions = [np.zeros((STEPS, ACT_DIM), dtype=np.float32) for _ in range(num_trajectories)]
    scores = np.round(rng.uniform(0, 10, num_trajectories) * 2) / 2
    ids = np.arange(num_trajectories)
    return ScoredSet(ids, states, actions, scores, ["bench"] * num_trajectories)


def timed(work: Callable[[], object]) -> tuple[float, float]:
    """Wall-clock and process CPU seconds of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    work()
    return time.perf_counter() - wall, time.process_time() - cpu


def update_rate(num_trajectories: int, num_steps: int) -> tuple[float, float]:
    """Reward-model gradient steps per wall second and per CPU second."""
    rng = np.random.default_rng(0)
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig())
    scored = scored_set(num_trajectories, rng)
    model.update(scored, 2, rng)  # warm-up
    wall, cpu = timed(lambda: model.update(scored, num_steps, rng))
    return num_steps / wall, num_steps / cpu


def relabel_rate(num_transitions: int, batch_size: int) -> tuple[float, float]:
    """Transitions relabelled per wall second and per CPU second."""
    model = RewardModel(OBS_DIM, ACT_DIM, RewardModelConfig())
    # As a replay buffer holds them: (N, n_envs=1, obs_dim), handed over as a strided view.
    states = np.random.default_rng(0).normal(size=(num_transitions, 1, OBS_DIM)).astype(np.float32)
    model.predict_rewards(states[:batch_size, 0], batch_size=batch_size)  # warm-up
    wall, cpu = timed(lambda: model.predict_rewards(states[:, 0], batch_size=batch_size))
    return num_transitions / wall, num_transitions / cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--trajectories", type=int, nargs="*", default=[100, 1000])
    parser.add_argument("--update-steps", type=int, default=20)
    parser.add_argument("--transitions", type=int, default=1_000_000)
    parser.add_argument("--relabel-batches", type=int, nargs="+", default=[1024, 2048, 8192])
    args = parser.parse_args()
    print(
        f"torch {torch.__version__}, {torch.backends.cpu.get_cpu_capability()}, "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start"
    )
    print("rates per wall-clock second (per CPU second of this process in brackets)")
    for threads in args.threads:
        torch.set_num_threads(threads)
        for n in args.trajectories:
            rate, cpu_rate = update_rate(n, args.update_steps)
            print(
                f"threads {threads}: reward update, 128 pairs of {STEPS}-step trajectories from "
                f"{n} scored: {rate:.1f} steps/s ({cpu_rate:.1f})"
            )
        for batch in args.relabel_batches:
            rate, cpu_rate = relabel_rate(args.transitions, batch)
            print(
                f"threads {threads}: relabel {args.transitions:,} transitions, chunks of "
                f"{batch}: {rate:,.0f} transitions/s ({cpu_rate:,.0f}), "
                f"{args.transitions / rate:.2f} s"
            )


if __name__ == "__main__":
    main()
