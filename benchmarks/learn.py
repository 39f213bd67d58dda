"""Feedback efficiency: train on one teacher's scores and print every evaluation.

    python benchmarks/learn.py --teacher side_press [--seed 0] [--reward learned|true]
        [--total-steps 100000]
    python benchmarks/learn.py --teacher side_press --teacher-noise 0.8 --label-mode hard

Takes every setting `custom-behaviors train` takes (recordings are off unless --record-every
is given). Prints, per evaluation: env steps, scores used, wall seconds, success, style
success, the teacher's mean score (always the teacher without noise) and the reward fidelity
of the last scoring round (Kendall tau between r_theta's returns of that round's unscored
episodes and the teacher's noiseless scores of them); at the end, the
trained policy's style success under every installed teacher (the row of the cross-teacher
matrix).
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import fields
from pathlib import Path

from custom_behaviors.cli import add_train_settings
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.cross_evaluation import evaluate_runs
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table
from custom_behaviors.training.trainer import Trainer


def _fidelity_before(rounds: list[dict], env_steps: int) -> str:
    """The reward fidelity of the last scoring round up to `env_steps` ("-" before the first)."""
    earlier = [r["reward_fidelity"] for r in rounds if r["env_steps"] <= env_steps]
    return f"{earlier[-1]:.2f}" if earlier else "-"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    add_train_settings(parser)
    parser.add_argument(
        "--run-dir", type=Path, help="keep the run here (default: a temporary folder)"
    )
    args = parser.parse_args()
    settings = {
        f.name: getattr(args, f.name)
        for f in fields(TrainConfig)
        if getattr(args, f.name) is not None
    }
    config = TrainConfig(**{"record_every": 0, **settings})
    run_dir = args.run_dir or Path(tempfile.mkdtemp(prefix=f"learn-{config.teacher}-"))
    run = RunDirectory.create(run_dir, config)
    Trainer(config, run, show_progress=False).train()
    rounds = [r for r in run.metrics("scoring") if "reward_fidelity" in r]
    rows = [
        (
            e["env_steps"],
            e["scores_used"],
            e["wall_seconds"],
            f"{e['success']:.0%}",
            f"{e['style_success']:.0%}",
            f"{e['teacher_score']:.2f}",
            _fidelity_before(rounds, e["env_steps"]),
        )
        for e in run.metrics("eval")
    ]
    changed = ", ".join(f"{k} {v}" for k, v in settings.items() if k != "teacher") or "defaults"
    print(f"teacher {config.teacher}, {changed}, run {run_dir}")
    print(
        format_table(
            (
                "env steps",
                "scores used",
                "wall s",
                "success",
                "style success",
                "teacher score",
                "reward fidelity",
            ),
            rows,
        )
    )
    print()
    print(evaluate_runs([run_dir], None, 20))


if __name__ == "__main__":
    main()
