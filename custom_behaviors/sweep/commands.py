"""`custom-behaviors sweep`, `sweep-report` and `sweep-archive`: the CLI side of sweeps.

Only argparse here at import: Ray and matplotlib are imported inside the handlers, so
`custom-behaviors --help` and every other command work without the sweep extra.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from custom_behaviors.errors import UserError

# report imports neither Ray nor matplotlib at import
from custom_behaviors.sweep.report import CURVES_FILE, FEEDBACK_POINTS, REPORT_FILE, STYLE_TARGET

CROSS_EPISODES = 20  # episodes of each finished trial's final model per other teacher


def add_sweep_commands(subparsers: Any) -> None:
    """Add `sweep` and `sweep-report` to the CLI's subparsers."""
    sweep = subparsers.add_parser(
        "sweep",
        help="train a grid of settings x seeds on Ray Tune, then report",
        description="Each trial is an ordinary run directory under OUT/trials/. Started again "
        "with the same --out, a sweep keeps finished trials and resumes the others.",
    )
    sweep.add_argument(
        "spec", type=Path, metavar="SPEC.toml", help="[base], [grid] and [seeds] of the sweep"
    )
    sweep.add_argument(
        "--address", help="join this Ray cluster (HEAD:6379) instead of starting Ray here"
    )
    sweep.add_argument(
        "--max-concurrent",
        type=int,
        metavar="N",
        help="trials at a time (default: one per core here; with --address, "
        "as many as the cluster fits)",
    )
    sweep.add_argument(
        "--out", type=Path, metavar="DIR", help="the sweep's folder (default: sweeps/SPEC-NAME)"
    )
    sweep.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="PATTERN",
        help="run only the trials whose names (as under OUT/trials/) match this shell-style "
        "pattern, e.g. '*-seed2' or 'teacher=tip_vertical,*' (repeatable); the report covers "
        "every trial in OUT. Two sweeps of one spec and --out with disjoint --only run side by "
        "side, each in its own order",
    )
    _add_report_options(sweep)
    sweep.set_defaults(handler=_sweep)

    report = subparsers.add_parser(
        "sweep-report", help="the table and learning curves of a sweep, finished or not"
    )
    report.add_argument("dir", type=Path, metavar="DIR", help="a sweep's --out folder")
    _add_report_options(report)
    report.set_defaults(handler=_sweep_report)

    archive = subparsers.add_parser(
        "sweep-archive",
        help="copy a sweep's finished trials' metrics (no checkpoints) to DEST, with their report",
        description="DEST is a sweep folder of a few hundred KB: sweep-report reads it, and "
        "a sweep started with it as --out runs only the trials it lacks.",
    )
    archive.add_argument("dir", type=Path, metavar="DIR", help="a sweep's --out folder")
    archive.add_argument("dest", type=Path, metavar="DEST", help="a new folder, or its archive")
    _add_report_options(archive)
    archive.set_defaults(handler=_sweep_archive)


def _add_report_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--target",
        type=float,
        default=STYLE_TARGET,
        metavar="F",
        help="style success that counts as reaching the style, a fraction in (0, 1] "
        f"(default: {STYLE_TARGET:g}): the report's first success per seed",
    )
    parser.add_argument(
        "--cross-episodes",
        type=int,
        default=CROSS_EPISODES,
        metavar="N",
        help="episodes to judge each finished trial's final model by the other "
        "installed teachers, cached in the trial (0: only its own teacher; "
        f"default: {CROSS_EPISODES})",
    )
    parser.add_argument(
        "--at-feedback",
        default=",".join(map(str, FEEDBACK_POINTS)),
        metavar="N,N,...",
        help="also tabulate style success at these feedback budgets (scores or answered "
        "queries; '' for none; default: %(default)s)",
    )


