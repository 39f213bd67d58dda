"""Training under --feedback preferences end to end, on tiny budgets (seconds, not learning)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from custom_behaviors.cli import main
from custom_behaviors.reward_learning.preference_buffer import PreferenceBuffer
from custom_behaviors.sweep.curves import seed_band
from custom_behaviors.sweep.spec import load_spec, parse_spec
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.trainer import Trainer
from tests.test_training import TINY, tiny_config

REPO = Path(__file__).resolve().parents[1]

SCORER = """
import numpy as np

from custom_behaviors.teacher import Teacher


class Scorer(Teacher):
    name = "scorer"
    description = "scores only: the closer the fingertips come to the cap, the better"

    def score(self, episode):
        gap = np.linalg.norm(episode.fingertip_position - episode.button_position, axis=1)
        return float(np.clip(10 * (1 - gap.min() / 0.5), 0, 10))
"""


def _events(path: Path) -> list[tuple]:
    with sqlite3.connect(path) as db:
        return db.execute("SELECT * FROM preference_events ORDER BY seq").fetchall()


def test_a_scores_only_plugin_teaches_by_preferences_after_pretraining(tmp_path: Path) -> None:
    plugin = tmp_path / "scorer.py"
    plugin.write_text(SCORER)
    config = tiny_config(
        teacher=f"{plugin}:Scorer",
        feedback="preferences",
        total_steps=500,
        warmup_steps=200,
        pretrain_steps=100,
        stage1_every=1,
        stage1_scores=2,
        eval_every=500,
        eval_episodes=1,
        checkpoint_every=500,
        reward_updates=2,
        threads=1,
    )
    trainer = Trainer(config, RunDirectory.create(tmp_path / "run", config), show_progress=False)
    summary = trainer.train()
    run = RunDirectory.open(tmp_path / "run")
    assert run.metrics("pretrained")[0]["env_steps"] == 300  # warm-up + pre-training
    rounds = run.metrics("scoring")
    # The first round at the end of pre-training (episode 3 ends at step 300), then each episode.
    assert [r["env_steps"] for r in rounds] == [300, 400, 500]
    assert all(r["feedback_kind"] == "preferences" and r["scores_used"] == 0 for r in rounds)
    events = _events(run.scores_path)
    assert len(events) == 6 and {e[2] for e in events} == {"scorer"}
    assert {e[3] for e in events} <= {0.0, 0.5, 1.0, None}
    answered = sum(e[3] is not None for e in events)
    assert summary["feedback_used"] == answered and summary["feedback_kind"] == "preferences"
    assert rounds[-1]["relabelled"] == 500 and "reward_loss" in rounds[-1]
    assert not trainer.agent.replay_buffer.intrinsic  # the entropy reward ended with pre-training


@pytest.mark.parametrize(
    "args, message",
    [
        (["--segment-length", "0"], "--segment-length 0: expected a positive number"),
        (["--segment-length", "150"], "--segment-length 150: longer than an episode (100 steps)"),
        (["--pretrain-steps", "-3"], "--pretrain-steps -3: expected 0 or more"),
        (["--ensemble-size", "0"], "--ensemble-size 0: expected a positive number"),
        (["--teacher-noise", "gauss:0.4"], "gauss changes a score"),
        (["--label-mode", "hard"], "--label-mode 'hard' is a setting of --feedback scores"),
        (["--reward", "true"], "--reward true takes no feedback"),
        (["--teacher", "human"], "asks for scores only; use --feedback scores"),
        (["--feedback", "scores", "--pretrain-steps", "500"], "--pretrain-steps 500: unsuper"),
        (["--feedback", "scores", "--teacher-noise", "equal:0.1"], "equal changes a preference"),
        (["--feedback", "scores", "--preference-selection", "uniform"], "of --feedback prefer"),
    ],
)
def test_bad_preference_settings_are_messages_and_leave_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    run_dir = tmp_path / "run"
    argv = ["train", "--feedback", "preferences", "--run-dir", str(run_dir), "--quiet", *args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not run_dir.exists()


def test_an_unknown_feedback_kind_is_refused_by_argparse(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["train", "--feedback", "votes"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'votes'" in capsys.readouterr().err


def test_old_configs_and_specs_keep_their_score_budget() -> None:
    old = {k: v for k, v in TrainConfig().to_dict().items()}
    for key in ("feedback", "max_feedback", "segment_length", "pretrain_steps"):
        old.pop(key)
    config = TrainConfig.from_dict({**old, "max_scores": 40})
    assert (config.max_feedback, config.feedback, config.pretrain_steps) == (40, "scores", 0)
    spec = parse_spec({"base": {"max_scores": 7}, "seeds": {"values": [0]}})
    assert spec.trials()[0].settings["max_feedback"] == 7
    with pytest.raises(Exception, match="give only max_feedback"):
        parse_spec({"base": {"max_scores": 7, "max_feedback": 8}, "seeds": {"values": [0]}})
    shipped = load_spec(REPO / "benchmarks/sweeps/scores_vs_preferences.toml")
    settings = [t.settings for t in shipped.trials()]
    assert len(settings) == 12 and {s["feedback"] for s in settings} == {"scores", "preferences"}
    assert TrainConfig.from_settings(settings[-1]).pretrain_steps == 9000


def test_curves_plot_against_feedback_used_of_either_kind() -> None:
    scores = [{"env_steps": 5000, "scores_used": 10, "style_success": 0.5}]  # a row from before
    preferences = [
        {"env_steps": 5000, "scores_used": 0, "feedback_used": 40, "style_success": 0.2},
        {"env_steps": 10000, "scores_used": 0, "feedback_used": 80, "style_success": 0.6},
    ]
    x, median, low, high = seed_band([scores, preferences], "feedback_used", [True, True])
    assert list(x) == [10, 40, 80]
    assert list(low) == [0.5, 0.2, 0.5] and list(high) == [0.5, 0.5, 0.6]


@pytest.mark.slow
def test_resume_after_sigkill_keeps_every_answer(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    args = [
        *["train", "--teacher", "side_press", "--feedback", "preferences"],
        *["--run-dir", str(run_dir), *TINY, "--pretrain-steps", "100", "--stage1-every", "2"],
        *["--reward-updates", "2"],
    ]
    for flag, value in (("--total-steps", "1000"), ("--warmup-steps", "200")):
        args[args.index(flag) + 1] = value
    args[args.index("--checkpoint-every") + 1] = "300"
    child = subprocess.Popen(
        [sys.executable, "-m", "custom_behaviors.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    path = run_dir / "scores.sqlite"
    deadline, before = time.time() + 240, []
    try:
        while time.time() < deadline and child.poll() is None:
            time.sleep(0.3)
            if (run_dir / "checkpoint" / "state.json").is_file() and path.is_file():
                before = _events(path)
                if len(before) >= 10:
                    break
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    assert len(before) >= 10, "the child gave no answers before the deadline"
    after_kill = _events(path)
    assert after_kill[: len(before)] == before  # nothing committed was lost
    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    final = _events(path)
    assert final[: len(after_kill)] == after_kill and len(final) > len(after_kill)
    assert len({e[1] for e in final}) == len(final)  # no query was answered twice
    state = json.loads((run_dir / "checkpoint" / "state.json").read_text())
    assert state["env_steps"] == 1000 and state["loop"]["pretraining"] is False


FRAGILE = """
from custom_behaviors.teacher import Teacher

