"""`--example-episodes`: scripted examples scored before training, kept through a failure."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pytest

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.reference_episodes import REFERENCE_GROUPS
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.example_episodes import check_example_settings

# The shortest run that trains, evaluates and ranks the references: 100 env steps past warm-up.
SHORT = [
    "--total-steps",
    "400",
    "--warmup-steps",
    "300",
    "--eval-every",
    "400",
    "--eval-episodes",
    "1",
    "--checkpoint-every",
    "400",
    "--batch-size",
    "32",
    "--reward-updates",
    "5",
    "--threads",
    "1",
    "--quiet",
]

# Scores an episode by how far the hand ends up from where it started, so that the examples'
# scores differ; breaks on its fifth call while BROKEN.
MEASURING = """
import numpy as np
from custom_behaviors.teacher import Teacher

CALLS = []


class Measuring(Teacher):
    name = "measuring"
    description = "scores the distance the hand travelled; breaks on its fifth score"

    def score(self, episode):
        CALLS.append(1)
        if BROKEN and len(CALLS) == 5:
            raise ValueError("my teacher broke")
        travel = np.linalg.norm(episode.ee_position[-1] - episode.ee_position[0])
        return float(min(10.0, 20.0 * travel))
"""


def _examples(run_dir: Path) -> list[tuple[int, str, int]]:
    """(episode index, group, answers) of each stored example, by id."""
    with sqlite3.connect(run_dir / "scores.sqlite") as db:
        rows = db.execute(
            "SELECT t.episode_index, t.metadata, COUNT(e.seq) FROM trajectories t "
            "LEFT JOIN score_events e ON e.trajectory_id = t.id "
            "WHERE t.episode_index < 0 GROUP BY t.id ORDER BY t.id"
        ).fetchall()
    return [(index, json.loads(metadata)["example"], answers) for index, metadata, answers in rows]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--example-episodes", "-2"], "--example-episodes -2: expected 0 or more"),
        (
            ["--example-episodes", "1", "--reward", "true"],
            "--example-episodes 1: examples are scored to teach a learned reward",
        ),
        (
            ["--example-episodes", "1", "--feedback", "preferences"],
            "--example-episodes 1 is a setting of --feedback scores",
        ),
        (
            ["--example-episodes", "2", "--max-feedback", "20"],
            f"--example-episodes 2 asks for {2 * len(REFERENCE_GROUPS)} scores before training",
        ),
    ],
)
def test_examples_that_cannot_be_given_are_refused_leaving_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    run_dir = tmp_path / "run"
    assert main(["train", "--run-dir", str(run_dir), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not run_dir.exists()


def test_examples_need_a_robot_and_task_the_scripts_drive() -> None:
    with pytest.raises(UserError, match="--robot my_arm --task push_button"):
        check_example_settings(TrainConfig(robot="my_arm", example_episodes=1))


@pytest.mark.parametrize(
    ("settings", "expected"),
    [
        ({}, 2),  # a program scores a learned reward on the Panda: two examples a group
        ({"robot": "panda_wrist_force"}, 2),
        ({"teacher": "human"}, 0),  # a person asks for them
        ({"max_feedback": 2 * 2 * len(REFERENCE_GROUPS) - 1}, 0),  # over half the budget
        ({"max_feedback": 2 * 2 * len(REFERENCE_GROUPS)}, 2),
        ({"feedback": "preferences"}, 0),
        ({"reward": "true"}, 0),
        ({"robot": "my_arm"}, 0),  # the scripts drive the Panda only
        ({"example_episodes": 0}, 0),
        ({"teacher": "human", "example_episodes": 1}, 1),
    ],
)
def test_the_default_gives_examples_where_a_program_scores_and_they_fit(
    settings: dict[str, object], expected: int
) -> None:
    config = TrainConfig(**settings)
    assert config.example_episodes == expected
    assert TrainConfig.from_dict(config.to_dict()).example_episodes == expected  # as resumed


def test_a_run_from_before_the_examples_resumes_without_them() -> None:
    old = TrainConfig().to_dict()
    del old["example_episodes"]
    assert TrainConfig.from_dict(old).example_episodes == 0


@pytest.mark.slow
def test_examples_are_scored_first_and_a_teacher_that_breaks_among_them_loses_none(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plugin = tmp_path / "measuring.py"
    plugin.write_text("BROKEN = True\n" + MEASURING)
    run_dir = tmp_path / "run"
    teacher = f"{plugin}:Measuring"
    args = ["train", "--teacher", teacher, "--example-episodes", "1", "--run-dir", str(run_dir)]
    args += ["--stage1-every", "3"]  # a policy round after 3 episodes, within the 4 of the run
    assert main([*args, *SHORT]) == 2
    err = capsys.readouterr().err
    assert "teacher 'measuring' raised" in err and "my teacher broke" in err
    # Every example is stored before the teacher is asked; the four it scored are kept.
    examples = _examples(run_dir)
    assert [index for index, _, _ in examples] == [-(k + 1) for k in range(len(REFERENCE_GROUPS))]
    assert [group for _, group, _ in examples] == [group.name for group in REFERENCE_GROUPS]
    assert [answers for _, _, answers in examples] == [1] * 4 + [0] * (len(REFERENCE_GROUPS) - 4)

    plugin.write_text("BROKEN = False\n" + MEASURING)
    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    # The resumed run asked about the twelve left, the same stored episodes, once each.
    assert [answers for _, _, answers in _examples(run_dir)] == [1] * len(REFERENCE_GROUPS)
    events = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    examples_events = [event for event in events if event["kind"] == "examples"]
    assert len(examples_events) == 1  # the broken round logged nothing
    logged = examples_events[0]
    assert logged["groups"] == [group.name for group in REFERENCE_GROUPS[4:]]
    assert logged["scores_used"] == len(REFERENCE_GROUPS) and "reward_loss" in logged
    assert len(set(logged["scores"])) > 1  # the hand travels differently in different examples
    # Policy rounds follow, and training episodes keep their numbers from 0.
    rounds = [event for event in events if event["kind"] == "scoring"]
    assert rounds and min(rounds[0]["scored_episodes"]) >= 0
    assert events[-1]["kind"] == "summary" and events[-1]["scores_used"] > len(REFERENCE_GROUPS)
