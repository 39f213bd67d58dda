"""A run ends once its teacher is satisfied; resume of a finished run trains on only when asked."""

from __future__ import annotations

from pathlib import Path

import pytest

from custom_behaviors.cli import main
from custom_behaviors.training.run_directory import RunDirectory
from tests.test_training import TINY

HAPPY = """
from custom_behaviors.teacher import Teacher


class Happy(Teacher):
    name = "happy"
    description = "satisfied with anything"

    def score(self, episode):
        return 5.0

    def satisfied(self, episode):
        return True
"""


def _tiny(total_steps: int) -> list[str]:
    args = [*TINY]
    args[args.index("--total-steps") + 1] = str(total_steps)
    args[args.index("--eval-every") + 1] = "300"
    args[args.index("--checkpoint-every") + 1] = "300"
    return args


@pytest.fixture
def happy(tmp_path: Path) -> str:
    path = tmp_path / "happy.py"
    path.write_text(HAPPY)
    return f"{path}:Happy"


@pytest.mark.slow
def test_a_satisfied_teacher_ends_the_run_and_resume_needs_a_new_budget(
    tmp_path: Path, happy: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    assert main(["train", "--teacher", happy, "--run-dir", str(run_dir), *_tiny(3000)]) == 0
    out = capsys.readouterr().out
    assert "stopped at 600 env steps: style success >= 90% at 2 evaluations in a row" in out
    run = RunDirectory.open(run_dir)
    assert [e["env_steps"] for e in run.metrics("eval")] == [300, 600]
    assert run.finished()["stopped"] == "satisfied" and run.finished()["env_steps"] == 600
    assert (run_dir / "model.zip").is_file()

    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "finished at 600 env steps (its teacher was satisfied)" in err and "--total-steps" in err
    assert len(run.metrics("summary")) == 1  # refused: nothing was added

    assert main(["train", "--resume", str(run_dir), "--total-steps", "1200", "--quiet"]) == 0
    assert "the step budget" in capsys.readouterr().out
    assert [e["env_steps"] for e in run.metrics("eval")] == [300, 600, 900, 1200]  # no second stop
    assert run.finished()["stopped"] == "step budget"


@pytest.mark.slow
def test_a_met_threshold_is_confirmed_confirm_after_steps_on_also_across_a_resume(
    tmp_path: Path, happy: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    # The budget ends at the first met evaluation, before its confirmation is due.
    args = ["--run-dir", str(run_dir), "--confirm-after", "100", *_tiny(300)]
    assert main(["train", "--teacher", happy, *args]) == 0
    assert "the step budget" in capsys.readouterr().out
    run = RunDirectory.open(run_dir)
    assert [e["env_steps"] for e in run.metrics("eval")] == [300]

    # Resumed, the confirmation is still due at 400, not at the next regular evaluation (600).
    assert main(["train", "--resume", str(run_dir), "--total-steps", "1200", "--quiet"]) == 0
    assert "stopped at 400 env steps" in capsys.readouterr().out
    assert [e["env_steps"] for e in run.metrics("eval")] == [300, 400]
    assert run.finished()["stopped"] == "satisfied"


@pytest.mark.slow
def test_full_budget_trains_every_step(
    tmp_path: Path, happy: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    assert (
        main(["train", "--teacher", happy, "--run-dir", str(run_dir), "--full-budget", *_tiny(900)])
        == 0
    )
    run = RunDirectory.open(run_dir)
    assert run.config().stop_style_success == 0.0
    assert [e["env_steps"] for e in run.metrics("eval")] == [300, 600, 900]
    assert "the step budget (--total-steps 900)" in capsys.readouterr().out


@pytest.mark.slow
def test_task_and_robot_from_the_cli_are_kept_in_the_config(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    args = ["train", "--task", "push_button", "--robot", "panda", "--teacher", "side_press"]
    assert main([*args, "--run-dir", str(run_dir), *_tiny(300)]) == 0
    config = RunDirectory.open(run_dir).config()
    assert (config.task, config.robot) == ("push_button", "panda")
    assert main(["eval", str(run_dir), "--episodes", "1"]) == 0


@pytest.mark.parametrize(
    "flag, value, message",
    [
        ("--teacher", "no_such_teacher", "unknown teacher 'no_such_teacher'"),
        ("--task", "no_such_task", "unknown task 'no_such_task'"),
        ("--robot", "nowhere.py:Arm", "no such file 'nowhere.py'"),
    ],
)
def test_a_refused_run_leaves_nothing_behind(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    flag: str,
    value: str,
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    for _ in range(2):  # the second time names the same problem, not "already exists"
        assert main(["train", flag, value, *_tiny(300)]) == 2
        assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
