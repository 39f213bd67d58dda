"""Hard, soft and adaptive labels, with clean and noisy scores, on the synthetic problem.

    python benchmarks/label_noise.py [--seeds 5] [--width 64]
        [--steps 200,1000,2000] [--noise 0.8]

The problem is `custom_behaviors.reward_learning.synthetic_scores`' (100 scored trajectories,
200 held out). For each seed (it seeds the net's weights and the score noise), each label mode
trains a fresh
reward model on the clean scores and on noisy ones (N(s, noise), half points, clipped to
0-10), with the paper's priority pair sampling, and prints the reward fidelity (Kendall tau of
the held-out returns against the true ones) after each number of gradient steps in --steps:
mean and standard deviation over seeds, then adaptive minus hard per seed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.synthetic_scores import ACTION_DIM, STATE_DIM, make_problem
from custom_behaviors.training.summary import format_table

MODES = ("hard", "soft", "adaptive")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument(
        "--width", type=int, default=64, help="hidden layer width, 3 layers (paper: 256)"
    )
    parser.add_argument(
        "--steps", default="200,1000,2000", help="gradient steps at which to measure"
    )
    parser.add_argument("--noise", type=float, default=0.8, help="score noise variance sigma^2")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    checkpoints = sorted(int(step) for step in args.steps.split(","))
    problem = make_problem()
    tau: dict[tuple[str, str, int], list[float]] = {}
    started = time.perf_counter()
    for seed in range(args.seeds):
        kinds = {
            "clean": problem.scores,
            "noisy": problem.noisy_scores(args.noise, seed=100 + seed),
        }
        for mode in MODES:
            for kind, scores in kinds.items():
                config = RewardModelConfig(
                    hidden_sizes=(args.width,) * 3, label_mode=mode, seed=seed
                )
                model = RewardModel(STATE_DIM, ACTION_DIM, config)
                rng, done = np.random.default_rng(seed), 0
                for step in checkpoints:
                    model.update(problem.scored_set(scores), step - done, rng)
                    done = step
                    tau.setdefault((mode, kind, step), []).append(problem.fidelity(model))
        print(f"seed {seed} done, {time.perf_counter() - started:.0f} s", flush=True)

    print(
        f"\nreward fidelity (Kendall tau, 200 held-out trajectories), 3 x {args.width} net, "
        f"{args.seeds} seeds, noise sigma^2 {args.noise:g}"
    )
    rows = [
        (
            mode,
            kind,
            *(
                f"{np.mean(tau[mode, kind, s]):.3f} +- {np.std(tau[mode, kind, s]):.3f}"
                for s in checkpoints
            ),
        )
        for kind in ("clean", "noisy")
        for mode in MODES
    ]
    print(format_table(("labels", "scores", *(f"{s} steps" for s in checkpoints)), rows))
    print("\nadaptive minus hard, per seed")
    rows = [
        (
            kind,
            f"{s} steps",
            " ".join(
                f"{a - h:+.3f}" for a, h in zip(tau["adaptive", kind, s], tau["hard", kind, s])
            ),
            f"{np.mean(tau['adaptive', kind, s]) - np.mean(tau['hard', kind, s]):+.3f}",
        )
        for kind in ("clean", "noisy")
        for s in checkpoints
    ]
    print(format_table(("scores", "trained", "per seed", "mean"), rows))


if __name__ == "__main__":
    main()
