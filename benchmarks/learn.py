"""Feedback efficiency: train on one teacher's scores and print every evaluation.

    python benchmarks/learn.py --teacher side_press [--seed 0] [--reward learned|true] [--total-steps 100000]

Prints, per evaluation: env steps, scores used, wall seconds, success, style success and
teacher score; at the end, the trained policy's style success under every installed teacher
(the row of the cross-teacher matrix).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.cross_evaluation import evaluate_runs
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table
from custom_behaviors.training.trainer import Trainer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--teacher", required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reward", default="learned", choices=("learned", "true", "sparse"))
    parser.add_argument("--total-steps", type=int, default=100_000)
    parser.add_argument("--max-scores", type=int, default=300)
    parser.add_argument("--threads", type=int, default=2, help="torch threads (1 when runs go side by side)")
    parser.add_argument("--run-dir", type=Path, help="keep the run here (default: a temporary folder)")
    args = parser.parse_args()
    config = TrainConfig(teacher=args.teacher, seed=args.seed, reward=args.reward,
                         total_steps=args.total_steps, max_scores=args.max_scores, record_every=0,
                         threads=args.threads)
    run_dir = args.run_dir or Path(tempfile.mkdtemp(prefix=f"learn-{args.teacher}-"))
    run = RunDirectory.create(run_dir, config)
    Trainer(config, run, show_progress=False).train()
    rows = [
        (e["env_steps"], e["scores_used"], e["wall_seconds"], f"{e['success']:.0%}",
         f"{e['style_success']:.0%}", f"{e['teacher_score']:.2f}")
        for e in run.metrics("eval")
    ]
    print(f"teacher {args.teacher}, reward {args.reward}, seed {args.seed}, run {run_dir}")
    print(format_table(("env steps", "scores used", "wall s", "success", "style success", "teacher score"), rows))
    print()
    print(evaluate_runs([run_dir], None, 20))


if __name__ == "__main__":
    main()
