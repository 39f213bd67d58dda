"""The training run's settings: one dataclass, each field's help is its `--help` line."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

from custom_behaviors.errors import UserError
from custom_behaviors.precision import PRECISIONS, native_bf16
from custom_behaviors.reward_learning.labels import LABEL_MODES
from custom_behaviors.reward_learning.pair_sampling import PAIR_SAMPLINGS
from custom_behaviors.reward_learning.query_selection import QUERY_SELECTIONS
from custom_behaviors.teacher_models import parse_imperfections
from custom_behaviors.training.feedback_settings import (
    DEFAULT_EXAMPLE_EPISODES,
    FEEDBACKS,
    PEBBLE_PRETRAIN_STEPS,
    PREFERENCE_SELECTIONS,
    RECHECKS,
    SCORES_EXPLORATION_BONUS,
    SCORES_STAGE1_MAX,
    SCORES_STAGE2_SWITCH,
    check_feedback_settings,
)
from custom_behaviors.training.rewards import REWARD_SCALINGS
from custom_behaviors.training.schedule import STAGE2_PACINGS

ALGORITHMS = ("sac", "td3", "tqc", "crossq")
REWARDS = ("learned", "true", "sparse")
# Settings renamed since runs were first written: old name -> new name (config.json, sweep specs).
RENAMED = {"max_scores": "max_feedback"}


def renamed(settings: dict[str, Any]) -> dict[str, Any]:
    """`settings` with old setting names replaced by their new ones; both given is refused."""
    out = dict(settings)
    for old, new in RENAMED.items():
        if old in out:
            if new in out:
                raise UserError(f"{old} and {new} are one setting; give only {new}")
            out[new] = out.pop(old)
    return out


def _setting(default: Any, help: str, choices: tuple[str, ...] | None = None) -> Any:
    return field(default=default, metadata={"help": help, "choices": choices})


@dataclass
class TrainConfig:
    """Everything a run depends on; written resolved to RUN/config.json."""

    teacher: str = _setting(
        "side_press", "teacher: a registered name, package.module:Class or path/file.py:Class"
    )
    task: str = _setting(
        "push_button", "task: a registered name, package.module:Class or path/file.py:Class"
    )
    robot: str = _setting(
        "panda", "robot: a registered name, package.module:Class or path/file.py:Class"
    )
    seed: int = _setting(0, "seed for the agent, the env, the reward model and query choice")
    total_steps: int = _setting(100_000, "env steps to train for at most")
    stop_style_success: float = _setting(
        0.9,
        "stop once style success (the teacher's `satisfied`; task success for a teacher "
        "without one) reaches this at --stop-evaluations evaluations in a row "
        "(0: train all --total-steps)",
    )
    stop_evaluations: int = _setting(2, "evaluations in a row that must reach --stop-style-success")
    confirm_after: int = _setting(
        1_000,
        "env steps from an evaluation that meets --stop-style-success to the one that confirms "
        "it (0: the next regular evaluation, --eval-every later)",
    )
    feedback: str = _setting(
        "scores",
        "what the teacher gives: 0-10 scores of whole episodes (the paper's method) or pairwise "
        "preferences of segments (the PEBBLE baseline)",
        FEEDBACKS,
    )
    max_feedback: int = _setting(
        300,
        "budget of feedback items (scores, or answered preference queries): feedback stops once "
        "this many were given (--max-scores is the old name)",
    )
    # PEBBLE (Lee et al., 2021) with BPref's scripted teacher; used with --feedback preferences.
    segment_length: int = _setting(50, "preferences: env steps per segment of a query")
    pretrain_steps: int = _setting(
        -1,
        "preferences: env steps of unsupervised pre-training on a k-NN state-entropy reward after "
        f"the warm-up (-1: PEBBLE's {PEBBLE_PRETRAIN_STEPS} with preferences, 0 with scores)",
    )
    ensemble_size: int = _setting(
        3,
        "reward networks in the ensemble (PEBBLE: 3): preferences, or scores with "
        "--exploration-bonus",
    )
    preference_selection: str = _setting(
        "disagreement",
        "preferences: which segment pairs to ask about: largest disagreement of the ensemble "
        "(PEBBLE) or uniform (ablation)",
        PREFERENCE_SELECTIONS,
    )
    # RUNE (Liang et al., 2022): not in the paper (benchmarks/README.md, "Exploration bonus").
    exploration_bonus: float = _setting(
        -1.0,
        "add beta_t times the reward ensemble's disagreement to the agent's reward, beta_0 this "
        f"(0: off; -1: {SCORES_EXPLORATION_BONUS} with scores, 0 with preferences, as PEBBLE). "
        "With scores, r_theta becomes an ensemble of --ensemble-size",
    )
    exploration_decay: float = _setting(
        1e-5, "the exploration bonus's decay per env step: beta_t = beta_0 (1 - this)^t"
    )
    reward: str = _setting(
        "learned",
        "reward the agent learns on: learned from scores, the teacher's true per-step intent, "
        "or the env's sparse success",
        REWARDS,
    )
    algorithm: str = _setting(
        "sac", "off-policy algorithm (tqc and crossq need sb3-contrib)", ALGORITHMS
    )
    warmup_steps: int = _setting(1_000, "random-action env steps before the agent learns")
    # Two-stage scoring schedule (paper, section 4.3): frequent small rounds while the agent is
    # poor, sparse larger rounds once a round's mean score reaches the switch.
    stage1_scores: int = _setting(
        5, "stage 1: trajectories scored (preferences: queries asked) per round"
    )
    stage1_every: int = _setting(10, "stage 1: episodes between scoring rounds")
    stage2_scores: int = _setting(
        10, "stage 2: trajectories scored (preferences: queries asked) per round"
    )
    stage2_every: int = _setting(100, "stage 2: episodes between scoring rounds")
    # Not the paper's 2.5 (a quarter): a round of reach-only episodes averages 2.5-3.5 under
    # both built-in teachers, and switching on it left runs learning the style from 10 scores
    # per 100 episodes (benchmarks/README.md, "The stage switch").
    stage2_switch: float = _setting(
        SCORES_STAGE2_SWITCH,
        "switch to stage 2 once a round's mean teacher score reaches this (0-10; the paper: 2.5)",
    )
    # Not in the paper: a noisy teacher of a poor policy may never give a round that averages
    # the switch, and stage 1 would spend the whole budget (benchmarks/README.md).
    stage1_max_scores: int = _setting(
        -1,
        "end stage 1 after this many feedback items, whatever they were (0: only the switch "
        f"ends it; -1: {SCORES_STAGE1_MAX} with scores, 0 with preferences)",
    )
    stage2_pacing: str = _setting(
        "paper",
        "stage 2: a round every --stage2-every episodes (the paper's), or as often as spends "
        "the scores left by the last of --total-steps (budget; never more often than stage 1)",
        STAGE2_PACINGS,
    )
    query_pool: int = _setting(
        0,
        "choose each round's episodes from at least the last N unanswered ones "
        "(0: only those since the last round, the paper's)",
    )
    # Not in the paper: benchmarks/README.md, "Scored examples".
    example_episodes: int = _setting(
        -1,
        "scores: before training, the teacher scores this many scripted example episodes of "
        "each of check-teacher's reference groups (presses of every kind, a hover, random "
        "actions), from the --max-feedback budget (0: none, the paper's; -1: "
        f"{DEFAULT_EXAMPLE_EPISODES} where a program scores, the scripts drive the robot and "
        "they take at most half the budget, else 0)",
    )
    reward_updates: int = _setting(
        100,
        "reward-model gradient steps after each scoring round (preferences: at most this many "
        "epochs over the answered queries, until a training accuracy of 0.97, as B-Pref)",
    )
    # Not in the paper: measured in benchmarks/README.md ("A round's reward updates, stopped
    # once they fit").
    reward_fit_accuracy: float = _setting(
        0.0,
        "scores: stop a round's reward updates once r_theta orders this share of the decided "
        "pairs of the last 10 steps' batches and their loss has stopped falling (0: all "
        "--reward-updates steps)",
    )
    reward_input: str = _setting(
        "state", "reward net input: state or state_action", ("state", "state_action")
    )
    # Not in the paper: measured in benchmarks/README.md ("Reward scaling"); "none" is the paper's.
    reward_scaling: str = _setting(
        "standardize",
        "what the agent gets: r_theta standardized by its mean and std over the scored steps "
        "at each reward update, or r_theta as it is (the paper's)",
        REWARD_SCALINGS,
    )
    # Not in the paper: measured in benchmarks/README.md ("Reward precision").
    reward_precision: str = _setting(
        "fp32",
        "arithmetic of r_theta's training steps: fp32 (the paper's), bf16 autocast (weights, "
        "optimiser and predictions stay fp32), or auto: bf16 where the CPU multiplies it "
        "natively (AMX, avx512_bf16), else fp32",
        ("auto", *PRECISIONS),
    )
    label_mode: str = _setting("adaptive", "labels from score pairs", LABEL_MODES)
    pair_sampling: str = _setting(
        "priority", "how pairs are drawn from scored trajectories", PAIR_SAMPLINGS
    )
    query_selection: str = _setting(
        "kmeans", "how trajectories to score are chosen", QUERY_SELECTIONS
    )
    teacher_noise: str = _setting(
        "",
        "imperfections of the teacher's scores, left to right: gauss:S2 (noise of variance "
        "S2; a bare 0.8 means gauss:0.8), integer, mistake:E, myopic:G, skip:P; "
        "e.g. gauss:0.4,integer ('': none)",
    )
    # Not in the paper: benchmarks/README.md, "Asking again about surprising scores".
    recheck_scores: str = _setting(
        "auto",
        "scores: ask the teacher again about a score far from what the other scores expect "
        "of the episode, and a third time if the answers disagree; the last answer counts "
        "(auto: on for a program whose --teacher-noise makes mistakes, mistake:E; off for a "
        "person, whom on asks again on the scoring page)",
        RECHECKS,
    )
    gamma: float = _setting(0.99, "discount")
    tau: float = _setting(0.005, "target network soft update rate")
    learning_rate: float = _setting(3e-4, "agent learning rate")
    batch_size: int = _setting(256, "agent batch size")
    net_width: int = _setting(256, "agent hidden layer width (two layers)")
    buffer_size: int = _setting(1_000_000, "replay buffer capacity, transitions")
    # Not in the paper: measured in benchmarks/README.md ("SAC precision").
    sac_precision: str = _setting(
        "fp32",
        "arithmetic of SAC's gradient steps (--algorithm sac): fp32 (the paper's), bf16 "
        "autocast (weights, Adam and acting stay fp32), or auto: bf16 where the CPU "
        "multiplies it natively (AMX, avx512_bf16), else fp32",
        ("auto", *PRECISIONS),
    )
    # 2.5k, not 5k: the stop comes at the first evaluation of a policy that has the style, so
    # looking twice as often stopped side_press 2.5k env steps sooner on 4 of 5 seeds, for one
    # more ~3 s evaluation per 5k (benchmarks/README.md, "How often to look").
    eval_every: int = _setting(2_500, "env steps between evaluations")
    eval_episodes: int = _setting(20, "episodes per evaluation")
    record_every: int = _setting(1, "record every Nth evaluation to rerun (0: never)")
    record_episodes: int = _setting(2, "evaluation episodes recorded each time")
    reference_episodes: int = _setting(
        1,
        "episodes per check-teacher reference group that the learned reward ranks at each "
        "evaluation (scripted teachers; 0: none)",
    )
    checkpoint_every: int = _setting(5_000, "env steps between checkpoints (resume points)")
    threads: int = _setting(
        2, "torch threads: 2 is ~1.2x faster for one run here; give 1 to runs side by side"
    )

    def __post_init__(self) -> None:
        for entry in fields(self):
            choices = entry.metadata.get("choices")
            value = getattr(self, entry.name)
            if choices and value not in choices:
                raise UserError(
                    f"--{entry.name.replace('_', '-')} {value!r}: "
                    f"expected one of {', '.join(choices)}"
                )
        positive = (
            "total_steps",
            "stop_evaluations",
            "stage1_scores",
            "stage1_every",
            "stage2_scores",
            "stage2_every",
            "eval_every",
            "eval_episodes",
            "checkpoint_every",
            "batch_size",
            "net_width",
            "buffer_size",
            "threads",
            "segment_length",
            "ensemble_size",
        )
        for name in positive:
            if getattr(self, name) <= 0:
                raise UserError(
                    f"--{name.replace('_', '-')} {getattr(self, name)}: expected a positive number"
                )
        for name in (
            "query_pool",
            "max_feedback",
            "warmup_steps",
            "reward_updates",
            "confirm_after",
            "record_every",
            "record_episodes",
            "reference_episodes",
        ):
            if getattr(self, name) < 0:
                raise UserError(
                    f"--{name.replace('_', '-')} {getattr(self, name)}: expected 0 or more"
                )
        if not 0.0 <= self.stop_style_success <= 1.0:
            raise UserError(
                f"--stop-style-success {self.stop_style_success}: "
                f"expected a fraction in 0-1 (0: never stop early)"
            )
        if not 0.0 <= self.reward_fit_accuracy <= 1.0:
            raise UserError(
                f"--reward-fit-accuracy {self.reward_fit_accuracy}: "
                "expected a fraction in 0-1 (0: every --reward-updates step)"
            )
        if not 0.0 <= self.stage2_switch <= 10.0:
            raise UserError(f"--stage2-switch {self.stage2_switch}: expected a score in 0-10")
        # One spelling for one chain ("0.8" and 0.8 are "gauss:0.8"), refused here if malformed.
        self.teacher_noise = ",".join(str(step) for step in parse_imperfections(self.teacher_noise))
        if not 0.0 < self.gamma <= 1.0 or not 0.0 < self.tau <= 1.0 or self.learning_rate <= 0:
            raise UserError("--gamma and --tau must be in (0, 1], --learning-rate > 0")
        check_feedback_settings(self)
        if self.reward_precision == "auto":  # config.json records what ran
            self.reward_precision = "bf16" if native_bf16() else "fp32"
        if self.sac_precision == "auto":  # only LeanSAC has the bf16 update
            self.sac_precision = "bf16" if native_bf16() and self.algorithm == "sac" else "fp32"
        if self.sac_precision != "fp32" and self.algorithm != "sac":
            raise UserError(
                f"--sac-precision {self.sac_precision} is for --algorithm sac "
                f"(got --algorithm {self.algorithm}); leave it at fp32"
            )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainConfig:
        values = renamed(values)  # a config.json written before a setting was renamed
        known = {entry.name for entry in fields(cls)}
        unknown = set(values) - known
        if unknown:
            raise UserError(f"unknown settings {sorted(unknown)} in the run's config")
        # Settings that came later, as the runs written before them behaved: r_theta as it is,
        # the whole step budget, no exploration bonus, fp32 reward and SAC updates,
        # confirmations at the next regular evaluation, no scored examples, every reward step.
        old = {
            "reward_scaling": "none",
            "stop_style_success": 0.0,
            "confirm_after": 0,
            "exploration_bonus": 0.0,
            "reward_precision": "fp32",
            "sac_precision": "fp32",
            "example_episodes": 0,
            "reward_fit_accuracy": 0.0,
            "recheck_scores": "off",
        }
        return cls(**{**old, **values})

    @classmethod
    def from_settings(cls, settings: dict[str, Any]) -> TrainConfig:
        """A new run's config from settings that may use old names (a sweep spec, a trial)."""
        return cls(**renamed(settings))
