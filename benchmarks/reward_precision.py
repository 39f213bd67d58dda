"""r_theta's training in fp32 against bf16 autocast: update speed and reward fidelity.

    python benchmarks/reward_precision.py [--seeds 3] [--steps 300] [--threads 1]

On the synthetic problem of `custom_behaviors.reward_learning.synthetic_scores` (100 scored
trajectories of 50-100 steps, 200 held out), the paper's r_theta (3 x 256, adaptive labels,
priority pairs) trains from the same seed in each precision, on clean scores and on noisy ones
(sigma^2 0.8, half points). The two precisions alternate update by update, so a busy machine
slows both alike. Prints, per precision: gradient steps per second, and the reward fidelity
(Kendall tau of held-out returns against the true ones), mean and standard deviation over seeds.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.reward_net import PRECISIONS, native_bf16
from custom_behaviors.reward_learning.synthetic_scores import ACTION_DIM, STATE_DIM, make_problem
from custom_behaviors.training.summary import format_table

CHUNK = 25  # gradient steps per timed update; the precisions take turns chunk by chunk


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300, help="gradient steps per model")
    parser.add_argument("--noise", type=float, default=0.8, help="score noise variance sigma^2")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"native bf16 on this CPU: {native_bf16()}; {args.threads} torch thread(s)")
    problem = make_problem()
    seconds = dict.fromkeys(PRECISIONS, 0.0)
    tau: dict[tuple[str, str], list[float]] = {}
    for seed in range(args.seeds):
        kinds = {
            "clean": problem.scores,
            "noisy": problem.noisy_scores(args.noise, seed=100 + seed),
        }
        for kind, scores in kinds.items():
            scored = problem.scored_set(scores)
            models = {
                p: RewardModel(STATE_DIM, ACTION_DIM, RewardModelConfig(precision=p, seed=seed))
                for p in PRECISIONS
            }
            rngs = {p: np.random.default_rng(seed) for p in PRECISIONS}
            for _ in range(0, args.steps, CHUNK):
                for precision, model in models.items():
                    started = time.perf_counter()
                    model.update(scored, CHUNK, rngs[precision])
                    seconds[precision] += time.perf_counter() - started
            for precision, model in models.items():
                tau.setdefault((precision, kind), []).append(problem.fidelity(model))
        print(f"seed {seed} done", flush=True)

    steps_each = args.seeds * 2 * (args.steps // CHUNK) * CHUNK
    rows = [
        (
            precision,
            f"{steps_each / seconds[precision]:.1f}",
            *(
                f"{np.mean(tau[precision, kind]):.3f} +- {np.std(tau[precision, kind]):.3f}"
                for kind in ("clean", "noisy")
            ),
        )
        for precision in PRECISIONS
    ]
    print(
        f"\n3 x 256 r_theta, {args.steps} steps of 128 pairs, {args.seeds} seeds; "
        f"fidelity on 200 held-out trajectories"
    )
    print(format_table(("precision", "steps/s", "fidelity, clean", "fidelity, noisy"), rows))
    print(f"bf16 / fp32 speed: {seconds['fp32'] / seconds['bf16']:.2f}x")
    for kind in ("clean", "noisy"):
        gaps = np.subtract(tau["bf16", kind], tau["fp32", kind])
        print(f"bf16 minus fp32 fidelity, {kind}, per seed: " + " ".join(f"{g:+.3f}" for g in gaps))


if __name__ == "__main__":
    main()
