"""Which settings go with which kind of feedback, checked when a run's config is built.

Scores (the paper's method) and pairwise preferences of segments (the PEBBLE baseline) share
one loop, one budget and most settings; the rest belong to one kind only. A setting of the
other kind given a value other than its default is refused rather than silently ignored.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from custom_behaviors.env import EPISODE_LENGTH
from custom_behaviors.errors import UserError
from custom_behaviors.reference_episodes import REFERENCE_GROUPS, REFERENCE_ROBOTS, REFERENCE_TASK
from custom_behaviors.teacher_models import parse_imperfections

if TYPE_CHECKING:  # config.py calls this from TrainConfig.__post_init__
    from custom_behaviors.training.config import TrainConfig

FEEDBACKS = ("scores", "preferences")
PREFERENCE_SELECTIONS = ("disagreement", "uniform")
PEBBLE_PRETRAIN_STEPS = 9_000  # PEBBLE's button-press scripts: num_unsup_steps=9000
# The scores loop's stage switch and stage-1 cap (benchmarks/README.md, "The stage switch").
# The cap is the kind's: preferences have no round mean to switch on, so by default their
# stage 1 lasts the whole budget, as in PEBBLE.
SCORES_STAGE2_SWITCH = 5.0
SCORES_STAGE1_MAX = 150
# The exploration bonus's beta_0 with scores (benchmarks/README.md, "Exploration bonus"); the
# PEBBLE baseline keeps PEBBLE's reward, without it.
SCORES_EXPLORATION_BONUS = 0.5
# Scored examples per reference group, by default with scores (benchmarks/README.md, "The
# force preference put on the pose"): with them both new teachers learned on 3 of 3 seeds, and
# gentle_press on none of 3 without. Not where a person scores (34 clips before the arm moves:
# they ask for them), nor where they would take more than EXAMPLES_MAX_SHARE of the budget.
DEFAULT_EXAMPLE_EPISODES = 2
EXAMPLES_MAX_SHARE = 0.5
PERSON_TEACHERS = ("human",)
RECHECKS = ("auto", "on", "off")
# Imperfections that --recheck-scores auto asks again about: a mistake is drawn afresh at each
# ask, so a second answer undoes it (benchmarks/README.md, "Asking again about surprising
# scores"). Gaussian noise is redrawn too, but a draw rarely lies 2 points out (sigma 0.9 at
# 0.8) and asking again under it is not measured; integer, myopic and skip give the same value.
REDRAWN_IMPERFECTIONS = ("mistake",)
# Imperfections that change a 0-10 score, and those that only an answer to a query has.
SCORE_ONLY_IMPERFECTIONS = ("gauss", "integer")
PREFERENCE_ONLY_IMPERFECTIONS = ("equal",)
# Settings of one kind only, with their defaults.
SCORE_SETTINGS = {
    "label_mode": "adaptive",
    "pair_sampling": "priority",
    "query_selection": "kmeans",
    "example_episodes": 0,
    "reward_fit_accuracy": 0.0,
}
PREFERENCE_SETTINGS = {
    "segment_length": 50,
    "ensemble_size": 3,
    "preference_selection": "disagreement",
}


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def default_example_episodes(config: TrainConfig) -> int:
    """DEFAULT_EXAMPLE_EPISODES for a program scoring a learned reward on the robots and task
    the scripts drive, when they take at most EXAMPLES_MAX_SHARE of --max-feedback; else 0."""
    fits = (
        DEFAULT_EXAMPLE_EPISODES * len(REFERENCE_GROUPS) <= EXAMPLES_MAX_SHARE * config.max_feedback
    )
    scripted = config.robot in REFERENCE_ROBOTS and config.task == REFERENCE_TASK
    taught = config.feedback == "scores" and config.reward == "learned"
    by_program = config.teacher not in PERSON_TEACHERS
    return DEFAULT_EXAMPLE_EPISODES if fits and scripted and taught and by_program else 0


def check_feedback_settings(config: TrainConfig) -> None:
    """Refuse settings of the other feedback kind; resolve `example_episodes`, `pretrain_steps`,
    `stage1_max_scores` and `exploration_bonus` (-1: the kind's default). Raises UserError
    naming the flag and its value."""
    preferences = config.feedback == "preferences"
    if config.example_episodes < -1:
        raise UserError(
            f"--example-episodes {config.example_episodes}: expected 0 or more "
            f"(-1: {DEFAULT_EXAMPLE_EPISODES} with scores where it fits, else 0)"
        )
    if config.example_episodes == -1:
        config.example_episodes = default_example_episodes(config)
    if config.stage1_max_scores < -1:
        raise UserError(
            f"--stage1-max-scores {config.stage1_max_scores}: expected 0 or more "
            f"(-1: {SCORES_STAGE1_MAX} with --feedback scores, 0 with preferences)"
        )
    if config.stage1_max_scores == -1:
        config.stage1_max_scores = 0 if preferences else SCORES_STAGE1_MAX
    if config.exploration_bonus == -1:
        # A reward that is not learned has no ensemble to disagree.
        learned_scores = not preferences and config.reward == "learned"
        config.exploration_bonus = SCORES_EXPLORATION_BONUS if learned_scores else 0.0
    if config.exploration_bonus < 0 or not 0.0 <= config.exploration_decay < 1.0:
        raise UserError(
            f"--exploration-bonus {config.exploration_bonus} --exploration-decay "
            f"{config.exploration_decay}: expected a bonus of 0 or more (-1: "
            f"{SCORES_EXPLORATION_BONUS} with scores, 0 with preferences) and a decay in [0, 1)"
        )
    _resolve_recheck(config)
    if config.pretrain_steps < -1:
        raise UserError(
            f"--pretrain-steps {config.pretrain_steps}: expected 0 or more "
            f"(-1: {PEBBLE_PRETRAIN_STEPS} with --feedback preferences, 0 with scores)"
        )
    if config.pretrain_steps == -1:
        config.pretrain_steps = PEBBLE_PRETRAIN_STEPS if preferences else 0
    other, theirs = (
        (SCORE_SETTINGS, "scores") if preferences else (PREFERENCE_SETTINGS, "preferences")
    )
    for name, default in other.items():
        if name == "ensemble_size" and config.exploration_bonus > 0:
            continue  # the exploration bonus needs an ensemble of scores too
        if getattr(config, name) != default:
            also = " (or of scores with --exploration-bonus)" if name == "ensemble_size" else ""
            raise UserError(
                f"{_flag(name)} {getattr(config, name)!r} is a setting of --feedback {theirs}"
                f"{also}; this run's feedback is {config.feedback}"
            )
    if not preferences and config.pretrain_steps > 0:
        raise UserError(
            f"--pretrain-steps {config.pretrain_steps}: unsupervised pre-training is PEBBLE's, "
            "a setting of --feedback preferences"
        )
    refused = PREFERENCE_ONLY_IMPERFECTIONS if not preferences else SCORE_ONLY_IMPERFECTIONS
    for step in parse_imperfections(config.teacher_noise):
        if step.kind in refused:
            answer = "a score" if preferences else "a preference"
            raise UserError(
                f"--teacher-noise {config.teacher_noise!r}: {step.kind} changes {answer}, and "
                f"this run's feedback is {config.feedback} (preferences take mistake, skip, "
                "equal and myopic; scores take gauss, integer, mistake, skip and myopic)"
            )
    if config.example_episodes and config.reward != "learned":
        raise UserError(
            f"--example-episodes {config.example_episodes}: examples are scored to teach a "
            f"learned reward; --reward {config.reward} takes no feedback"
        )
    if preferences and config.reward != "learned":
        raise UserError(
            f"--feedback preferences teaches a learned reward; --reward {config.reward} takes no "
            "feedback: drop --feedback"
        )
    if preferences and config.segment_length > EPISODE_LENGTH:
        raise UserError(
            f"--segment-length {config.segment_length}: longer than an episode "
            f"({EPISODE_LENGTH} steps); expected 1-{EPISODE_LENGTH}"
        )


def _resolve_recheck(config: TrainConfig) -> None:
    """`recheck_scores` auto: on where asking again undoes an imperfection (a program's scores
    through mistakes); "on" where nothing can be asked again is refused."""
    taught_by_scores = config.feedback == "scores" and config.reward == "learned"
    if config.recheck_scores == "auto":
        redrawn = any(
            step.kind in REDRAWN_IMPERFECTIONS for step in parse_imperfections(config.teacher_noise)
        )
        by_program = config.teacher not in PERSON_TEACHERS
        config.recheck_scores = "on" if taught_by_scores and redrawn and by_program else "off"
    elif config.recheck_scores == "on" and not taught_by_scores:
        raise UserError(
            f"--recheck-scores on asks again about scores; this run's feedback is "
            f"{config.feedback} with --reward {config.reward}: leave it at auto or off"
        )
