"""`custom-behaviors train`: the agent, the feedback loop, evaluations, checkpoints, one run folder."""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv
from tqdm import tqdm

from custom_behaviors.env import PushButtonEnv
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.noisy_teacher import NoisyTeacher, without_noise
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import Teacher, load_teacher
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.agents import load_agent, make_agent, relabel_replay_buffer
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.evaluation import TeacherMetrics, judge, run_policy
from custom_behaviors.training.feedback_env import FeedbackEnv
from custom_behaviors.training.feedback_loop import FeedbackLoop
from custom_behaviors.training.rewards import LearnedReward, SparseReward, StepReward, TrueReward, intent_source
from custom_behaviors.training.run_directory import RunDirectory


def make_teacher(config: TrainConfig) -> Teacher:
    teacher = load_teacher(config.teacher)
    if config.teacher_noise > 0:
        teacher = NoisyTeacher(teacher, config.teacher_noise, seed=config.seed)
    return teacher


class TrainingCallback(BaseCallback):
    """Feeds finished episodes to the feedback loop; relabels, evaluates and checkpoints."""

    def __init__(self, trainer: "Trainer") -> None:
        super().__init__()
        self.trainer = trainer
        self._scoring: dict | None = None

    def _on_step(self) -> bool:
        trainer = self.trainer
        steps = self.num_timesteps
        for record in trainer.wrapper.pop_finished():
            episode, scoring = trainer.loop.on_episode(record)
            trainer.run.log("episode", env_steps=steps, **episode)
            if scoring is not None:
                self._scoring = {"env_steps": steps, **scoring}
        if steps % trainer.config.eval_every == 0:
            trainer.evaluate(steps)
        if steps % trainer.config.checkpoint_every == 0:
            trainer.checkpoint(steps)
        trainer.progress_update(steps)
        return True

    def _on_rollout_end(self) -> None:
        # SB3 stores a step's transition after `_on_step`: relabel here, once it is in the buffer
        # and before the next gradient step, so no transition keeps a reward from the old model.
        if self._scoring is None:
            return
        trainer = self.trainer
        relabelled = relabel_replay_buffer(self.model.replay_buffer, trainer.learned) if trainer.learned.trained else 0
        trainer.run.log("scoring", relabelled=relabelled, **self._scoring)
        self._scoring = None


