"""What a preference teacher sees: segment returns of the reference episodes (issue 14).

`--feedback preferences` asks a scripted teacher which of two segments (50 steps by default)
has the larger intent sum, as BPref's scripted teacher does. Scores judge whole episodes. This
prints, per reference group of `check-teacher`, the episode score and the spread of its segments'
intent sums (every window start), then how often a random segment of each group beats a random
segment of a hover, the near miss a policy can settle on: the fraction of such queries a
segment-preference teacher answers for the group. A style whose presses beat a hover in only
~half the queries is one that preferences can hardly tell from a hover, whatever scores say.

    python benchmarks/segment_returns.py --teacher tip_vertical
"""

from __future__ import annotations

import argparse

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import REFERENCE_GROUPS, reference_episodes
from custom_behaviors.teacher import ScriptedTeacher, check_intent, load_teacher
from custom_behaviors.training.summary import format_table

HOVER = "hover"


def window_sums(intent: np.ndarray, length: int) -> np.ndarray:
    """The intent summed over every window of `length` steps (the segments a query can hold)."""
    totals = np.concatenate([[0.0], np.cumsum(intent)])
    return totals[length:] - totals[:-length]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--teacher", default="tip_vertical", help="a scripted teacher")
    parser.add_argument("--episodes", type=int, default=5, help="episodes per reference group")
    parser.add_argument("--segment-length", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    teacher = load_teacher(args.teacher)
    if not isinstance(teacher, ScriptedTeacher):
        parser.error(f"--teacher {args.teacher}: needs a scripted teacher with a per-step intent")

    env = RobotTaskEnv()
    scores: dict[str, list[float]] = {}
    segments: dict[str, list[np.ndarray]] = {}
    for group, record in reference_episodes(env, REFERENCE_GROUPS, args.episodes, args.seed):
        intent = check_intent(teacher.name, teacher.intent(record), len(record))
        scores.setdefault(group.name, []).append(teacher.score(record))
        segments.setdefault(group.name, []).append(window_sums(intent, args.segment_length))
    env.close()

    hover = np.concatenate(segments[HOVER])
    rows = []
    for name, sums in segments.items():
        values = np.concatenate(sums)
        # Every pair of a group's window with a hover's window: the share the group's wins
        # (ties half), which is the answer a random query of the two would get on average.
        wins = (values[:, None] > hover[None, :]).mean() + 0.5 * (
            values[:, None] == hover[None, :]
        ).mean()
        rows.append(
            [
                name,
                f"{np.mean(scores[name]):.2f}",
                f"{values.min():.1f}",
                f"{np.median(values):.1f}",
                f"{values.max():.1f}",
                f"{wins:.0%}",
            ]
        )
    print(
        f"{args.teacher}: segments of {args.segment_length} steps, "
        f"{args.episodes} episodes a group, seed {args.seed}"
    )
    header = ["group", "score", "segment min", "median", "max", "beats a hover"]
    print(format_table(header, rows))


if __name__ == "__main__":
    main()
