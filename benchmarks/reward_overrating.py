"""How far a retrained r_theta overrates a policy's hard presses, by how it is trained.

Retrains one r_theta (not an ensemble) from scratch on RUN's scored episodes, in their order,
in rounds of --round scores with --updates gradient steps each, once per variant, and prints in
standard deviations of its rewards over the scored steps: the scripted light hold, the scripted
hard press, and POLICY's steps over 40 N of contact force (steps 30 on, 3 episodes, seeds
100-102). "overrating" is the policy's hard steps less the scripted hard press: the lead
r_theta gives hard presses unlike those it was scored on (issue 16, benchmarks/README.md "SAC
on a frozen r_theta"). Variants: adam (the product's), wdX (AdamW, weight decay X), noiseX
(Gaussian noise of SD X on the standardized inputs while training).

    python benchmarks/reward_overrating.py RUN POLICY.zip [--variants adam,wd0.01,noise0.1]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import HARD_PUSH, LIGHT_PUSH, fingertip_press, run_episode
from custom_behaviors.reward_learning.reward_model import RewardModel, RewardModelConfig
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet, ScoringBuffer
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.evaluation import run_policy
from custom_behaviors.training.run_directory import RunDirectory

SEEDS = (100, 101, 102)
HARD_N = 40.0


def retrained(variant: str, scored: ScoredSet, round_size: int, updates: int) -> RewardModel:
    obs_dim, act_dim = scored.states[0].shape[1], scored.actions[0].shape[1]
    model = RewardModel(obs_dim, act_dim, RewardModelConfig(seed=0))
    if variant.startswith("wd"):
        model.optimizer = torch.optim.AdamW(
            model.net.parameters(), lr=model.config.lr, weight_decay=float(variant[2:])
        )
    elif variant.startswith("noise"):
        sigma = float(variant[5:])
        torch.manual_seed(0)

        def add_noise(module: torch.nn.Module, inputs: tuple) -> tuple | None:
            return (inputs[0] + sigma * torch.randn_like(inputs[0]),) if module.training else None

        model.net.body.register_forward_pre_hook(add_noise)
    elif variant != "adam":
        raise SystemExit(f"unknown variant {variant!r}; expected adam, wdX or noiseX")
    rng = np.random.default_rng(0)
    count = len(scored.scores)
    for seen in range(round_size, count + round_size, round_size):
        model.update(scored.select(np.arange(min(seen, count)), scored.scores), updates, rng)
    return model


def standardized_means(
    model: RewardModel, scored_steps: np.ndarray, groups: tuple[np.ndarray, ...]
) -> list[float]:
    """Each group's mean reward in SDs of the model's rewards over the scored steps."""

    def rewards(states: np.ndarray) -> np.ndarray:
        return model.predict_rewards(states)  # r_theta on the state, as the run trained it

    everything = rewards(scored_steps)
    return [float((rewards(g).mean() - everything.mean()) / everything.std()) for g in groups]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the run whose scored episodes are retrained on")
    parser.add_argument("policy", type=Path, help="an agent .zip on RUN's robot")
    parser.add_argument("--variants", default="adam,wd0.01,wd0.1,noise0.1,noise0.3")
    parser.add_argument("--round", type=int, default=10, help="scores per round")
    parser.add_argument("--updates", type=int, default=100, help="gradient steps per round")
    args = parser.parse_args()
    torch.set_num_threads(1)
    config = RunDirectory.open(args.run).config()
    if config.reward_input != "state":  # the retrain, as the figures, is of r_theta on states
        raise SystemExit(f"{args.run} learned r_theta on {config.reward_input}; expected state")
    with ScoringBuffer(args.run / "scores.sqlite") as buffer:
        scored = buffer.scored()
    env = RobotTaskEnv(robot=config.robot, task=config.task)
    agent = load_agent(config, args.policy, env=None)
    episodes = run_policy(
        env, lambda obs: agent.predict(obs, deterministic=True)[0], len(SEEDS), SEEDS[0]
    )
    policy_hard = np.concatenate(
        [e.observations[30:][np.asarray(e.contact_force)[30:] > HARD_N] for e in episodes]
    )
    if len(policy_hard) == 0:
        raise SystemExit(f"{args.policy} never pushes over {HARD_N:g} N in these episodes")

    def held(push: float) -> np.ndarray:
        press = fingertip_press(push=push)
        return np.concatenate([run_episode(env, press, s).observations[30:90] for s in SEEDS])

    light, hard = held(LIGHT_PUSH), held(HARD_PUSH)
    scored_steps = np.concatenate(scored.states)
    print(f"{len(scored.scores)} scored episodes of {args.run}; {len(policy_hard)} hard steps")
    print("variant      light hold  scripted hard  policy hard  overrating")
    for variant in args.variants.split(","):
        started = time.perf_counter()
        model = retrained(variant, scored, args.round, args.updates)
        z = standardized_means(model, scored_steps, (light, hard, policy_hard))
        light_z, hard_z, policy_z = z
        print(
            f"{variant:<12} {light_z:>10.2f}  {hard_z:>13.2f}  {policy_z:>11.2f}  "
            f"{policy_z - hard_z:>10.2f}  ({time.perf_counter() - started:.0f} s)",
            flush=True,
        )


if __name__ == "__main__":
    main()
