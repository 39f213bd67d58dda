"""`custom-behaviors check-teacher SPEC`: score reference episodes before training, and warn.

The work is in `custom_behaviors.teacher_check`; this module is its argparse side, added to the
CLI by one call of `add_check_teacher_command`.
"""

from __future__ import annotations

import argparse
from typing import Any

from custom_behaviors.errors import UserError

DEFAULT_EPISODES = 3  # per group (random: 10): 43 episodes, 10-20 s on these machines


def add_check_teacher_command(subparsers: Any) -> None:
    """Add `check-teacher` to the CLI's subparsers."""
    parser = subparsers.add_parser(
        "check-teacher",
        help="score fixed reference episodes with a teacher before training, and warn "
        "where it cannot teach",
        description="Runs seeded reference episodes in the default env (random actions, the "
        "built-in styles' presses, fingertip presses at tilts 15-75 degrees, slow, light and "
        "hard presses, late and brief presses of each built-in style and of whichever other "
        "group the teacher's style is, a hover above the cap), scores "
        "them with the teacher and prints, per group, the score spread, full 10s, satisfied "
        "and the rank by median; then warnings. "
        "Exits 0 with warnings, 2 if the teacher cannot be loaded.",
    )
    parser.add_argument(
        "spec", metavar="SPEC", help="a teacher: registered name, module:Class or file.py:Class"
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        metavar="N",
        help=f"episodes per reference group (default: {DEFAULT_EPISODES})",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="episode i of every group uses seed + i (default: 0)"
    )
    parser.add_argument(
        "--teacher-noise",
        default="",
        metavar="NOISE",
        help="also score every episode through these imperfections (as train's --teacher-noise, "
        "e.g. integer or gauss:0.4,integer) and show how many of the pairs the teacher orders "
        "keep their order",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=_check_teacher)


def _check_teacher(args: argparse.Namespace) -> int:
    from custom_behaviors import teacher_check, teacher_noise_check
    from custom_behaviors.reference_episodes import REFERENCE_GROUPS
    from custom_behaviors.teacher import load_teacher
    from custom_behaviors.teacher_models import make_imperfect

    if args.episodes < 1:
        raise UserError(f"--episodes must be at least 1, got {args.episodes}")
    teacher = load_teacher(args.spec)  # UserError (exit 2) if it cannot be loaded
    make_imperfect(teacher, args.teacher_noise, args.seed)  # a bad spec: refused before the run
    by_group, results = teacher_check.check_references(
        teacher, REFERENCE_GROUPS, args.episodes, args.seed, show_progress=not args.quiet
    )
    last_seed = args.seed + args.episodes - 1
    seeds = str(args.seed) if last_seed == args.seed else f"{args.seed}-{last_seed}"
    print(f"teacher {teacher.name!r}: {teacher.description}")
    print(f"{args.episodes} episodes per group (seeds {seeds}); scores 0-10\n")
    print(teacher_check.check_table(results))
    print(f"\nrank order by median score: {teacher_check.rank_order(results)}")
    warnings = teacher_check.check_warnings(results)
    if args.teacher_noise:
        scored = teacher_noise_check.score_with_noise(
            teacher, args.teacher_noise, by_group, seed=args.seed
        )
        rows = teacher_noise_check.order_kept(scored)
        print(
            f"\nunder --teacher-noise {args.teacher_noise} "
            f"({teacher_noise_check.NOISE_DRAWS} draws per episode): the pairs the teacher "
            f"orders, as the imperfect teacher orders them\n"
        )
        print(teacher_noise_check.order_table(rows))
        warnings += teacher_noise_check.noise_warnings(rows, args.teacher_noise)
    if warnings:
        print("\nwarnings:")
        for warning in warnings:
            print(f"- {warning}")
    else:
        print("\nno warnings")
    return 0
