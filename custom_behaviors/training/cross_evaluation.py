"""`custom-behaviors eval`: trained policies judged by teachers, the cross-teacher matrix."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from custom_behaviors import registry
from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.best_model import EVALUATION_FILE
from custom_behaviors.training.checkpoint import AGENT_FILE
from custom_behaviors.training.evaluation import judge, run_policy
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.summary import format_table


def evaluate_runs(
    run_paths: Sequence[Path],
    teacher_specs: Sequence[str] | None,
    episodes: int,
    model: str = "final",
) -> str:
    """A table: one row per run and teacher (success, style success, teacher score), then the
    matrix of style success (rows: the teacher each run trained on; columns: judging teacher).
    `model`: each run's final policy (or, before it has one, its last checkpoint's), or "best",
    the one its best evaluation found (RUN/best/)."""
    if episodes <= 0:
        raise UserError(f"--episodes {episodes}: expected a positive number")
    specs = list(teacher_specs) if teacher_specs else list(registry.registered("teachers"))
    teachers = [load_teacher(spec) for spec in specs]
    if not teacher_specs:  # by default, those that can judge an episode alone
        teachers = [teacher for teacher in teachers if not teacher.interactive]
    for teacher in teachers:
        if teacher.interactive:
            raise UserError(
                f"teacher {teacher.name!r} is a person scoring on the page during training; "
                "eval cannot ask them about its episodes. Judge by a scripted teacher "
                "(custom-behaviors teachers lists them), or leave --teacher out"
            )
    rows, matrix = [], []
    for path in run_paths:
        run = RunDirectory.open(path)
        config = run.config()
        model_path = run.path / layout.FINAL_MODEL
        if model == "best":
            model_path = _best_model_path(run)
        elif not model_path.is_file():
            checkpoint = run.latest_checkpoint()
            if checkpoint is None:
                raise UserError(
                    f"{run.path} has no trained agent yet ({layout.FINAL_MODEL} or a checkpoint)"
                )
            model_path = checkpoint / AGENT_FILE
        label = run.path.name + (" [best]" if model == "best" else "")
        agent = load_agent(config, model_path, env=None)
        env = RobotTaskEnv(robot=config.robot, task=config.task)  # the run's own robot and task
        records = run_policy(
            env, lambda obs, agent=agent: agent.predict(obs, deterministic=True)[0], episodes
        )
        env.close()
        judged = [judge(records, teacher) for teacher in teachers]
        for metrics in judged:
            rows.append(
                (
                    label,
                    config.teacher,
                    metrics.teacher,
                    f"{metrics.success:.0%}",
                    f"{metrics.style_success:.0%}",
                    metrics.teacher_score,
                )
            )
        matrix.append((f"{label} ({config.teacher})", *[f"{m.style_success:.0%}" for m in judged]))
    table = format_table(
        ("run", "trained on", "judged by", "success", "style success", "teacher score"), rows
    )
    cross = format_table(("style success: run \\ teacher", *[t.name for t in teachers]), matrix)
    return f"{table}\n\ncross-teacher matrix ({episodes} episodes each)\n{cross}"


def _best_model_path(run: RunDirectory) -> Path:
    folder = run.whole_folder(layout.BEST, EVALUATION_FILE)
    if folder is None:
        raise UserError(
            f"{run.path} keeps no best policy ({layout.BEST}/): it has not been evaluated yet, "
            "or it was trained before runs kept one; leave --model out for its final policy"
        )
    return folder / layout.FINAL_MODEL
