"""The `custom-behaviors` command: train, eval, view, teachers."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

from custom_behaviors.errors import UserError, is_disk_full
from custom_behaviors.human.options import add_page_flags
from custom_behaviors.sweep.commands import add_sweep_commands
from custom_behaviors.teacher_check_command import add_check_teacher_command
from custom_behaviors.training.config import RENAMED, TrainConfig


def add_train_settings(parser: argparse.ArgumentParser) -> None:
    """One flag per `TrainConfig` field, defaulting to None so only given ones override."""
    old_names = {new: old for old, new in RENAMED.items()}
    for entry in fields(TrainConfig):
        flags = [
            "--" + name.replace("_", "-")
            for name in (entry.name, old_names.get(entry.name))
            if name
        ]
        kind = type(entry.default)
        parser.add_argument(
            *flags,
            dest=entry.name,
            type=kind,
            default=None,
            choices=entry.metadata.get("choices"),
            help=f"{entry.metadata['help']} (default: {entry.default})",
        )


RESUME_EXTENDS = ("total_steps", "max_feedback")  # the budgets a resumed run may raise


def _train(args: argparse.Namespace) -> int:
    from custom_behaviors.training.preflight import check_plugins
    from custom_behaviors.training.run_directory import RunDirectory
    from custom_behaviors.training.summary import (
        best_line,
        recheck_line,
        reference_line,
        stop_line,
        summary_table,
    )
    from custom_behaviors.training.thread_advice import busy_cores, busy_machine_note
    from custom_behaviors.training.trainer import Trainer

    settings = {
        entry.name: getattr(args, entry.name)
        for entry in fields(TrainConfig)
        if getattr(args, entry.name) is not None
    }
    if args.full_budget:
        if args.resume is not None:
            raise UserError(
                "--full-budget is a setting of a new run; on --resume, --total-steps trains on"
            )
        settings["stop_style_success"] = 0.0
    if args.resume is not None:
        fixed = [key for key in settings if key not in RESUME_EXTENDS]
        if fixed:
            dropped = ", ".join("--" + key.replace("_", "-") for key in fixed)
            raise UserError(
                f"--resume continues a run with its own settings; drop {dropped} "
                f"(only --total-steps and --max-feedback may be raised on resume)"
            )
        run = RunDirectory.open(args.resume)
        finished = run.finished()
        if finished is not None and "total_steps" not in settings:
            why = (
                "its teacher was satisfied"
                if finished.get("stopped") == "satisfied"
                else "its step budget was spent"
            )
            raise UserError(
                f"{run.path} finished at {finished.get('env_steps')} env steps ({why}); "
                f"to train on, give --total-steps N with N above {finished.get('env_steps')}"
            )
        if settings:
            run.extend(**settings)
        trainer = Trainer.resume(run, show_progress=not args.quiet)
    else:
        config = TrainConfig(**settings)
        check_plugins(config)  # before anything is written: a refused command leaves nothing behind
        run_dir = (
            args.run_dir
            or Path("runs")
            / f"{config.teacher.replace('/', '_').replace(':', '_')}-seed{config.seed}"
        )
        trainer = Trainer(
            config, RunDirectory.create(run_dir, config), show_progress=not args.quiet
        )
    print(f"run directory: {trainer.run.path}", file=sys.stderr)
    note = busy_machine_note(trainer.config.threads, busy_cores())
    if note is not None:
        print(note, file=sys.stderr)
    try:
        summary = trainer.train()
    except Exception as error:
        if not is_disk_full(error):
            raise
        # The last whole checkpoint and every committed score are still on disk.
        raise UserError(
            f"the disk is full ({error}); free some space, then continue with "
            f"custom-behaviors train --resume {trainer.run.path} (every score given so far is "
            "kept, and the run goes on from its last checkpoint)"
        ) from None
    print(summary_table([summary]))
    print(stop_line(summary, trainer.config))
    lines = (
        best_line(summary, trainer.run.path),
        reference_line(summary),
        recheck_line(summary),
    )
    for line in lines:
        if line is not None:
            print(line)
    return 0


def _eval(args: argparse.Namespace) -> int:
    from custom_behaviors.training.cross_evaluation import evaluate_runs

    print(evaluate_runs(args.runs, args.teacher or None, args.episodes, args.model))
    return 0


def _view(args: argparse.Namespace) -> int:
    from custom_behaviors.recording import view_run

    mode = "spawn" if args.spawn else "serve" if args.serve else "save"
    path = view_run(args.run, args.episode, mode)
    if mode == "save":
        print(f"wrote {path}\nopen it with: rerun {path}")
    return 0


def _teachers(args: argparse.Namespace) -> int:
    from custom_behaviors.teacher_listing import teacher_table

    print(teacher_table())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="custom-behaviors", description="Teach a robot arm a task your way, from your scores."
    )
    commands = parser.add_subparsers(dest="command", required=True)

    train = commands.add_parser(
        "train", help="train a policy and a reward from a teacher's scores or preferences"
    )
    add_train_settings(train)
    train.add_argument(
        "--run-dir", type=Path, help="where the run is written (default: runs/TEACHER-seedN)"
    )
    train.add_argument(
        "--resume",
        type=Path,
        metavar="RUN",
        help="continue a stopped run from its last checkpoint "
        "(with --total-steps or --max-feedback: train on past the old budget)",
    )
    train.add_argument(
        "--full-budget",
        action="store_true",
        help="train all --total-steps, even once the "
        "teacher is satisfied (the same as --stop-style-success 0)",
    )
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.set_defaults(handler=_train)
    add_page_flags(train)

    evaluate = commands.add_parser(
        "eval", help="success and style success of trained policies under teachers"
    )
    evaluate.add_argument("runs", type=Path, nargs="+", metavar="RUN")
    evaluate.add_argument(
        "--teacher",
        action="append",
        help="a teacher to judge by (repeatable; default: all installed)",
    )
    evaluate.add_argument(
        "--episodes", type=int, default=20, help="evaluation episodes per run (default: 20)"
    )
    evaluate.add_argument(
        "--model",
        choices=("final", "best"),
        default="final",
        help="which policy of each run: the final one (default), or the best one its "
        "evaluations found, kept in RUN/best/",
    )
    evaluate.set_defaults(handler=_eval)

    view = commands.add_parser(
        "view", help="learned per-step reward vs the teacher's intent, and the arm, in rerun"
    )
    view.add_argument("run", type=Path, metavar="RUN")
    view.add_argument("--episode", type=int, help="only this recorded episode index")
    how = view.add_mutually_exclusive_group()
    how.add_argument(
        "--spawn", action="store_true", help="open the native viewer (needs a display)"
    )
    how.add_argument("--serve", action="store_true", help="serve the web viewer")
    view.set_defaults(handler=_view)

    teachers = commands.add_parser("teachers", help="list the installed teachers")
    teachers.set_defaults(handler=_teachers)
    add_sweep_commands(commands)
    add_check_teacher_command(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = args.handler(args)
        sys.stdout.flush()  # inside the try: a closed pipe shows here, not at interpreter exit
        return code
    except BrokenPipeError:
        # The reader stopped reading (`custom-behaviors sweep-report DIR | head`): not an error
        # to report. Point stdout at devnull so the exit's own flush does not raise again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # what a shell reports for a command ended by SIGPIPE: 128 + 13
    except UserError as error:
        print(f"custom-behaviors: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("custom-behaviors: interrupted; every score given so far is saved", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
