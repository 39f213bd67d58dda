"""The SB3 callback that drives one run: scoring, relabelling, evaluations, checkpoints."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from stable_baselines3.common.callbacks import BaseCallback

from custom_behaviors.teacher import TeacherFailed
from custom_behaviors.training.agents import relabel_replay_buffer

if TYPE_CHECKING:  # the trainer builds the callback; only its type is needed here
    from custom_behaviors.training.trainer import Trainer


class TrainingCallback(BaseCallback):
    """Feeds finished episodes to the feedback loop; relabels, evaluates and checkpoints."""

    def __init__(self, trainer: Trainer) -> None:
        super().__init__()
        self.trainer = trainer
        self._scoring: dict | None = None
        self._checkpoint_due: int | None = None  # env steps of a checkpoint not yet written

    def _on_step(self) -> bool:
        """Returns False to end training: SB3's way for a callback to stop `learn`."""
        trainer = self.trainer
        steps = self.num_timesteps
        trainer.learned.env_steps = steps  # the exploration bonus decays with them
        trainer.pretraining_step(steps)
        for record in trainer.wrapper.pop_finished():
            try:
                episode, scoring = trainer.loop.on_episode(record)
            except TeacherFailed:
                # Every score given so far is in SQLite; keep the agent's steps too, so that
                # `--resume` with the teacher fixed loses nothing.
                trainer.checkpoint(steps)
                raise
            trainer.run.log("episode", env_steps=steps, **episode)
            if scoring is not None:
                self._scoring = {"env_steps": steps, **scoring}
        if trainer.evaluation_due(steps):
            trainer.evaluate(steps)
        if steps % trainer.config.checkpoint_every == 0:
            self._checkpoint_due = steps
        trainer.progress_update(steps)
        return not trainer.satisfied

    def _on_rollout_start(self) -> None:
        # The checkpoint of the last step, written here rather than in `_on_step`: by now SB3
        # has stored the step's transition, relabelled (`_on_rollout_end`) and made the step's
        # gradient updates, so a run resumed from it picks up at exactly the next env step.
        if self._checkpoint_due is not None:
            self.trainer.checkpoint(self._checkpoint_due)
            self._checkpoint_due = None

    def _on_rollout_end(self) -> None:
        # SB3 stores a step's transition after `_on_step`: relabel here, once it is in the buffer
        # and before the next gradient step, so no transition keeps a reward from the old model.
        self.flush_scoring()

    def flush_scoring(self) -> None:
        """Relabel and log a scoring round.

        Also called after `learn` stops (there is no rollout end then).
        """
        if self._scoring is None:
            return
        trainer = self.trainer
        started = time.perf_counter()
        relabelled = (
            relabel_replay_buffer(self.model.replay_buffer, trainer.learned)
            if trainer.learned.trained
            else 0
        )
        relabel_seconds = round(time.perf_counter() - started, 3)
        trainer.run.log(
            "scoring", relabelled=relabelled, relabel_seconds=relabel_seconds, **self._scoring
        )
        self._scoring = None
