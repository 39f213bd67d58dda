"""Why a policy's style success is low while its teacher's score is high: each episode's score,
whether the teacher is satisfied, and the gripper's tilt from vertical while the fingertips
press the cap.

python benchmarks/press_tilt.py RUN [--model best] [--episodes 20] [--teacher tip_vertical]

tip_vertical scores an early, held tip press 10 well past the 20 degrees its `satisfied` allows
(benchmarks/README.md, "Imperfect teachers with the scored examples"), so a policy settled at
20-25 degrees reads 10.00 with most of its episodes unsatisfied. Judged by the teacher without
the run's `--teacher-noise`; one torch thread.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.teacher import load_teacher
from custom_behaviors.teachers._geometry import angle_from_vertical
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.evaluation import run_policy
from custom_behaviors.training.run_directory import RunDirectory


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--model", choices=("final", "best"), default="final")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--teacher", help="judge by this teacher (default: the run's own)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    run = RunDirectory.open(args.run)
    config = run.config()
    folder = run.path / layout.BEST if args.model == "best" else run.path
    agent = load_agent(config, folder / layout.FINAL_MODEL, env=None)
    teacher = load_teacher(args.teacher or config.teacher)
    env = RobotTaskEnv(robot=config.robot, task=config.task)
    records = run_policy(env, lambda obs: agent.predict(obs, deterministic=True)[0], args.episodes)
    env.close()
    print(f"{run.path} ({args.model} policy), judged by {teacher.name}, {args.episodes} episodes")
    print("episode  score  satisfied  tilt while tip-pressed, min (deg)  tip-pressed steps")
    for index, record in enumerate(records):
        tilt = np.degrees(angle_from_vertical(record.approach_axis))
        pressed = record.is_success & record.fingertip_contact
        least = f"{tilt[pressed].min():.1f}" if pressed.any() else "-"
        print(
            f"{index:7d}  {teacher.score(record):5.2f}  {teacher.satisfied(record)!s:9}  "
            f"{least:>33}  {int(pressed.sum()):17d}"
        )
    satisfied = sum(teacher.satisfied(record) for record in records)
    full = sum(teacher.score(record) >= 9.995 for record in records)
    print(f"satisfied {satisfied} of {len(records)}; scored 10.00: {full} of {len(records)}")


if __name__ == "__main__":
    main()