class Trainer:
    """Everything one run holds. `Trainer(config, run).train()`; `Trainer.resume(run).train()`."""

    def __init__(self, config: TrainConfig, run: RunDirectory, show_progress: bool = True) -> None:
        torch.set_num_threads(config.threads)
        self.config, self.run = config, run
        self.teacher = make_teacher(config)
        # Evaluation judges by the teacher without noise: its figures are facts about the policy,
        # and it must not draw from the noise generator that the training scores come from.
        self.judge_teacher = without_noise(self.teacher)
        self.env = PushButtonEnv()
        self.eval_env = PushButtonEnv()
        obs_dim = self.env.observation_space.shape[0]
        act_dim = self.env.action_space.shape[0]
        self.buffer = ScoringBuffer(run.scores_path)
        self.learned = LearnedReward(RewardModel(obs_dim, act_dim, RewardModelConfig(
            input=config.reward_input, label_mode=config.label_mode,
            pair_sampling=config.pair_sampling, seed=config.seed,
        )), scaling=config.reward_scaling)
        self.wrapper = FeedbackEnv(self.env, self._step_reward())
        self.vec_env = DummyVecEnv([lambda: self.wrapper])
        self.agent = make_agent(config, self.vec_env)
        self.loop = FeedbackLoop(config, self.teacher, self.buffer, self.learned, np.random.default_rng(config.seed))
        self.show_progress = show_progress
        self.started = time.perf_counter()
        self.elapsed_before = 0.0
        self.last_eval: dict[str, Any] = {}
        self.evaluations = 0
        self.bar: tqdm | None = None
        # Called with each evaluation's metrics as it is logged (a sweep reports them to Tune).
        self.evaluation_listeners: list[Callable[[dict[str, Any]], None]] = []

    def _step_reward(self) -> StepReward:
        if self.config.reward == "learned":
            return self.learned
        if self.config.reward == "true":
            return TrueReward(self.teacher)
        return SparseReward()

    # Resume

    @classmethod
    def resume(cls, run: RunDirectory, show_progress: bool = True) -> "Trainer":
        config = run.config()
        trainer = cls(config, run, show_progress)
        checkpoint = run.latest_checkpoint()
        if checkpoint is None:
            # Killed before the first checkpoint: start the agent over, keep every score.
            trainer.loop.episode_index = trainer._next_unused_episode(0)
        else:
            trainer._restore(checkpoint)
        if trainer.loop.update_reward_model():  # scores given after the checkpoint count too
            relabel_replay_buffer(trainer.agent.replay_buffer, trainer.learned)
        return trainer

    def _restore(self, checkpoint: Path) -> None:
        state = json.loads((checkpoint / "state.json").read_text())
        self.agent = load_agent(self.config, checkpoint / "agent.zip", self.vec_env)
        self.agent.load_replay_buffer(checkpoint / "replay_buffer.pkl")
        self.learned.model = RewardModel.load(checkpoint / "reward_model.pt")
        self.learned.trained = state["reward_trained"]
        self.learned.offset, self.learned.scale = state.get("reward_offset", 0.0), state.get("reward_scale", 1.0)
        self.loop.schedule.stage = state["stage"]
        self.loop.schedule.episodes_since_round = state["episodes_since_round"]
        self.loop.episode_index = self._next_unused_episode(state["episode_index"])
        self.elapsed_before = state["wall_seconds"]
        self.evaluations = state["evaluations"]
        self.loop.rng.bit_generator.state = state["rng"]
        if isinstance(self.teacher, NoisyTeacher) and "noise_rng" in state:  # older checkpoints lack it
            self.teacher.rng_state = state["noise_rng"]

    def _next_unused_episode(self, index: int) -> int:
        # Episodes scored after the checkpoint keep their numbers: new ones start past them.
        scored = [self.buffer.trajectory(i).episode_index for i in range(1, len(self.buffer) + 1)]
        return max([index, *[(e or 0) + 1 for e in scored]])

    def checkpoint(self, steps: int) -> None:
        folder = self.run.new_checkpoint_folder()
        self.agent.save(folder / "agent.zip")
        self.agent.save_replay_buffer(folder / "replay_buffer.pkl")
        self.learned.model.save(folder / "reward_model.pt")
        layout.write_json(folder / "state.json", {
            "env_steps": steps, "episode_index": self.loop.episode_index, "stage": self.loop.schedule.stage,
            "episodes_since_round": self.loop.schedule.episodes_since_round,
            "reward_trained": self.learned.trained, "reward_offset": self.learned.offset,
            "reward_scale": self.learned.scale, "wall_seconds": self.wall_seconds,
            "evaluations": self.evaluations, "rng": self.loop.rng.bit_generator.state,
            **({"noise_rng": self.teacher.rng_state} if isinstance(self.teacher, NoisyTeacher) else {}),
        })
        self.run.commit_checkpoint(folder)

    # Evaluation

    @property
    def wall_seconds(self) -> float:
        return self.elapsed_before + time.perf_counter() - self.started

    def policy(self, observation: np.ndarray) -> np.ndarray:
        return self.agent.predict(observation, deterministic=True)[0]

    def evaluate(self, steps: int) -> TeacherMetrics:
        episodes = run_policy(self.eval_env, self.policy, self.config.eval_episodes)
        metrics = judge(episodes, self.judge_teacher)
        self.last_eval = {"env_steps": steps, "scores_used": self.loop.scores_used,
                          "wall_seconds": round(self.wall_seconds, 1), **asdict(metrics)}
        self.run.log("eval", **self.last_eval)
        for listener in self.evaluation_listeners:
            listener(self.last_eval)
        if self.config.record_every and self.evaluations % self.config.record_every == 0:
            self.record(steps, episodes[: self.config.record_episodes])
        self.evaluations += 1
        return metrics

    def record(self, steps: int, episodes: list[EpisodeRecord]) -> None:
        scripted = intent_source(self.teacher)
        if scripted is None:
            return  # a teacher with no per-step intent has nothing to set beside the learned reward
        from custom_behaviors.recording import EpisodeTrace, record_episodes

        model = self.learned.model
        traces = [
            EpisodeTrace(
                label=f"eval {steps} steps / episode {index}", teacher=scripted.name, episode=episode,
                learned_reward=model.predict_rewards(episode.observations, episode.actions if model.config.input == "state_action" else None),
                intent=scripted.intent(episode),
            )
            for index, episode in enumerate(episodes)
        ]
        self.run.recordings.mkdir(exist_ok=True)
        record_episodes(self.run.recordings / f"eval_{steps:09d}.rrd", traces,
                        self.env.robot.urdf_path(), self.env.robot.joint_names,
                        task_shapes=self.env.task.scene_shapes())

    # Progress

    def progress_update(self, steps: int) -> None:
        if self.bar is None:
            return
        self.bar.n = steps
        if steps % 100 == 0:
            postfix = {"episodes": self.loop.episode_index, "scores": self.loop.scores_used}
            if self.last_eval:
                postfix["style"] = f"{self.last_eval['style_success']:.0%}"
                postfix["score"] = f"{self.last_eval['teacher_score']:.1f}"
            self.bar.set_postfix(postfix, refresh=False)
            self.bar.refresh()

    # The run

    def train(self) -> dict[str, Any]:
        remaining = self.config.total_steps - self.agent.num_timesteps
        if self.show_progress:
            self.bar = tqdm(total=self.config.total_steps, initial=self.agent.num_timesteps,
                            unit="step", desc=f"train {self.config.teacher}", dynamic_ncols=True)
        try:
            if remaining > 0:
                self.agent.learn(total_timesteps=remaining, callback=TrainingCallback(self),
                                 reset_num_timesteps=self.agent.num_timesteps == 0)
            steps = self.agent.num_timesteps
            if not self.last_eval or self.last_eval["env_steps"] != steps:
                self.evaluate(steps)
            self.checkpoint(steps)
            self.agent.save(self.run.path / layout.FINAL_MODEL)
            self.learned.model.save(self.run.path / layout.FINAL_REWARD_MODEL)
        finally:
            if self.bar is not None:
                self.bar.close()
            self.close()
        summary = {**self.last_eval, "teacher": self.teacher.name, "reward": self.config.reward}
        self.run.log("summary", **summary)
        return summary

    def close(self) -> None:
        self.buffer.close()
        self.env.close()
        self.eval_env.close()
