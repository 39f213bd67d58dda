"""r_theta's training in fp32 against bf16 autocast: update speed and what the model learns.

    python benchmarks/reward_precision.py [--seeds 3] [--steps 300] [--threads 1]
    python benchmarks/reward_precision.py --scores RUN/scores.sqlite [--seeds 3]

The paper's r_theta (3 x 256, adaptive labels, priority pairs) trains from the same seed and the
same pair draws in each precision, the two taking turns every 25 gradient steps so that a busy
machine slows both alike. Data:

- by default, the synthetic problem of `custom_behaviors.reward_learning.synthetic_scores`
  (100 scored trajectories of 50-100 steps, 200 held out, a known per-step reward), on clean
  scores and on noisy ones (sigma^2 --noise, half points); fidelity is the Kendall tau of
  held-out returns against the true ones;
- with --scores, a real run's scoring buffer: training on every other scored episode, fidelity
  is the Kendall tau of the others' returns against their scores.

Prints gradient steps per second per precision, the fidelity per seed, and the correlation of
the two models' per-step rewards on the held-out steps.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from custom_behaviors.precision import PRECISIONS, native_bf16
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet, ScoringBuffer
from custom_behaviors.reward_learning.synthetic_scores import ACTION_DIM, make_problem
from custom_behaviors.training.summary import format_table

CHUNK = 25  # gradient steps per timed update; the precisions take turns chunk by chunk


def datasets(
    args: argparse.Namespace, seed: int
) -> dict[str, tuple[ScoredSet, ScoredSet, np.ndarray]]:
    """name -> (training set, held-out set, the held-out set's true returns or scores)."""
    if args.scores is not None:
        scored = ScoringBuffer(args.scores).scored()
        index = np.arange(len(scored))
        held_out = scored.select(index[1::2])
        return {
            args.scores.parent.name or "run": (
                scored.select(index[::2]),
                held_out,
                held_out.scores,
            )
        }
    problem = make_problem()
    test = problem.test
    held_out = ScoredSet(
        np.arange(len(test)),
        test,
        [np.zeros((len(s), ACTION_DIM), np.float32) for s in test],
        problem.test_returns,
        ["synthetic"] * len(test),
    )
    noisy = problem.noisy_scores(args.noise, seed=100 + seed)
    return {
        "synthetic, clean": (problem.scored_set(), held_out, problem.test_returns),
        "synthetic, noisy": (problem.scored_set(noisy), held_out, problem.test_returns),
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300, help="gradient steps per model")
    parser.add_argument("--noise", type=float, default=0.8, help="synthetic score noise sigma^2")
    parser.add_argument("--scores", type=Path, help="a run's scores.sqlite instead")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"native bf16 on this CPU: {native_bf16()}; {args.threads} torch thread(s)")
    seconds = dict.fromkeys(PRECISIONS, 0.0)
    steps_each = 0
    rows = []
    for seed in range(args.seeds):
        for name, (train, held_out, truth) in datasets(args, seed).items():
            obs_dim, act_dim = train.states[0].shape[1], train.actions[0].shape[1]
            models = {
                p: RewardModel(obs_dim, act_dim, RewardModelConfig(precision=p, seed=seed))
                for p in PRECISIONS
            }
            rngs = {p: np.random.default_rng(seed) for p in PRECISIONS}
            for _ in range(0, args.steps, CHUNK):
                for precision, model in models.items():
                    started = time.perf_counter()
                    model.update(train, CHUNK, rngs[precision])
                    seconds[precision] += time.perf_counter() - started
                steps_each += CHUNK
            tau = {
                p: kendall_tau_b(m.predict_returns(held_out.states), truth)
                for p, m in models.items()
            }
            steps = np.concatenate(held_out.states)
            rewards = [models[p].predict_rewards(steps) for p in PRECISIONS]
            correlation = float(np.corrcoef(*rewards)[0, 1])
            rows.append((name, seed, *(f"{tau[p]:.3f}" for p in PRECISIONS), f"{correlation:.4f}"))
        print(f"seed {seed} done", flush=True)

    print(f"\n3 x 256 r_theta, {args.steps} steps of 128 pairs a model")
    header = ("data", "seed", *(f"fidelity, {p}" for p in PRECISIONS), "per-step reward corr")
    print(format_table(header, rows))
    rates = {p: steps_each / seconds[p] for p in PRECISIONS}
    print(
        "gradient steps/s: "
        + ", ".join(f"{p} {rate:.1f}" for p, rate in rates.items())
        + f"; bf16 / fp32: {rates['bf16'] / rates['fp32']:.2f}x"
    )


if __name__ == "__main__":
    main()
