"""SAC from scratch on a frozen r_theta: a finished run's reward model, never updated again.

If SAC finds the style here, a learning run's failure came from the reward changing under it
(each scoring round reshapes it); if it fails here too, from SAC under that reward's shape
(issue 16 part 3, benchmarks/README.md "SAC on a frozen r_theta").

    python benchmarks/frozen_reward.py RUN OUT [--steps 40000] [--seed 0] [--no-bonus]

RUN is a run directory (a sweep trial too) with a checkpoint; its config is the new run's, with
no examples and no recordings. OUT is the new run's directory (it must not exist). Each
evaluation is printed as it comes; OUT/model.zip is the final policy, for
`benchmarks/reward_per_step.py`.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
from custom_behaviors.training.checkpoint import REWARD_MODEL_FILE, read_state
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.trainer import Trainer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run whose last reward model is frozen")
    parser.add_argument("out", type=Path, help="the new run's directory")
    parser.add_argument("--steps", type=int, default=40_000, help="env steps to train")
    parser.add_argument("--seed", type=int, default=0, help="the new run's seed")
    parser.add_argument("--no-bonus", action="store_true", help="without the exploration bonus")
    args = parser.parse_args()
    source = RunDirectory.open(args.run)
    checkpoint = source.latest_checkpoint()
    if checkpoint is None:
        raise SystemExit(f"{args.run} has no checkpoint to take r_theta from")
    config = replace(
        source.config(),
        total_steps=args.steps,
        seed=args.seed,
        example_episodes=0,
        record_every=0,
        exploration_bonus=0.0 if args.no_bonus else source.config().exploration_bonus,
    )
    trainer = Trainer(config, RunDirectory.create(args.out, config), show_progress=False)
    trainer.learned.model = load_reward_model(checkpoint / REWARD_MODEL_FILE)
    trainer.learned.load_state_dict(read_state(checkpoint).reward)  # its scaling, and live
    # Frozen: every scoring round the schedule asks for is skipped, so r_theta is never updated.
    trainer.loop.scoring_round = lambda k: None
    print(f"r_theta of {checkpoint}, frozen; {config.robot}, seed {args.seed}")
    print("env steps  style success  task success  teacher score")
    trainer.evaluation_listeners.append(
        lambda m: print(
            f"{m['env_steps']:>9}  {m['style_success']:>13.0%}  {m['success']:>12.0%}  "
            f"{m['teacher_score']:>13.2f}",
            flush=True,
        )
    )
    trainer.train()


if __name__ == "__main__":
    main()
