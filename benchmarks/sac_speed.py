"""Training env steps per second of SAC variants, side by side in one run (issue 11, part 2).

    python benchmarks/sac_speed.py [--threads 1] [--steps 2000] [--block 250]
        [--variants sb3,lean,...]

Every variant trains on its own copy of the product's env (PushButton with the side_press
teacher's true per-step reward, wrapped as the trainer wraps it) with make_agent's settings, from
the same seed. After the warm-up, the variants take turns in blocks of --block env steps until
each has trained --steps, so that load from other processes falls on all of them alike. Printed:
each variant's env steps/s over all its blocks and its ratio to SB3's SAC defaults.
The trainer's callback (scoring, evaluations) is left out: its cost is the same for all.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from typing import Any

import torch
from stable_baselines3 import SAC
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import load_teacher
from custom_behaviors.training.agents import (
    agent_settings,
    algorithm_class,
    with_config_precision,
    without_sb3_log,
)
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.feedback_env import FeedbackEnv
from custom_behaviors.training.lean_sac import LeanSAC
from custom_behaviors.training.rewards import TrueReward


@contextlib.contextmanager
def bf16_matmuls() -> Iterator[None]:
    """fp32 tensors, but oneDNN multiplies matrices in bf16 (AMX where the CPU has it)."""
    matmul = torch.backends.mkldnn.matmul
    before = matmul.fp32_precision
    matmul.fp32_precision = "bf16"
    try:
        yield
    finally:
        matmul.fp32_precision = before


@dataclass
class Variant:
    name: str
    algorithm: type[OffPolicyAlgorithm] | None = None  # None: the product's, by `product`
    settings: dict[str, Any] = field(default_factory=dict)  # over make_agent's
    context: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext
    product: str = "sac"  # the --algorithm whose make_agent settings the variant starts from
    sac_precision: str = "fp32"  # the product's --sac-precision (LeanSAC's update_precision)


# CrossQ's own network sizes and learning rate (its paper's), or make_agent's 256 x 256.
CROSSQ_OWN = {"policy_kwargs": {"optimizer_kwargs": {"fused": True}}, "learning_rate": 1e-3}
CROSSQ_256 = {"learning_rate": 1e-3}


VARIANTS = {
    variant.name: variant
    for variant in (
        Variant("sb3", SAC),
        Variant("lean", LeanSAC),
        Variant("lean train_freq 4", LeanSAC, {"train_freq": 4, "gradient_steps": 4}),
        Variant("lean bf16 matmuls", LeanSAC, context=bf16_matmuls),
        Variant("lean bf16 autocast", LeanSAC, sac_precision="bf16"),  # --sac-precision bf16
        Variant(
            "lean bf16 mm tf 4",
            LeanSAC,
            {"train_freq": 4, "gradient_steps": 4},
            context=bf16_matmuls,
        ),
        Variant("crossq", settings=CROSSQ_OWN, product="crossq"),
        Variant("crossq 256", settings=CROSSQ_256, product="crossq"),
    )
}
DEFAULT_VARIANTS = [name for name in VARIANTS if not name.startswith("crossq")]


def make_env(teacher: str) -> DummyVecEnv:
    env = FeedbackEnv(RobotTaskEnv(), TrueReward(load_teacher(teacher)))
    return DummyVecEnv([lambda: env])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--steps", type=int, default=2000, help="timed env steps per variant")
    parser.add_argument("--block", type=int, default=250, help="env steps per turn")
    parser.add_argument("--teacher", default="side_press")
    parser.add_argument(
        "--variants",
        default=",".join(DEFAULT_VARIANTS),
        help=f"comma-separated, of: {', '.join(VARIANTS)} (default: all but crossq's)",
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    chosen = [VARIANTS[name.strip()] for name in args.variants.split(",")]
    config = TrainConfig(teacher=args.teacher)
    agents = {}
    for variant in chosen:
        env = make_env(args.teacher)
        product = replace(config, algorithm=variant.product, sac_precision=variant.sac_precision)
        settings = {**agent_settings(product, env), **variant.settings}
        try:
            algorithm = variant.algorithm or algorithm_class(variant.product)
        except UserError as error:  # crossq without sb3-contrib: say how to install it
            raise SystemExit(f"{variant.name}: {error}") from None
        agent = without_sb3_log(algorithm("MlpPolicy", env, **settings))
        agents[variant.name] = with_config_precision(agent, product)
    print(f"load before: {os.getloadavg()[0]:.2f}; torch threads {args.threads}")
    seconds = dict.fromkeys(agents, 0.0)
    warm = config.warmup_steps + args.block  # the first updates are not timed
    for variant in chosen:
        with variant.context():
            agents[variant.name].learn(warm)
    done = 0
    while done < args.steps:
        block = min(args.block, args.steps - done)
        for variant in chosen:
            with variant.context():
                start = time.perf_counter()
                agents[variant.name].learn(block, reset_num_timesteps=False)
                seconds[variant.name] += time.perf_counter() - start
        done += block
    print(f"load after: {os.getloadavg()[0]:.2f}; {done} timed env steps per variant")
    base = done / seconds["sb3" if "sb3" in seconds else chosen[0].name]
    print(f"{'variant':<22} {'env steps/s':>11} {'ratio':>6}")
    for variant in chosen:
        rate = done / seconds[variant.name]
        print(f"{variant.name:<22} {rate:>11.1f} {rate / base:>6.2f}")


if __name__ == "__main__":
    main()
