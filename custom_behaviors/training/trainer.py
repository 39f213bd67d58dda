"""`custom-behaviors train`: the agent, the feedback loop, evaluations, checkpoints.

All of a run goes into one run folder.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable
from dataclasses import asdict
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import DummyVecEnv
from tqdm import tqdm

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reward_learning.reward_ensemble import load_reward_model
from custom_behaviors.teacher import Teacher, load_teacher
from custom_behaviors.teacher_models import ImperfectTeacher, make_imperfect, without_noise
from custom_behaviors.training import exact_resume
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.agents import load_agent, make_agent, relabel_replay_buffer
from custom_behaviors.training.best_model import BestModel
from custom_behaviors.training.callback import TrainingCallback
from custom_behaviors.training.checkpoint import (
    AGENT_FILE,
    PICKLED_REPLAY_BUFFER_FILE,
    REPLAY_BUFFER_FILE,
    REWARD_MODEL_FILE,
    STATE_FILE,
    CheckpointState,
    read_state,
)
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.evaluation import TeacherMetrics, judge, run_policy
from custom_behaviors.training.example_episodes import example_episodes
from custom_behaviors.training.feedback_env import FeedbackEnv
from custom_behaviors.training.feedback_setup import make_feedback
from custom_behaviors.training.reference_ranking import ReferenceRanking, make_reference_ranking
from custom_behaviors.training.replay_checkpoint import load_replay_buffer, save_replay_buffer
from custom_behaviors.training.rewards import (
    SparseReward,
    StepReward,
    TrueReward,
    intent_source,
)
from custom_behaviors.training.run_directory import RunDirectory
from custom_behaviors.training.run_lock import RunLock
from custom_behaviors.training.state_entropy import reset_critic


def make_teacher(config: TrainConfig) -> Teacher:
    return make_imperfect(load_teacher(config.teacher), config.teacher_noise, seed=config.seed)


class Trainer:
    """Everything one run holds. `Trainer(config, run).train()`; `Trainer.resume(run).train()`."""

    def __init__(self, config: TrainConfig, run: RunDirectory, show_progress: bool = True) -> None:
        torch.set_num_threads(config.threads)
        self.config, self.run = config, run
        self.lock = RunLock.acquire(run.path)  # a second process on this run is refused here
        self.teacher = make_teacher(config)
        # Evaluation judges by the teacher without noise: its figures are facts about the policy,
        # and it must not draw from the noise generator that the training scores come from.
        self.judge_teacher = without_noise(self.teacher)
        self.env = RobotTaskEnv(robot=config.robot, task=config.task)
        self.eval_env = RobotTaskEnv(robot=config.robot, task=config.task)
        obs_dim = self.env.observation_space.shape[0]
        act_dim = self.env.action_space.shape[0]
        self.learned, self.loop = make_feedback(
            config, self.teacher, run.scores_path, obs_dim, act_dim
        )
        self.wrapper = FeedbackEnv(self.env, self._step_reward())
        self.vec_env = DummyVecEnv([lambda: self.wrapper])
        self.agent = make_agent(config, self.vec_env)
        self.show_progress = show_progress
        self.started = time.perf_counter()
        self.elapsed_before = 0.0
        self.last_eval: dict[str, Any] = {}
        self.evaluations = 0
        self.satisfied_streak = 0  # evaluations in a row at or above config.stop_style_success
        self.confirm_at: int | None = None  # an extra evaluation's env steps: see `evaluate`
        self.best = BestModel(run)  # RUN/best/: what a resume finds there still holds
        self.bar: tqdm | None = None
        # Called with each evaluation's metrics as it is logged (a sweep reports them to Tune).
        self.evaluation_listeners: list[Callable[[dict[str, Any]], None]] = []

    @property
    def buffer(self) -> Any:
        """Where the run's feedback is kept: the loop's scoring or preference buffer."""
        return self.loop.buffer

    def _step_reward(self) -> StepReward:
        if self.config.reward == "learned":
            return self.learned
        if self.config.reward == "true":
            return TrueReward(self.teacher)
        return SparseReward()

    # Resume

    @classmethod
    def resume(cls, run: RunDirectory, show_progress: bool = True) -> Trainer:
        config = run.config()
        trainer = cls(config, run, show_progress)
        checkpoint = run.latest_checkpoint()
        if checkpoint is None:
            # Killed before the first checkpoint: start the agent over, keep every score.
            trainer.loop.episode_index = trainer.loop.next_unused_episode(0)
            feedback_since = True
        else:
            feedback_since = trainer._restore(checkpoint)
        trainer.learned.env_steps = trainer.agent.num_timesteps
        # Feedback given after the checkpoint counts too. Without any, r_theta is the
        # checkpoint's as it stands: another update would make the run differ from the unbroken.
        if feedback_since and trainer.loop.update_reward_model():
            relabel_replay_buffer(trainer.agent.replay_buffer, trainer.learned)
        return trainer

    def _restore(self, checkpoint: Path) -> bool:
        """Load the checkpoint; returns whether feedback came after it (or may have: an older
        checkpoint does not say)."""
        state = read_state(checkpoint)
        self.agent = load_agent(self.config, checkpoint / AGENT_FILE, self.vec_env)
        if (checkpoint / REPLAY_BUFFER_FILE).exists():
            load_replay_buffer(self.agent, checkpoint / REPLAY_BUFFER_FILE)
        else:  # a run checkpointed before the compact format
            self.agent.load_replay_buffer(checkpoint / PICKLED_REPLAY_BUFFER_FILE)
        self.learned.model = load_reward_model(checkpoint / REWARD_MODEL_FILE)
        self.learned.load_state_dict(state.reward)
        self.loop.load_state_dict(state.loop)
        self.loop.episode_index = self.loop.next_unused_episode(self.loop.episode_index)
        if (
            isinstance(self.teacher, ImperfectTeacher) and state.teacher is not None
        ):  # older ones lack it
            self.teacher.load_state_dict(state.teacher)
        self.elapsed_before = state.wall_seconds
        self.evaluations = state.evaluations
        self.satisfied_streak = state.satisfied_streak
        self.confirm_at = state.confirm_at
        resume_state = exact_resume.load(checkpoint / exact_resume.RESUME_STATE_FILE)
        if resume_state is None:  # an older checkpoint: it resumes as before, not exactly
            return True
        exact_resume.restore(
            resume_state, self.wrapper, self.vec_env, self.agent.action_space, self.loop
        )
        return exact_resume.feedback_since(resume_state, self.loop)

    def checkpoint(self, steps: int) -> None:
        folder = self.run.new_checkpoint_folder()
        try:
            self.agent.save(folder / AGENT_FILE)
            save_replay_buffer(self.agent.replay_buffer, folder / REPLAY_BUFFER_FILE)
            self.learned.model.save(folder / REWARD_MODEL_FILE)
            resume_state = exact_resume.capture(self.wrapper, self.agent.action_space, self.loop)
            exact_resume.save(folder / exact_resume.RESUME_STATE_FILE, resume_state)
            layout.write_json(folder / STATE_FILE, self.checkpoint_state(steps).to_json())
        except OSError:
            # A full disk: give back what the half-written folder took; the last one stays whole.
            shutil.rmtree(folder, ignore_errors=True)
            raise
        self.run.commit_checkpoint(folder)

    def checkpoint_state(self, steps: int) -> CheckpointState:
        return CheckpointState(
            env_steps=steps,
            wall_seconds=self.wall_seconds,
            evaluations=self.evaluations,
            satisfied_streak=self.satisfied_streak,
            confirm_at=self.confirm_at,
            loop=self.loop.state_dict(),
            reward=self.learned.state_dict(),
            teacher=self.teacher.state_dict()
            if isinstance(self.teacher, ImperfectTeacher)
            else None,
        )

    def pretraining_step(self, steps: int) -> None:
        """PEBBLE's unsupervised phase, called at every env step: SAC samples the k-NN
        state-entropy reward until warm-up plus pre-training steps are done; then the critic is
        reset and the loop asks its first round (`state_entropy`)."""
        if not self.loop.pretraining:
            return
        if steps >= self.config.warmup_steps + self.config.pretrain_steps:
            self.loop.end_pretraining()
            reset_critic(self.agent)
            self.run.log("pretrained", env_steps=steps)
        self.agent.replay_buffer.intrinsic = self.loop.pretraining

    # Evaluation

    @property
    def wall_seconds(self) -> float:
        return self.elapsed_before + time.perf_counter() - self.started

    def policy(self, observation: np.ndarray) -> np.ndarray:
        return self.agent.predict(observation, deterministic=True)[0]

    def evaluate(self, steps: int) -> TeacherMetrics:
        started = time.perf_counter()
        episodes = run_policy(self.eval_env, self.policy, self.config.eval_episodes)
        metrics = judge(episodes, self.judge_teacher)
        self.last_eval = {
            "env_steps": steps,
            "scores_used": self.loop.scores_used,
            "feedback_used": self.loop.feedback_used,
            "feedback_kind": self.loop.feedback_kind,
            "wall_seconds": round(self.wall_seconds, 1),
            **asdict(metrics),
            **self.reference_metrics(),
        }
        # What the evaluation itself took (its episodes, their judging, the reference ranking):
        # the price of evaluating more often (benchmarks/eval_interval.py).
        self.last_eval["eval_seconds"] = round(time.perf_counter() - started, 2)
        self.run.log("eval", **self.last_eval)
        self.best.offer(self.last_eval, self.agent, self.learned.model)
        met = (
            self.config.stop_style_success > 0
            and metrics.style_success >= self.config.stop_style_success
        )
        self.satisfied_streak = self.satisfied_streak + 1 if met else 0
        # A met threshold is confirmed --confirm-after steps on, not a whole --eval-every: the
        # user waits less for a run that is done, and the policy still trains in between, so
        # the confirmation is of a policy that keeps the style, not of the same one twice.
        confirming = 0 < self.satisfied_streak < self.config.stop_evaluations
        self.confirm_at = (
            steps + self.config.confirm_after if confirming and self.config.confirm_after else None
        )
        for listener in self.evaluation_listeners:
            listener(self.last_eval)
        if self.config.record_every and self.evaluations % self.config.record_every == 0:
            self.record(steps, episodes[: self.config.record_episodes])
        self.evaluations += 1
        return metrics

    @cached_property
    def reference_ranking(self) -> ReferenceRanking | None:
        """Built at first use, the first evaluation with a trained r_theta: its reference
        episodes take a few seconds to run."""
        return make_reference_ranking(self.config, intent_source(self.judge_teacher))

    def reference_metrics(self) -> dict[str, Any]:
        """How r_theta ranks the reference episodes (reference_ranking.py), once trained."""
        if not self.learned.trained or self.reference_ranking is None:
            return {}
        return self.reference_ranking(self.learned.model)

    def record(self, steps: int, episodes: list[EpisodeRecord]) -> None:
        # A noisy teacher's intent is its wrapped teacher's; a person has none, and the
        # recording then shows the learned reward and the arm alone.
        shown = intent_source(self.teacher) or self.teacher
        from custom_behaviors.recording import record_episodes, traces_for_episodes  # loads rerun

        model = self.learned.model  # raw r_theta, not the agent's standardized reward
        traces = traces_for_episodes(
            episodes,
            shown,
            lambda episode: model.predict_rewards(episode.observations, episode.actions),
            label_prefix=f"eval {steps} steps",
        )
        record_episodes(
            self.run.recordings / f"eval_{steps:09d}.rrd",
            traces,
            self.env.robot.urdf_path(),
            self.env.robot.joint_names,
            task_shapes=self.env.task.scene_shapes(),
        )

    def evaluation_due(self, steps: int) -> bool:
        return steps % self.config.eval_every == 0 or steps == self.confirm_at

    @property
    def satisfied(self) -> bool:
        """The teacher is satisfied.

        Style success met the threshold at enough evaluations in a row.
        """
        return (
            self.config.stop_style_success > 0
            and self.satisfied_streak >= self.config.stop_evaluations
        )

    # Progress

    def progress_update(self, steps: int) -> None:
        if self.bar is None:
            return
        self.bar.n = steps
        if steps % 100 == 0:
            postfix = {
                "episodes": self.loop.episode_index,
                "feedback": f"{self.loop.feedback_used} {self.loop.feedback_kind}",
            }
            if self.loop.pretraining:
                postfix["phase"] = "pre-training"  # PEBBLE's: no feedback asked yet
            if self.last_eval:
                postfix["style"] = f"{self.last_eval['style_success']:.0%}"
                postfix["score"] = f"{self.last_eval['teacher_score']:.1f}"
            self.bar.set_postfix(postfix, refresh=False)
            self.bar.refresh()

    # The run

    def train(self) -> dict[str, Any]:
        remaining = self.config.total_steps - self.agent.num_timesteps
        if self.show_progress:
            self.bar = tqdm(
                total=self.config.total_steps,
                initial=self.agent.num_timesteps,
                unit="step",
                desc=f"train {self.config.teacher}",
                dynamic_ncols=True,
            )
        try:
            if self.agent.num_timesteps == 0 and self.config.example_episodes:
                self.score_examples()
            if remaining > 0 and not self.satisfied:
                callback = TrainingCallback(self)
                self.agent.learn(
                    total_timesteps=remaining,
                    callback=callback,
                    reset_num_timesteps=self.agent.num_timesteps == 0,
                )
                callback.flush_scoring()
            steps = self.agent.num_timesteps
            if not self.last_eval or self.last_eval["env_steps"] != steps:
                self.evaluate(steps)
            self.checkpoint(steps)
            self.agent.save(self.run.path / layout.FINAL_MODEL)
            self.learned.model.save(self.run.path / layout.FINAL_REWARD_MODEL)
            # Read before close(), which closes the scoring buffer.
            rechecks = self.loop.recheck_summary() if self.config.recheck_scores == "on" else {}
        finally:
            if self.bar is not None:
                self.bar.close()
            self.close()
        summary = {
            **self.last_eval,
            "teacher": self.teacher.name,
            "reward": self.config.reward,
            "feedback_kind": self.loop.feedback_kind,
            "stopped": "satisfied" if self.satisfied else "step budget",
            **self.best.summary(),
            **rechecks,
        }
        self.run.log("summary", **summary)
        return summary

    def score_examples(self) -> None:
        """The teacher scores the scripted examples before the first env step
        (`--example-episodes`); on a resume, only those it had not answered."""
        examples = example_episodes(self.config.robot, self.config.example_episodes)
        if self.bar is not None:
            self.bar.write(f"scoring {len(examples)} scripted example episodes before training")
        metrics = self.loop.score_examples(examples)
        if metrics:
            self.run.log("examples", env_steps=0, **metrics)

    def close(self) -> None:
        self.loop.close()
        self.env.close()
        self.eval_env.close()
        self.lock.release()
