"""A scripted person teaches through the scoring page, end to end.

`custom-behaviors train --teacher benchmarks/human_page.py:JudgedHuman` runs as a subprocess:
the page's own teacher, which also writes side_press's judgement of each round's episodes to
RUN/judgement.json (trajectory id -> score), as the oracle a person has in their head. This
script is the person: it sees only what the page shows (GET /api/state: the round, which
episode to score, whether its video is there), waits for that episode's video as a person
watching it must, reads side_press's judgement of the episode the page names, and sends it
rounded to half points. At the end side_press judges the trained policy.

    python benchmarks/human_page.py --total-steps 30000

prints feedback used, wall time, the render wait per round (round start to first video, and
to all), and side_press's style success of the final policy. The run trains its whole
`--total-steps`: a page's evaluations cannot ask the person, so the early stop would read task
success, which side_press's runs reach well before its style.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np

from custom_behaviors.human.teacher import HumanTeacher
from custom_behaviors.teacher import ScoringRound, load_teacher
from custom_behaviors.training.cross_evaluation import evaluate_runs
from custom_behaviors.training.run_directory import RunDirectory

JUDGEMENT = "judgement.json"


class JudgedHuman(HumanTeacher):
    """`human`, plus side_press's judgement of each round's episodes beside the run."""

    def score_round(self, scoring: ScoringRound) -> None:
        path = scoring.buffer_path.parent / JUDGEMENT
        judged = json.loads(path.read_text()) if path.is_file() else {}
        judge = load_teacher("side_press")
        for episode in scoring.episodes:
            if episode.record is not None:  # None only for a round asked again after a kill
                judged[str(episode.trajectory_id)] = judge.score(episode.record)
        path.with_suffix(".partial").write_text(json.dumps(judged))
        os.replace(path.with_suffix(".partial"), path)
        super().score_round(scoring)


def call(url: str, body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data, {"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as reply:
        return json.loads(reply.read())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--total-steps", type=int, default=30_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--run-dir", type=Path, default=Path("runs/human_page-seed0"))
    parser.add_argument("--eval-episodes", type=int, default=20)
    args = parser.parse_args()
    if args.run_dir.exists():
        parser.error(f"{args.run_dir} exists; give a new --run-dir")
    command = [
        sys.executable, "-m", "custom_behaviors.cli", "train",
        "--teacher", f"{Path(__file__).resolve()}:JudgedHuman",
        "--run-dir", str(args.run_dir), "--seed", str(args.seed),
        "--total-steps", str(args.total_steps), "--threads", str(args.threads),
        "--full-budget", "--port", "0", "--no-browser", "--quiet",
    ]  # fmt: skip
    started = time.perf_counter()
    process = subprocess.Popen(command)
    while not (args.run_dir / "page.json").is_file():
        if process.poll() is not None:
            return process.returncode
        time.sleep(0.2)
    base = json.loads((args.run_dir / "page.json").read_text())["url"].rstrip("/")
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
        episode = todo[0]
        if episode["video"] is None:  # the person waits for the video to watch
            time.sleep(0.1)
            continue
        judged = json.loads((args.run_dir / JUDGEMENT).read_text())
        score = round(2 * judged[str(episode["trajectory_id"])]) / 2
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
