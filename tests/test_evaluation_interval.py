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
