"""What asking again changed: per run, the episodes asked about more than once, and how many of
them ended more than 2 points from their first answer (issue 13, `--recheck-scores`).

Reads each run's scores.sqlite (every answer is kept there in order), so it needs the live run
or sweep folder: archives keep no scores.

    python benchmarks/asked_again.py SWEEP_OR_RUN [...]
"""

from __future__ import annotations

import argparse
import sqlite3
from collections import defaultdict
from pathlib import Path

from custom_behaviors.training.run_directory import SCORES, run_folders
from custom_behaviors.training.score_recheck import AGREE_POINTS

LOW = 1.0  # a first answer at or below this is a "nothing happened" score


def answers_by_episode(path: Path) -> list[list[float]]:
    """Every scored episode's answers in the order given (skips left out)."""
    with sqlite3.connect(f"file:{path}?mode=ro", uri=True) as db:
        rows = db.execute("SELECT trajectory_id, score FROM score_events ORDER BY seq").fetchall()
    answers: dict[int, list[float]] = defaultdict(list)
    for trajectory, score in rows:
        if score is not None:
            answers[trajectory].append(score)
    return list(answers.values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path, help="run directories or sweep folders")
    args = parser.parse_args()
    print(
        f"{'run':<55} {'scored':>6} {'asked again':>11} {'changed':>7} {'kept':>5} {'kept low':>8}"
    )
    for run in run_folders(args.paths):
        if not (run / SCORES).is_file():
            continue
        episodes = answers_by_episode(run / SCORES)
        again = [a for a in episodes if len(a) > 1]
        changed = [a for a in again if abs(a[-1] - a[0]) > AGREE_POINTS]
        kept = [a for a in again if abs(a[-1] - a[0]) <= AGREE_POINTS]
        low = sum(a[0] <= LOW for a in kept)
        print(
            f"{run.name:<55} {len(episodes):>6} {len(again):>11} {len(changed):>7} "
            f"{len(kept):>5} {low:>8}"
        )


if __name__ == "__main__":
    main()
