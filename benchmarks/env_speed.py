"""Env steps per second with random actions, and resets per second, on one core.

python benchmarks/env_speed.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")


from custom_behaviors.env import RobotTaskEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--resets", type=int, default=2000)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # one core
    env = RobotTaskEnv()
    env.reset(seed=0)
    env.action_space.seed(0)
    start = time.perf_counter()
    for _ in range(args.steps):
        _, _, _, truncated, _ = env.step(env.action_space.sample())
        if truncated:
            env.reset()
    step_rate = args.steps / (time.perf_counter() - start)
    start = time.perf_counter()
    for seed in range(args.resets):
        env.reset(seed=seed)
    reset_rate = args.resets / (time.perf_counter() - start)
    print(
        f"control period: {env.sim.control_period * 1000:.1f} ms ({env.sim.substeps} substeps of "
        f"{env.sim.timestep * 1000:.2f} ms)"
    )
    print(f"env steps/s (random actions, 1 core): {step_rate:,.0f}")
    print(f"physics steps/s inside env steps:     {step_rate * env.sim.substeps:,.0f}")
    print(f"resets/s:                             {reset_rate:,.0f}")
    env.close()


if __name__ == "__main__":
    main()
