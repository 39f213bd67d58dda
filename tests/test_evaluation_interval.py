"""Evaluations watch training and leave it as it was.

`--eval-every` only decides when a run looks (and so when it may stop): the same seed trains
the same policy however often it is evaluated. benchmarks/eval_interval.py rests on this: it
replays other evaluation schedules from one run evaluated often.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.trainer import Trainer
from tests.test_training import tiny_config


def train_policy(path: Path, eval_every: int) -> tuple[torch.Tensor, list[dict]]:
    # Everything an evaluation may run: recordings, the reference ranking, RUN/best/.
    config = tiny_config(
        total_steps=900,
        eval_every=eval_every,
        checkpoint_every=900,
        record_every=1,
        reference_episodes=1,
        example_episodes=1,
        stop_style_success=0.0,
    )
    trainer = Trainer(config, RunDirectory.create(path, config), show_progress=False)
    try:
        trainer.train()
    finally:
        trainer.close()
    weights = torch.cat([p.detach().flatten() for p in trainer.agent.policy.parameters()])
    return weights, RunDirectory.open(path).metrics("eval")


@pytest.mark.slow
def test_evaluating_more_often_trains_the_same_policy(tmp_path: Path) -> None:
    rarely, rare_evals = train_policy(tmp_path / "rarely", eval_every=900)
    often, often_evals = train_policy(tmp_path / "often", eval_every=300)
    assert [e["env_steps"] for e in often_evals] == [300, 600, 900]
    assert torch.equal(rarely, often)
    # The evaluation both runs share judged the same policy alike.
    keys = ("style_success", "teacher_score", "success", "scores_used")
    assert {k: rare_evals[-1][k] for k in keys} == {k: often_evals[-1][k] for k in keys}
    assert all(e["eval_seconds"] > 0 for e in often_evals)


def synthetic_evaluations(style: dict[int, float]) -> dict[int, dict]:
    """Every 500 env steps to 10k; one second an evaluation, 10 ms an env step otherwise."""
    steps = range(500, 10_001, 500)
    return {
        s: {
            "style_success": style.get(s, 0.0),
            "scores_used": s // 100,
            "eval_seconds": 1.0,
            "wall_seconds": s / 100 + s // 500,
        }
        for s in steps
    }


@pytest.mark.parametrize(
    ("every", "confirm", "stopped", "evaluations"),
    [
        (5000, 1000, 6000, 2),  # 5k met, confirmed at 6k
        (2500, 1000, 3500, 2),  # 2.5k met, confirmed at 3.5k
        (1000, 1000, 5000, 5),  # 3k missed; 4k met, confirmed at 5k (a regular one too)
        (500, 500, 4000, 8),  # 2.5k met, 3k missed: the streak starts again at 3.5k
    ],
)
def test_the_replay_stops_where_the_trainer_would(
    every: int, confirm: int, stopped: int, evaluations: int
) -> None:
    from benchmarks.eval_interval import replay

    evals = synthetic_evaluations({2500: 0.95, 3000: 0.5, 3500: 0.95, 4000: 0.9, 5000: 1, 6000: 1})
    stop = replay(evals, every, confirm, threshold=0.9, in_a_row=2)
    assert stop is not None
    assert (stop.env_steps, stop.evaluations, stop.scores_used) == (
        stopped,
        evaluations,
        stopped // 100,
    )
    # Its own evaluations' seconds on the run's training time alone.
    assert stop.wall_seconds == pytest.approx(stopped / 100 + evaluations)


def test_the_replay_says_when_a_schedule_never_stops() -> None:
    from benchmarks.eval_interval import replay

    # Met at 5k alone: the confirmation 1k later misses, and nothing is met after.
    evals = synthetic_evaluations({5000: 1.0})
    assert replay(evals, 5000, 1000, threshold=0.9, in_a_row=2) is None
    assert replay(evals, 500, 500, threshold=0.9, in_a_row=1).env_steps == 5000
