"""Replay a finished run's scored episodes through noise, and ask how well r_theta still ranks.

    python benchmarks/score_replay.py RUN_DIR [RUN_DIR ...] [--noise gauss:0.8]
        [--variants default,clean,uniform] [--max-scores 150] [--noise-seeds 2]

Each RUN_DIR is a finished `custom-behaviors train` run of a teacher without imperfections, so
its scores.sqlite holds real episodes of a learning policy with the teacher's exact scores. The
replay feeds those episodes, in the order they were scored, to a fresh reward model as the
loop does (rounds of `--round` scores, `--updates` Adam steps after each), but with the scores
passed through `--noise` (the teacher models of `--teacher-noise`). After each round it
measures the reward fidelity that matters to the policy: the Kendall tau of r_theta's returns
against the exact scores on the next `--ahead` episodes, which the model has not seen.

Variants (one reward model each, the run's own settings unless named; join with "+" to
combine, e.g. clean+updates20):
- default: the loop's reward model (adaptive labels, priority pairs);
- clean: the same, on the exact scores (what the noise costs);
- uniform, hard: uniform pair sampling; hard labels;
- updates20: 20 Adam steps a round instead of 100;
- fit97: a round's steps stop once the last 10 ordered 97% of their decided pairs and their
  loss stopped falling (`--reward-fit-accuracy 0.97`);
- decay: AdamW with weight decay 0.01 (not a product setting);
- ensemble3: the mean return of three reward models seeded apart;
- probit: labels P(j > i) = Phi((s_j - s_i) / (sqrt(2) sigma)), sigma = 0.89 (gauss:0.8's),
  the chance that the exact scores order the pair as the noisy ones do (not a product
  setting: the replay swaps the reward model's label function).
Prints the mean tau over rounds and at three points per variant, over runs x noise seeds, and
the Adam steps a round took (fewer than --updates where fit97 stopped them).
`--scale` replays a teacher that scores the same episodes on a wider scale (linear, clipped);
`--log-spread K` one whose scale is 10 ln(1 + K s / 10) / ln(1 + K) of the run's score s, which
keeps the order of every pair (benchmarks/teachers/tip_vertical_wide.py is K = 20).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch
from scipy import special

from custom_behaviors.reward_learning import reward_model
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.reward_learning.scoring_records import ScoredSet
from custom_behaviors.teacher import load_teacher
from custom_behaviors.teacher_models import ImperfectTeacher
from custom_behaviors.training.summary import format_table

CHANGES = (
    "default",
    "clean",
    "uniform",
    "hard",
    "updates20",
    "fit97",
    "decay",
    "ensemble3",
    "probit",
)
PROBIT_SIGMA = 0.89  # gauss:0.8's standard deviation


def probit_label_pairs(scores_i: np.ndarray, scores_j: np.ndarray, *_: object) -> np.ndarray:
    """(N, 2) labels: P(j > i) if both scores carry Gaussian noise of SD PROBIT_SIGMA."""
    mu_j = special.ndtr((scores_j - scores_i) / (np.sqrt(2.0) * PROBIT_SIGMA))
    return np.stack([1.0 - mu_j, mu_j], axis=-1)


def log_spread(scores: np.ndarray, k: float) -> np.ndarray:
    """Scores s on 0-10 as 10 ln(1 + k s / 10) / ln(1 + k): the same order, the low end spread
    (benchmarks/teachers/tip_vertical_wide.py's map, k = 20)."""
    return 10.0 * np.log1p(k * scores / 10.0) / np.log1p(k)


def noisy_scores(scores: np.ndarray, teacher: str, noise: str, seed: int) -> np.ndarray:
    """The exact scores through the imperfections, with the product's own noise models."""
    imperfect = ImperfectTeacher(load_teacher(teacher), noise, seed=seed)
    given = [imperfect.imperfect(float(score)) for score in scores]
    return np.asarray([np.nan if score is None else score for score in given])


@contextlib.contextmanager
def swapped_labels(probit: bool) -> Iterator[None]:
    """The reward model's label function as probit_label_pairs while inside, if `probit`."""
    if not probit:
        yield
        return
    saved = reward_model.label_pairs
    reward_model.label_pairs = probit_label_pairs
    try:
        yield
    finally:
        reward_model.label_pairs = saved


def replay(
    scored: ScoredSet,
    exact: np.ndarray,
    given: np.ndarray,
    variant: str,
    config: RewardModelConfig,
    args: argparse.Namespace,
    seed: int,
) -> list[tuple[int, float, float]]:
    """(scores seen, tau on the next --ahead episodes, Adam steps taken) after each round."""
    obs_dim, act_dim = scored.states[0].shape[1], scored.actions[0].shape[1]
    changes = set(variant.split("+"))
    if "uniform" in changes:
        config = dataclasses.replace(config, pair_sampling="uniform")
    if "hard" in changes:
        config = dataclasses.replace(config, label_mode="hard")
    if "fit97" in changes:
        config = dataclasses.replace(config, fit_accuracy=0.97)
    copies = 3 if "ensemble3" in changes else 1
    models = [
        RewardModel(obs_dim, act_dim, dataclasses.replace(config, seed=seed + 1000 * k))
        for k in range(copies)
    ]
    if "decay" in changes:
        for m in models:
            m.optimizer = torch.optim.AdamW(m.net.parameters(), lr=config.lr, weight_decay=0.01)
    updates = 20 if "updates20" in changes else args.updates
    rng = np.random.default_rng(seed)
    answered = np.flatnonzero(~np.isnan(given))
    out = []
    last = min(args.max_scores, len(exact) - args.ahead)
    for seen in range(args.round, last + 1, args.round):
        train = answered[answered < seen]
        if len(train) < 2:
            continue
        with swapped_labels("probit" in changes):
            taken = [m.update(scored.select(train, given), updates, rng)["steps"] for m in models]
        ahead = np.arange(seen, seen + args.ahead)
        states = [scored.states[i] for i in ahead]
        actions = [scored.actions[i] for i in ahead]
        returns = np.mean([m.predict_returns(states, actions) for m in models], axis=0)
        out.append((seen, kendall_tau_b(returns, exact[ahead]), float(np.mean(taken))))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--noise", default="gauss:0.8")
    parser.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="multiply the exact scores by this, clipped at 10, before the noise: the same "
        "teacher on a wider scale",
    )
    parser.add_argument(
        "--log-spread",
        type=float,
        default=0.0,
        help="map the exact scores s to 10 ln(1 + K s / 10) / ln(1 + K) before the noise "
        "(tip_vertical_wide's K = 20); 0: no map",
    )
    parser.add_argument("--variants", default="default,clean,uniform")
    parser.add_argument("--max-scores", type=int, default=150)
    parser.add_argument("--round", type=int, default=5)
    parser.add_argument("--ahead", type=int, default=25)
    parser.add_argument("--updates", type=int, default=100)
    parser.add_argument("--noise-seeds", type=int, default=2)
    parser.add_argument("--first-noise-seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.log_spread < 0 or (args.log_spread and args.scale != 1.0):
        parser.error("--log-spread K: expected K > 0, and not with --scale")
    variants = args.variants.split(",")
    unknown = sorted({c for v in variants for c in v.split("+")} - set(CHANGES))
    if unknown:
        parser.error(f"unknown variants {unknown}; expected some of {', '.join(CHANGES)}")
    taus: dict[str, list[list[tuple[int, float, float]]]] = {v: [] for v in variants}
    started = time.perf_counter()
    for run in args.runs:
        settings = json.loads((run / "config.json").read_text())
        if settings.get("teacher_noise"):
            parser.error(f"{run}: its teacher had imperfections ({settings['teacher_noise']})")
        config = RewardModelConfig(
            input=settings["reward_input"],
            label_mode=settings["label_mode"],
            pair_sampling=settings["pair_sampling"],
        )
        with ScoringBuffer(run / "scores.sqlite") as buffer:
            scored = buffer.scored()
        exact = np.minimum(scored.scores * args.scale, 10.0)
        if args.log_spread:
            exact = log_spread(exact, args.log_spread)
        for noise_seed in range(args.first_noise_seed, args.first_noise_seed + args.noise_seeds):
            given = noisy_scores(exact, settings["teacher"], args.noise, seed=noise_seed)
            for variant in variants:
                scores = exact if "clean" in variant.split("+") else given
                taus[variant].append(
                    replay(scored, exact, scores, variant, config, args, settings["seed"])
                )
                print(
                    f"{run.name} noise seed {noise_seed} {variant}: mean tau "
                    f"{np.mean([t for _, t, _ in taus[variant][-1]]):.3f}, "
                    f"{np.mean([k for _, _, k in taus[variant][-1]]):.0f} steps a round "
                    f"({time.perf_counter() - started:.0f} s)",
                    flush=True,
                )
    scale = f"log-spread {args.log_spread:g}" if args.log_spread else f"x{args.scale:g}"
    marks = sorted({seen for curves in taus.values() for c in curves for seen, _, _ in c})
    points = [marks[len(marks) // 4], marks[len(marks) // 2], marks[-1]]
    rows = []
    for variant, curves in taus.items():
        means = [np.mean([t for _, t, _ in c]) for c in curves]
        at = [[{seen: t for seen, t, _ in c}.get(p, np.nan) for c in curves] for p in points]
        steps = np.mean([k for c in curves for _, _, k in c])
        rows.append(
            (
                variant,
                f"{np.mean(means):.3f} +- {np.std(means):.3f}",
                *(f"{np.nanmean(a):.3f}" for a in at),
                f"{steps:.0f}",
            )
        )
    print(
        f"\nKendall tau of r_theta's returns against the exact scores of the next {args.ahead} "
        f"episodes, noise {args.noise}, scores {scale}, {len(args.runs)} runs x "
        f"{args.noise_seeds} noise seeds"
    )
    header = ("variant", "mean over rounds", *(f"at {p} scores" for p in points), "steps a round")
    print(format_table(header, rows))


if __name__ == "__main__":
    main()
