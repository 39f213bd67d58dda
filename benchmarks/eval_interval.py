"""When would each evaluation schedule have stopped the same runs? (issue 11 part 1)

A run's evaluations leave its training as it was (tests/test_evaluation_interval.py), so one
run evaluated every 500 env steps over its whole budget holds the evaluations of every coarser
schedule: `--eval-every E` with the confirmation `--confirm-after C` later, both multiples of
the run's own interval. This replays the trainer's stop rule (style success >= the threshold
at two evaluations in a row) on each schedule and prints, per run, where it would have stopped,
with the scores used by then and an estimate of the wall seconds: the run's training time to
that step (its wall seconds less every evaluation's `eval_seconds`) plus the evaluations that
schedule would have run.

    python benchmarks/eval_interval.py benchmarks/results/eval_interval
    python benchmarks/eval_interval.py RUN [RUN...] --schedules 5000/1000,2500/1000
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import dataclass
from pathlib import Path

from custom_behaviors.training.run_directory import RunDirectory, run_folders

DEFAULT_SCHEDULES = "5000/1000,2500/1000,2000/1000,1000/1000,1000/500"


@dataclass(frozen=True)
class Stop:
    env_steps: int
    scores_used: int
    evaluations: int  # the schedule's, up to and including the stopping one
    wall_seconds: float  # estimated: training time to the stop plus those evaluations


def replay(
    evals: dict[int, dict], every: int, confirm: int, threshold: float, in_a_row: int
) -> Stop | None:
    """The trainer's stop rule (Trainer.evaluate / evaluation_due) on the evaluations a schedule
    would have run; None if it would not have stopped within the run's budget."""
    streak, confirm_at, done = 0, None, []
    for steps in sorted(evals):
        if steps % every and steps != confirm_at:
            continue
        done.append(steps)
        met = evals[steps]["style_success"] >= threshold
        streak = streak + 1 if met else 0
        confirm_at = steps + confirm if 0 < streak < in_a_row and confirm else None
        if streak >= in_a_row:
            looked = sum(evals[s]["eval_seconds"] for s in done)
            return Stop(
                steps, evals[steps]["scores_used"], len(done), training(evals, steps) + looked
            )
    return None


def training(evals: dict[int, dict], steps: int) -> float:
    """Wall seconds to `steps` spent other than evaluating. The eval row's wall seconds were read
    after its episodes ran, so its own evaluation is taken off too."""
    return evals[steps]["wall_seconds"] - sum(
        row["eval_seconds"] for s, row in evals.items() if s <= steps
    )


def cell(stop: Stop | None) -> str:
    if stop is None:
        return "no stop"
    return f"{stop.env_steps / 1000:g}k/{stop.scores_used}/{stop.wall_seconds:.0f}s"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path, help="run directories or sweep folders")
    parser.add_argument("--schedules", default=DEFAULT_SCHEDULES, help="EVERY/CONFIRM,...")
    parser.add_argument("--threshold", type=float, default=0.9)
    parser.add_argument("--in-a-row", type=int, default=2)
    args = parser.parse_args()
    schedules = [tuple(int(v) for v in s.split("/")) for s in args.schedules.split(",")]
    stops: dict[tuple[int, ...], list[Stop | None]] = {s: [] for s in schedules}
    # Each run's evaluations by env steps (a resume's later row counts), read once.
    runs = {
        path: {row["env_steps"]: row for row in RunDirectory(path).metrics("eval")}
        for path in run_folders(args.paths)
    }
    for path, evals in runs.items():
        interval = min(evals, default=0)
        for every, confirm in schedules:
            if interval and (every % interval or confirm % interval):
                raise SystemExit(
                    f"--schedules {every}/{confirm}: {path.name} was evaluated every {interval} "
                    "env steps, so a schedule must use multiples of it"
                )
    print("each cell: stopped at env steps / scores used / estimated wall seconds")
    print(f"{'run':<26}" + "".join(f"{f'every {e}, +{c}':>20}" for e, c in schedules))
    for path, evals in runs.items():
        if not evals or any("eval_seconds" not in row for row in evals.values()):
            print(f"{path.name:<26} (no evaluations with eval_seconds)")
            continue
        if not RunDirectory(path).metrics("summary"):
            print(
                f"{path.name:<26} (unfinished: {max(evals) / 1000:g}k env steps so far, left out)"
            )
            continue
        line = f"{path.name:<26}"
        for schedule in schedules:
            stop = replay(evals, *schedule, args.threshold, args.in_a_row)
            stops[schedule].append(stop)
            line += f"{cell(stop):>20}"
        print(line + f"   (budget {max(evals) / 1000:g}k)")
    print("\nover the runs: stopped k of n, median env steps, scores and wall seconds of those")
    for (every, confirm), found in stops.items():
        done = [s for s in found if s is not None]
        if not done:
            print(f"every {every}, +{confirm}: stopped 0 of {len(found)}")
            continue
        print(
            f"every {every}, +{confirm}: stopped {len(done)} of {len(found)}, "
            f"{statistics.median(s.env_steps for s in done):.0f} env steps, "
            f"{statistics.median(s.scores_used for s in done):.0f} scores, "
            f"{statistics.median(s.wall_seconds for s in done):.0f} s, "
            f"{statistics.median(s.evaluations for s in done):.0f} evaluations"
        )


if __name__ == "__main__":
    main()