def feedback_points(text: str) -> tuple[int, ...]:
    """`--at-feedback`'s budgets, in increasing order."""
    points = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        if not item.isdigit() or int(item) < 1:
            raise UserError(
                f"--at-feedback {text!r}: {item!r} is not a positive whole number of feedback "
                "items (expected e.g. 50,100,300)"
            )
        points.append(int(item))
    return tuple(sorted(set(points)))


def _check_counts(args: argparse.Namespace) -> None:
    args.at_feedback = feedback_points(args.at_feedback)
    if args.cross_episodes < 0:
        raise UserError(f"--cross-episodes {args.cross_episodes}: expected 0 or more")
    if not 0.0 < args.target <= 1.0:
        raise UserError(f"--target {args.target}: expected a fraction in (0, 1]")
    if getattr(args, "max_concurrent", None) is not None and args.max_concurrent < 1:
        raise UserError(f"--max-concurrent {args.max_concurrent}: expected a positive number")


def _sweep(args: argparse.Namespace) -> int:
    from custom_behaviors.sweep.out_folder import check_out, write_sweep
    from custom_behaviors.sweep.runner import check_address, require_ray, run_sweep
    from custom_behaviors.sweep.spec import load_spec, pick_trials

    _check_counts(args)
    spec = load_spec(args.spec)  # everything is checked before Ray starts or OUT is made
    trials = pick_trials(spec.trials(), args.only)
    out = args.out if args.out is not None else Path("sweeps") / args.spec.stem
    changed = check_out(out, spec, args.spec)
    require_ray()
    check_address(args.address)
    if "base" in changed:
        print(
            f"sweep: {args.spec}'s [base] differs from the one {out} was started with; every "
            "trial run so far resolves alike under it, so the sweep goes on under this spec"
        )
    if "seeds" in changed:
        print(
            f"sweep: {args.spec} adds seeds to those {out} was started with; the trials run "
            "so far are kept, and the new seeds' trials run"
        )
    if args.only:
        print(f"sweep: --only picks {len(trials)} of the spec's {len(spec.trials())} trials")
    write_sweep(out, spec, args.spec)
    failed = run_sweep(trials, out, args.address, args.max_concurrent, args.cross_episodes)
    _print_report(out, args.cross_episodes, args.target, args.at_feedback)
    return 1 if failed else 0


def _sweep_report(args: argparse.Namespace) -> int:
    from custom_behaviors.sweep.out_folder import read_sweep

    _check_counts(args)
    read_sweep(args.dir)  # a clear error for a folder that is not a sweep, before matplotlib
    _require_matplotlib("sweep-report")
    _print_report(args.dir, args.cross_episodes, args.target, args.at_feedback)
    return 0


def _sweep_archive(args: argparse.Namespace) -> int:
    from custom_behaviors.sweep.archive import archive_sweep
    from custom_behaviors.sweep.out_folder import read_sweep
    from custom_behaviors.sweep.report import write_report

    _check_counts(args)
    read_sweep(args.dir)  # a clear error for a folder that is not a sweep, before matplotlib
    _require_matplotlib("sweep-archive")

    tables: list[str] = []

    def report(folder: Path) -> None:  # the archive's own, from its trials (archive.py)
        tables.append(write_report(folder, args.cross_episodes, args.target, args.at_feedback)[0])

    archived = archive_sweep(args.dir, args.dest, report)
    print(f"{args.dest}: {len(archived)} finished trials ({', '.join(archived) or 'none'})")
    print(f"\n{tables[0]}\n\nreport: {args.dest / REPORT_FILE}\ncurves: {args.dest / CURVES_FILE}")
    return 0


def _require_matplotlib(command: str) -> None:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise UserError(f'{command} needs matplotlib: pip install -e ".[sweep]"') from None


def _print_report(
    out: Path, cross_episodes: int, target: float, at_feedback: tuple[int, ...]
) -> None:
    from custom_behaviors.sweep.report import write_report

    text, report, curves = write_report(out, cross_episodes, target, at_feedback)
    print(text)
    print(f"\nreport: {report}\ncurves: {curves}")
