"""A scripted person teaches through the scoring page, end to end.

`custom-behaviors train --teacher human` runs as a subprocess; this script is the person. It
sees only what the page shows (GET /api/state: the round, which episode to score, whether its
video is there) and judges the episode the page names as the side_press teacher would: it
replays the trajectory's stored actions from its stored button place (the episode itself, to
float precision: checked against the stored observations) and asks side_press for the score,
rounded to half points as a person would give it. It waits for each episode's video before
answering, as a person watching it must. At the end the trained policy is judged by side_press.

    python benchmarks/human_page.py --total-steps 10000

prints feedback used, wall time, the render wait per round (round start to first video, and
to all), and side_press's style success of the final policy.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.cross_evaluation import evaluate_runs
from custom_behaviors.training.run_directory import RunDirectory


class StoredButton:
    """Stands in for the reset generator: the button goes where the stored episode had it."""

    def __init__(self, xy: np.ndarray) -> None:
        self.xy = xy

    def uniform(self, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        return self.xy


def replay(
    env: RobotTaskEnv, states: np.ndarray, actions: np.ndarray
) -> tuple[EpisodeRecord, float]:
    """The stored episode, stepped again from its button place; and the largest difference
    between the replayed and the stored observations (0 up to float32 rounding)."""
    at = {label: i for i, label in enumerate(env.observation_labels)}
    env.reset(seed=0)
    env.task.reset(StoredButton(states[0, [at["button_x"], at["button_y"]]].astype(np.float64)))
    observations, infos = [], []
    for action in actions:
        observation, _, _, _, info = env.step(action)
        observations.append(observation)
        infos.append(info)
    record = EpisodeRecord.from_steps(observations, list(actions), infos)
    return record, float(np.max(np.abs(record.observations - states)))


def call(url: str, body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data, {"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as reply:
        return json.loads(reply.read())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--total-steps", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--run-dir", type=Path, default=Path("runs/human_page-seed0"))
    parser.add_argument("--eval-episodes", type=int, default=20)
    args = parser.parse_args()
    if args.run_dir.exists():
        parser.error(f"{args.run_dir} exists; give a new --run-dir")
    command = [
        sys.executable, "-m", "custom_behaviors.cli", "train", "--teacher", "human",
        "--run-dir", str(args.run_dir), "--seed", str(args.seed),
        "--total-steps", str(args.total_steps), "--threads", str(args.threads),
        "--port", "0", "--no-browser", "--quiet",
    ]  # fmt: skip
    started = time.perf_counter()
    process = subprocess.Popen(command)
    while not (args.run_dir / "page.json").is_file():
        if process.poll() is not None:
            return process.returncode
        time.sleep(0.2)
    base = json.loads((args.run_dir / "page.json").read_text())["url"].rstrip("/")
    judge, env = load_teacher("side_press"), RobotTaskEnv()
    waits: dict[int, dict[str, float]] = {}
    worst_replay = 0.0
    with ScoringBuffer(args.run_dir / "scores.sqlite") as buffer:
        while process.poll() is None:
            try:
                state = call(base + "/api/state")
            except urllib.error.URLError:  # the page closes as training ends
                time.sleep(0.2)
                continue
            scoring = state["round"]
            todo = [e for e in scoring["episodes"] if e["answer"] is None] if scoring else []
            if not scoring or not scoring["waiting"] or not todo:
                time.sleep(0.2)
                continue
            seen = waits.setdefault(scoring["number"], {"opened": time.perf_counter()})
            episode = todo[0]
            if episode["video"] is None:  # the person waits for the video to watch
                time.sleep(0.1)
                continue
            seen.setdefault("first_video_s", time.perf_counter() - seen["opened"])
            stored = buffer.trajectory(episode["trajectory_id"])
            record, difference = replay(env, stored.states, stored.actions)
            worst_replay = max(worst_replay, difference)
            score = round(2 * judge.score(record)) / 2
            answer = {"round": scoring["number"], "trajectory_id": episode["trajectory_id"]}
            call(base + "/api/score", {**answer, "score": score})
    wall = time.perf_counter() - started
    if process.returncode != 0:
        print(f"training exited with {process.returncode}")
        return process.returncode
    run = RunDirectory(args.run_dir)
    summary = run.metrics("summary")[-1]
    print(f"feedback used: {summary['scores_used']} scores, wall time {wall:.0f} s")
    print(f"stopped: {summary['stopped']} at {summary['env_steps']} env steps")
    print(f"replay of stored episodes: largest observation difference {worst_replay:.2g}")
    rows = run.metrics("page_round")
    first = [r["first_video_s"] for r in rows if r["first_video_s"] is not None]
    every = [r["all_videos_s"] for r in rows if r["all_videos_s"] is not None]
    print(
        f"render wait per round ({len(rows)} rounds): first video median {np.median(first):.1f} s "
        f"(max {max(first):.1f} s, round 1 {rows[0]['first_video_s']} s with the workers' start); "
        f"all videos median {np.median(every):.1f} s"
    )
    print(evaluate_runs([args.run_dir], ["side_press"], args.eval_episodes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
