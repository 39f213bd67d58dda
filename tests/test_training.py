"""Interactive training end to end, on tiny budgets (seconds, not learning)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.reference_episodes import REFERENCE_GROUPS
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.training import config as config_module
from custom_behaviors.training.agents import relabel_replay_buffer
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.trainer import Trainer

# Small nets and batches keep every run here to seconds; the settings are the real code path.
TINY = [
    "--total-steps",
    "1200",
    "--warmup-steps",
    "300",
    "--eval-every",
    "600",
    "--eval-episodes",
    "2",
    "--checkpoint-every",
    "600",
    "--batch-size",
    "32",
    "--net-width",
    "32",
    "--reward-updates",
    "5",
    "--record-every",
    "0",
    "--reference-episodes",
    "0",  # the reference episodes take seconds a run; tested on their own
    "--example-episodes",
    "0",  # as do the scored examples (tests/test_example_episodes.py)
    "--quiet",
    # One torch thread: small nets on two crawl beside any other busy process (1.3x slower
    # measured beside a sweep), and the suite runs close to its 10 minutes.
    "--threads",
    "1",
]


def tiny_config(**overrides: object) -> TrainConfig:
    values = dict(
        total_steps=1200,
        warmup_steps=300,
        eval_every=600,
        eval_episodes=2,
        checkpoint_every=600,
        batch_size=32,
        net_width=32,
        reward_updates=5,
        record_every=0,
        reference_episodes=0,
        example_episodes=0,
        threads=1,
    )
    values.update(overrides)
    return TrainConfig(**values)


@pytest.mark.slow
def test_train_writes_a_complete_run_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run_dir = tmp_path / "run"
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    args = [*TINY, "--reference-episodes", "1"]
    assert main(["train", "--teacher", "side_press", "--run-dir", str(run_dir), *args]) == 0
    out = capsys.readouterr().out
    assert "style success" in out and "side_press" in out
    assert "learned reward: ranks '" in out and "reference fidelity" in out
    run = RunDirectory.open(run_dir)
    assert run.config().teacher == "side_press" and run.config().total_steps == 1200
    for name in (
        "model.zip",
        "reward_model.pt",
        "scores.sqlite",
        "metrics.jsonl",
        "checkpoint/agent.zip",
        "checkpoint/replay_buffer.npz",
        "checkpoint/state.json",
    ):
        assert (run_dir / name).is_file(), name
    assert not list((tmp_path / "tmp").glob("SB3-*"))  # SB3 logged nowhere: the run has its own
    episodes = run.metrics("episode")
    assert len(episodes) == 12 and [e["episode"] for e in episodes] == list(range(12))
    assert {"learned_return", "success", "env_steps"} <= set(episodes[0])
    evals = run.metrics("eval")
    assert [e["env_steps"] for e in evals] == [600, 1200]
    # RUN/best/ holds the evaluation that ranked first (style success, then teacher score).
    first = max(evals, key=lambda e: (e["style_success"], e["teacher_score"]))
    kept = json.loads((run_dir / "best" / "evaluation.json").read_text())
    assert kept == {key: first[key] for key in first if key not in ("kind", "time")}
    assert (run_dir / "best" / "model.zip").is_file()
    assert {"success", "style_success", "teacher_score", "scores_used"} <= set(evals[-1])
    # The reference ranking comes once r_theta is trained (the round at 1000), not before.
    assert "reference_fidelity" not in evals[0]
    assert -1 <= evals[-1]["reference_fidelity"] <= 1
    assert evals[-1]["reference_first"] in {group.name for group in REFERENCE_GROUPS}
    with ScoringBuffer(run.scores_path) as buffer:
        # Stage 1: 5 of every 10 episodes.
        assert buffer.num_scores_given == 5
        assert all(len(buffer.history(i)) == 1 for i in range(1, 6))
    scoring = run.metrics("scoring")
    assert scoring and scoring[0]["scores_used"] == 5 and scoring[0]["relabelled"] == 1000


@pytest.mark.slow
def test_a_finished_run_trains_on_when_its_budget_is_raised(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    args = [*TINY]
    args[args.index("--total-steps") + 1] = "600"
    assert main(["train", "--teacher", "side_press", "--run-dir", str(run_dir), *args]) == 0
    capsys.readouterr()
    assert main(["train", "--resume", str(run_dir), "--total-steps", "600", "--quiet"]) == 2
    assert (
        "--total-steps 600 does not extend the run: it has trained 600 env steps"
        in capsys.readouterr().err
    )
    assert (
        main(["train", "--resume", str(run_dir), "--total-steps", "1200", "--seed", "3", "--quiet"])
        == 2
    )
    assert "drop --seed" in capsys.readouterr().err
    assert RunDirectory.open(run_dir).config().total_steps == 600  # refused: nothing changed

    assert (
        main(
            [
                "train",
                "--resume",
                str(run_dir),
                "--total-steps",
                "1200",
                "--max-scores",
                "50",
                "--quiet",
            ]
        )
        == 0
    )
    run = RunDirectory.open(run_dir)
    assert (run.config().total_steps, run.config().max_feedback) == (1200, 50)
    assert run.metrics("extended")[0]["env_steps"] == 600
    assert [e["env_steps"] for e in run.metrics("eval")] == [600, 1200]
    episodes = [e["episode"] for e in run.metrics("episode")]
    assert episodes == list(range(12))  # the run went on where it stopped


@pytest.mark.slow
def test_a_checkpoint_with_sb3s_pickled_buffer_still_resumes(tmp_path: Path) -> None:
    config = tiny_config(total_steps=600)
    trainer = Trainer(config, RunDirectory.create(tmp_path / "run", config), show_progress=False)
    trainer.train()
    checkpoint = RunDirectory.open(tmp_path / "run").latest_checkpoint()
    # As runs written before the compact format left it: SB3's pickle, no .npz.
    trainer.agent.save_replay_buffer(checkpoint / "replay_buffer.pkl")
    (checkpoint / "replay_buffer.npz").unlink()
    saved = trainer.agent.replay_buffer
    trainer.close()
    resumed = Trainer.resume(RunDirectory.open(tmp_path / "run"), show_progress=False)
    buffer = resumed.agent.replay_buffer
    assert (buffer.pos, buffer.full) == (saved.pos, saved.full) == (600, False)
    np.testing.assert_array_equal(buffer.next_observations, saved.next_observations)
    resumed.close()


@pytest.mark.slow
def test_relabelling_and_the_wrapper_give_the_reward_models_rewards(tmp_path: Path) -> None:
    # One r_theta, no exploration bonus: the reward is r_theta standardized, nothing more
    # (the bonus has its own test below).
    config = tiny_config(
        total_steps=1000, eval_every=10_000, checkpoint_every=10_000, exploration_bonus=0
    )
    trainer = Trainer(config, RunDirectory.create(tmp_path / "run", config), show_progress=False)
    trainer.agent.learn(total_timesteps=1000, callback=None)
    scored = trainer.buffer
    for index, record in enumerate(trainer.wrapper.pop_finished()[:4]):
        trajectory = scored.add_trajectory(record.observations, record.actions, episode_index=index)
        scored.record_score(trajectory, float(index * 2), "side_press")
    trainer.loop.update_reward_model()
    buffer = trainer.agent.replay_buffer
    assert relabel_replay_buffer(buffer, trainer.learned) == 1000
    raw = trainer.learned.model.predict_rewards(buffer.next_observations[:1000, 0])
    expected = (raw - trainer.learned.offset) / trainer.learned.scale  # the default: standardized
    assert trainer.learned.scaling == "standardize" and trainer.learned.scale != 1.0
    np.testing.assert_allclose(buffer.rewards[:1000, 0], expected, rtol=1e-5, atol=1e-6)
    observation = buffer.next_observations[5, 0]
    via_wrapper = trainer.learned(observation, buffer.actions[5, 0], {}, 0.0)
    assert via_wrapper == pytest.approx(float(expected[5]), rel=1e-5)
    trainer.close()


@pytest.mark.slow
# TQC goes through the same path as CrossQ (sb3-contrib, loaded by name) and is left out for
# the suite's time: the whole suite runs close to its 10 minutes on a 2-core AMD Zen 2.
@pytest.mark.parametrize("algorithm", ["td3", "crossq"])
def test_other_algorithms_train_through_the_same_path(tmp_path: Path, algorithm: str) -> None:
    if algorithm == "crossq":
        pytest.importorskip("sb3_contrib")  # the contrib extra, which the README's tests install
    run_dir = tmp_path / algorithm
    args = ["train", "--teacher", "tip_vertical", "--algorithm", algorithm]
    assert main([*args, "--run-dir", str(run_dir), *TINY]) == 0
    run = RunDirectory.open(run_dir)
    assert run.metrics("scoring")[0]["reward_num_trajectories"] == 5.0
    assert (run_dir / "model.zip").is_file()
    if algorithm == "crossq":
        # Batch-norm statistics and no target networks: its checkpoint must resume too.
        assert main(["train", "--resume", str(run_dir), "--total-steps", "1500", "--quiet"]) == 0
        assert RunDirectory.open(run_dir).metrics("summary")[-1]["env_steps"] == 1500


@pytest.mark.slow
def test_resume_after_sigkill_keeps_every_score_and_continues(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    # Rounds of 5 scores every 5 episodes: the kill comes after the second, near 1000 steps.
    args = ["train", "--teacher", "side_press", "--run-dir", str(run_dir), *TINY]
    args += ["--stage1-every", "5"]
    args[args.index("--total-steps") + 1] = "2000"
    child = subprocess.Popen(
        [sys.executable, "-m", "custom_behaviors.cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    scores_path = run_dir / "scores.sqlite"
    deadline = time.time() + 240
    before: list[tuple] = []
    try:
        while time.time() < deadline and child.poll() is None:
            time.sleep(0.5)
            if (run_dir / "checkpoint" / "state.json").is_file() and scores_path.is_file():
                with sqlite3.connect(scores_path) as db:
                    before = db.execute("SELECT * FROM score_events ORDER BY seq").fetchall()
                if len(before) >= 10:
                    break
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    assert len(before) >= 10, "the child gave no scores before the deadline"
    with sqlite3.connect(scores_path) as db:
        after_kill = db.execute("SELECT * FROM score_events ORDER BY seq").fetchall()
    assert after_kill[: len(before)] == before  # nothing committed was lost

    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    with sqlite3.connect(scores_path) as db:
        final = db.execute("SELECT * FROM score_events ORDER BY seq").fetchall()
        asked = [row[0] for row in db.execute("SELECT episode_index FROM trajectories")]
    assert final[: len(after_kill)] == after_kill
    assert len(final) > len(after_kill)
    assert len(asked) == len(set(asked))  # no episode was asked about twice
    state = json.loads((run_dir / "checkpoint" / "state.json").read_text())
    assert state["env_steps"] == 2000
    # Every round after the first ranks its unscored episodes with the model trained so far,
    # except, maybe, the first after the resume: it may have fewer than 3 new episodes to rank.
    rounds = RunDirectory.open(run_dir).metrics("scoring")
    fidelities = [r["reward_fidelity"] for r in rounds if "reward_fidelity" in r]
    assert "reward_fidelity" not in rounds[0] and len(fidelities) >= len(rounds) - 2
    assert all(-1 <= f <= 1 for f in fidelities), fidelities


@pytest.mark.slow
def test_eval_prints_the_cross_teacher_matrix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for teacher in ("side_press", "tip_vertical"):
        config = tiny_config(
            teacher=teacher,
            total_steps=400,
            warmup_steps=200,
            eval_every=400,
            checkpoint_every=10_000,
        )
        Trainer(
            config, RunDirectory.create(tmp_path / teacher, config), show_progress=False
        ).train()
    capsys.readouterr()
    assert (
        main(
            [
                "eval",
                str(tmp_path / "side_press"),
                str(tmp_path / "tip_vertical"),
                "--episodes",
                "2",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "cross-teacher matrix" in out
    matrix = out.split("cross-teacher matrix")[1].splitlines()
    assert any(line.startswith("side_press (side_press)") for line in matrix)
    assert any(line.startswith("tip_vertical (tip_vertical)") for line in matrix)
    # The best evaluated policy, kept in RUN/best/, is judged the same way.
    best = ["eval", str(tmp_path / "side_press"), "--model", "best", "--episodes", "1"]
    assert main(best) == 0
    assert "side_press [best] (side_press)" in capsys.readouterr().out
    shutil.rmtree(tmp_path / "side_press" / "best")  # as a run from before RUN/best/
    assert main(best) == 2
    assert "keeps no best policy (best/)" in capsys.readouterr().err


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["--teacher", "no_such_teacher"],
            "unknown teacher 'no_such_teacher'; "
            "installed teachers: human, side_press, tip_vertical",
        ),
        (["--max-scores", "-5"], "--max-feedback -5: expected 0 or more"),
        (["--total-steps", "0"], "--total-steps 0: expected a positive number"),
    ],
)
def test_bad_settings_are_messages(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert main(["train", "--run-dir", str(tmp_path / "run"), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_unknown_label_mode_is_refused_by_argparse(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["train", "--label-mode", "fuzzy"])
    assert exit_info.value.code == 2
    assert "invalid choice: 'fuzzy'" in capsys.readouterr().err


def test_run_dirs_that_are_not_runs_or_are_damaged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["train", "--resume", str(tmp_path / "missing"), "--quiet"]) == 2
    assert "is not a run directory" in capsys.readouterr().err
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "config.json").write_text("{not json")
    assert main(["train", "--resume", str(damaged), "--quiet"]) == 2
    assert "damaged" in capsys.readouterr().err
    assert main(["eval", str(damaged)]) == 2
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    assert main(["train", "--run-dir", str(busy), "--quiet"]) == 2
    assert "already exists and is not empty" in capsys.readouterr().err
    assert (busy / "notes.txt").read_text() == "mine"  # nothing overwritten


def test_true_reward_is_the_teachers_per_step_intent(env) -> None:
    from custom_behaviors.reference_episodes import run_episode, side_press
    from custom_behaviors.teacher import load_teacher
    from custom_behaviors.teacher_models import ImperfectTeacher
    from custom_behaviors.training.rewards import TrueReward

    teacher = load_teacher("side_press")
    episode = run_episode(env, side_press, seed=4)
    # Noise is on scores only: the true reward of a noisy teacher is still the clean intent.
    reward = TrueReward(ImperfectTeacher(teacher, 0.8, seed=0))
    infos = [
        {
            name: getattr(episode, name)[t]
            for name in (
                "ee_position",
                "fingertip_position",
                "approach_axis",
                "gripper_x_axis",
                "gripper_y_axis",
                "button_position",
                "press_depth",
                "fingertip_contact",
                "side_contact",
                "is_success",
                "joint_positions",
            )
        }
        | {"touching_links": episode.touching_links[t]}
        for t in range(len(episode))
    ]
    per_step = [
        reward(episode.observations[t], episode.actions[t], infos[t], 0.0)
        for t in range(len(episode))
    ]
    np.testing.assert_allclose(per_step, teacher.intent(episode), rtol=1e-9)


@pytest.mark.slow
def test_a_noisy_teacher_is_judged_without_noise_and_resumes_its_noise_and_reward_scaling(
    tmp_path: Path,
) -> None:
    config = tiny_config(teacher_noise=0.8, eval_episodes=1, reward_scaling="standardize")
    trainer = Trainer(config, RunDirectory.create(tmp_path / "run", config), show_progress=False)
    noise_before = trainer.teacher.state_dict()
    trainer.evaluate(0)
    # Evaluating draws no noise, so how often a run evaluates cannot change its training scores.
    assert trainer.teacher.state_dict() == noise_before
    trainer.teacher.apply(trainer.teacher.chain[0], 5.0)  # noise drawn before the checkpoint
    trainer.learned.offset, trainer.learned.scale = 0.25, 0.5
    trainer.checkpoint(0)
    expected = [trainer.teacher.apply(trainer.teacher.chain[0], 5.0) for _ in range(8)]
    trainer.close()
    resumed = Trainer.resume(RunDirectory.open(tmp_path / "run"), show_progress=False)
    assert [resumed.teacher.apply(resumed.teacher.chain[0], 5.0) for _ in range(8)] == expected
    assert (resumed.learned.scaling, resumed.learned.offset, resumed.learned.scale) == (
        "standardize",
        0.25,
        0.5,
    )
    resumed.close()


def test_a_run_written_before_reward_scaling_keeps_training_on_raw_r_theta() -> None:
    old = TrainConfig().to_dict()
    del old["reward_scaling"]
    assert TrainConfig.from_dict(old).reward_scaling == "none"
    assert TrainConfig().reward_scaling == "standardize"


@pytest.mark.parametrize("setting", ["reward_precision", "sac_precision"])
def test_precision_auto_records_what_the_cpu_runs(
    setting: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    for native, resolved in ((True, "bf16"), (False, "fp32")):
        monkeypatch.setattr(config_module, "native_bf16", lambda native=native: native)
        assert getattr(TrainConfig(**{setting: "auto"}), setting) == resolved
    old = TrainConfig(**{setting: "bf16"}).to_dict()
    del old[setting]  # a run written before the setting trained in fp32
    assert getattr(TrainConfig.from_dict(old), setting) == "fp32"


def test_sac_precision_is_for_sac_only(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(UserError, match="--sac-precision bf16 is for --algorithm sac"):
        TrainConfig(algorithm="td3", sac_precision="bf16")
    monkeypatch.setattr(config_module, "native_bf16", lambda: True)
    assert TrainConfig(algorithm="td3", sac_precision="auto").sac_precision == "fp32"


@pytest.mark.slow
def test_the_exploration_bonus_trains_relabels_and_resumes(tmp_path: Path) -> None:
    config = tiny_config(exploration_bonus=0.5, exploration_decay=1e-4, total_steps=1200)
    trainer = Trainer(config, RunDirectory.create(tmp_path / "run", config), show_progress=False)
    trainer.train()
    rounds = RunDirectory.open(tmp_path / "run").metrics("scoring")
    betas = [r["exploration_beta"] for r in rounds]
    assert betas == sorted(betas, reverse=True) and betas[0] < 0.5  # it decays with env steps
    assert all(r["exploration_bonus"] > 0 for r in rounds)
    assert [r["env_steps"] for r in rounds][-1] <= 1200
    buffer = trainer.agent.replay_buffer
    states, actions = buffer.next_observations[:1200, 0], buffer.actions[:1200, 0]
    relabelled = buffer.rewards[:1200, 0]
    agent_reward = trainer.learned.predict_rewards(states, actions)
    plain = (trainer.learned.model.predict_rewards(states, actions) - trainer.learned.offset) / (
        trainer.learned.scale
    )
    assert np.all(agent_reward > plain)  # a spread is never negative, and here never nil
    # The last round relabelled what the buffer held then, with beta at that step.
    last = int(rounds[-1]["env_steps"])
    trainer.learned.env_steps = last
    np.testing.assert_allclose(
        relabelled[:last], trainer.learned.predict_rewards(states, actions)[:last], rtol=1e-5
    )
    trainer.close()
    resumed = Trainer.resume(RunDirectory.open(tmp_path / "run"), show_progress=False)
    assert resumed.learned.env_steps == 1200 and resumed.learned.member_scales is not None
    # No score came after the checkpoint: r_theta and the buffer's rewards are the
    # checkpoint's, as the unbroken run had them (tests/test_exact_resume.py).
    np.testing.assert_array_equal(resumed.agent.replay_buffer.rewards[:1200, 0], relabelled)
    resumed.close()
    # A score given after the checkpoint (a kill between a round and the next checkpoint):
    # resuming retrains r_theta on every score and relabels the buffer with the bonus at the
    # resumed step, before any step is taken.
    buffer = ScoringBuffer(tmp_path / "run" / "scores.sqlite")
    late = buffer.add_trajectory(states[:100], actions[:100], episode_index=10_000)
    buffer.record_score(late, 7.0, "side_press")
    buffer.close()
    resumed = Trainer.resume(RunDirectory.open(tmp_path / "run"), show_progress=False)
    rewards = resumed.agent.replay_buffer.rewards[:1200, 0]
    assert not np.allclose(rewards, relabelled)
    np.testing.assert_allclose(
        rewards, resumed.learned.predict_rewards(states, actions), rtol=1e-5, atol=1e-6
    )
    resumed.close()