CALLS = []


class Fragile(Teacher):
    name = "fragile"
    description = "its prefer() breaks at the third query"

    def score(self, episode):
        return 5.0

    def prefer(self, a, b):
        CALLS.append(1)
        if BROKEN and len(CALLS) == 3:
            raise ZeroDivisionError("division by zero in my teacher")
        return 1.0
"""


@pytest.mark.slow
def test_a_teacher_whose_prefer_raises_keeps_its_answers_and_resumes_once_fixed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plugin = tmp_path / "fragile.py"
    plugin.write_text("BROKEN = True\n" + FRAGILE)
    run_dir = tmp_path / "run"
    args = [*TINY, "--feedback", "preferences", "--pretrain-steps", "0"]
    # rounds of 2 every 2 episodes: at 200 steps, then at 400, where the third query raises
    for flag, value in (("--total-steps", "600"), ("--warmup-steps", "200")):
        args[args.index(flag) + 1] = value
    args += ["--stage1-every", "2", "--stage1-scores", "2", "--reward-updates", "2"]
    assert main(["train", "--teacher", f"{plugin}:Fragile", "--run-dir", str(run_dir), *args]) == 2
    err = capsys.readouterr().err
    assert "teacher 'fragile' raised while answering a preference query" in err
    assert "ZeroDivisionError" in err and "Traceback" not in err and "--resume" in err
    assert [e[3] for e in _events(run_dir / "scores.sqlite")] == [1.0, 1.0]
    assert (run_dir / "checkpoint" / "state.json").is_file()
    with PreferenceBuffer(run_dir / "scores.sqlite") as buffer:
        unanswered = buffer.unanswered()
    assert len(unanswered) == 2  # the query it raised on and the one after it
    plugin.write_text("BROKEN = False\n" + FRAGILE)
    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    events = _events(run_dir / "scores.sqlite")
    assert [e[3] for e in events[:2]] == [1.0, 1.0] and len(events) > 4
    # The round it raised in is finished first, with the segments it had chosen.
    assert [e[1] for e in events[2:4]] == unanswered
    with PreferenceBuffer(run_dir / "scores.sqlite") as buffer:
        assert buffer.unanswered() == []
