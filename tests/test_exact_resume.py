"""A run killed at a checkpoint and resumed is the run that was never killed, step for step.

Up to the kill the two are separate processes started from the same seed, so this is also the
test that the same seed gives the same run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.training import exact_resume
from custom_behaviors.training.exact_resume import RESUME_STATE_FILE
from custom_behaviors.training.feedback_env import FeedbackEnv
from tests.test_training import TINY

CHECKPOINT_AT = 1000  # a scoring round falls here too: its relabelling must be in the checkpoint


def _args(run_dir: Path, *extra: str) -> list[str]:
    args = ["train", "--teacher", "side_press", "--run-dir", str(run_dir), *TINY, *extra]
    args[args.index("--total-steps") + 1] = "1500"
    args[args.index("--checkpoint-every") + 1] = str(CHECKPOINT_AT)
    args[args.index("--eval-every") + 1] = "500"
    return [*args, "--stage1-every", "5"]  # rounds at 500, 1000 and 1500: one after the kill


def _checkpoint_steps(run_dir: Path) -> int | None:
    try:
        return json.loads((run_dir / "checkpoint" / "state.json").read_text())["env_steps"]
    except (OSError, ValueError, KeyError):
        return None


def _kill_at_first_checkpoint(args: list[str], run_dir: Path) -> None:
    child = subprocess.Popen(
        [sys.executable, "-m", "custom_behaviors.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 300
    try:
        while time.time() < deadline and child.poll() is None and not _checkpoint_steps(run_dir):
            time.sleep(0.05)
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    # Killed between the first checkpoint and the second: the resume starts at the first.
    assert _checkpoint_steps(run_dir) == CHECKPOINT_AT, "the child was not killed in time"


def _history(run_dir: Path) -> dict[str, Any]:
    """Each step's learned return, each round's scores and each evaluation, by env steps (a
    line the killed process logged past its checkpoint is logged again by the resume)."""
    history: dict[str, Any] = {"episode": {}, "scoring": {}, "eval": {}}
    for line in (run_dir / "metrics.jsonl").read_text().splitlines():
        row = json.loads(line)
        kind = row["kind"]
        if kind == "episode":
            history[kind][row["env_steps"]] = row["learned_return"]
        elif kind == "scoring":
            history[kind][row["env_steps"]] = (
                row.get("scores"),
                row.get("answers"),
                row["reward_loss"],
            )
        elif kind == "eval":
            history[kind][row["env_steps"]] = (row["success"], row["teacher_score"])
    return history


@pytest.mark.parametrize("feedback", ["scores", "preferences"])
def test_a_run_killed_at_a_checkpoint_resumes_into_the_unbroken_run(
    tmp_path: Path, feedback: str
) -> None:
    extra = ("--feedback", feedback) + (
        ("--pretrain-steps", "300") if feedback == "preferences" else ()
    )
    unbroken, killed = tmp_path / "unbroken", tmp_path / "killed"
    assert main(_args(unbroken, *extra)) == 0
    _kill_at_first_checkpoint(_args(killed, *extra), killed)
    assert (killed / "checkpoint" / RESUME_STATE_FILE).is_file()
    assert main(["train", "--resume", str(killed), "--quiet"]) == 0

    expected, got = _history(unbroken), _history(killed)
    assert len(expected["episode"]) == 15 and max(expected["scoring"]) > CHECKPOINT_AT
    # Before checkpoints kept the generators and the candidates, and were written after the
    # step's gradient updates, the resumed run differed from the first episode after the kill.
    assert got == expected


def test_a_damaged_resume_state_is_a_message_naming_the_file(tmp_path: Path) -> None:
    path = tmp_path / RESUME_STATE_FILE
    assert exact_resume.load(path) is None  # a checkpoint from before: resumed as before
    path.write_bytes(b"\x80\x05 not a pickle")
    with pytest.raises(UserError, match=f"resume state {path} could not be read"):
        exact_resume.load(path)
    exact_resume.save(path, "a string")  # type: ignore[arg-type]
    with pytest.raises(UserError, match="is not a custom-behaviors resume state"):
        exact_resume.load(path)


class _Loop:
    """The two things `restore` reads of a feedback loop, and the candidates it sets."""

    def __init__(self, feedback_used: int, stored: int) -> None:
        self.feedback_used, self.buffer, self.candidates = feedback_used, [None] * stored, []


class _VecEnv:
    def _reset_seeds(self) -> None:
        self.seeds_dropped = True


def test_candidates_come_back_only_if_nothing_was_stored_or_answered_since() -> None:
    env = FeedbackEnv(gym.make("Pendulum-v1"), reward=lambda *args: 0.0)  # type: ignore[arg-type]
    env.reset(seed=0)
    env.reset()  # unseeded: the state before it is what a resume must draw from again
    before = env.rng_before_reset
    first = env.unwrapped.np_random.uniform()
    saved = _Loop(3, 5)
    saved.candidates = [(7, "episode 7")]  # type: ignore[list-item]
    state = exact_resume.capture(env, env.action_space, saved)
    for loop, restored in ((_Loop(3, 5), True), (_Loop(4, 5), False), (_Loop(3, 6), False)):
        vec_env = _VecEnv()
        exact_resume.restore(state, env, vec_env, env.action_space, loop)
        assert vec_env.seeds_dropped
        assert loop.candidates == ([(7, "episode 7")] if restored else [])
        assert exact_resume.feedback_since(state, loop) is not restored
        assert env.unwrapped.np_random.bit_generator.state == before
    env.reset()
    assert env.unwrapped.np_random.uniform() == first  # the same layout draw again
