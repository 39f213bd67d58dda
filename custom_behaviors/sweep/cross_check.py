"""A finished trial's final style success under every installed teacher, cached in its folder.

The run's own teacher needs nothing new: its final evaluation judged by it. The others need
episodes of the final model (`run_policy` + `judge`, as `custom-behaviors eval` does), which is
worth doing once: the figures go to TRIAL/cross_eval.json, keyed by the episode count and the
final model's env steps, so a report can be redone in seconds and a trial trained on (`train
--resume --total-steps`) is judged again.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium

from custom_behaviors import registry
from custom_behaviors.teacher import load_teacher_class
from custom_behaviors.training import run_directory as layout
from custom_behaviors.training.agents import load_agent
from custom_behaviors.training.evaluation import judge, run_policy
from custom_behaviors.training.run_directory import RunDirectory

CACHE = "cross_eval.json"
ENV_ID = "custom_behaviors/PushButton-v0"  # registered by the package, as gymnasium users make it


def installed_teachers() -> list[str]:
    """The installed teachers that can judge an episode alone (not a person at the page)."""
    return [
        name for name in registry.registered("teachers") if not load_teacher_class(name).interactive
    ]


def own_style_success(run: RunDirectory) -> tuple[str, float] | None:
    """The teacher that judged the run's final evaluation and its style success there."""
    evaluations = run.metrics("eval")
    if not evaluations:
        return None
    return evaluations[-1]["teacher"], evaluations[-1]["style_success"]


def cached(path: Path, episodes: int) -> dict[str, float] | None:
    """The cached cross-teacher figures if they belong to this model and episode count."""
    run = RunDirectory(path)
    summaries = run.metrics("summary")
    if not summaries or not (path / CACHE).is_file():
        return None
    try:
        cache = json.loads((path / CACHE).read_text())
    except json.JSONDecodeError:
        return None
    model_steps = summaries[-1].get("env_steps")
    if cache.get("episodes") != episodes or cache.get("env_steps") != model_steps:
        return None
    return dict(cache["style_success"])


def cross_style_success(path: Path, episodes: int) -> dict[str, float]:
    """Final style success by teacher (all installed ones, and the run's own): cached, or run.

    Only for finished runs (a summary line and the final model); {} for others.
    """
    run = RunDirectory(path)
    summaries = run.metrics("summary")
    own = own_style_success(run)
    if not summaries or own is None:
        return {}
    judges = installed_teachers()
    figures = {
        name: value for name, value in (cached(path, episodes) or {}).items() if name in judges
    }
    missing = [name for name in judges if name != own[0] and name not in figures]
    if missing and not (path / layout.FINAL_MODEL).is_file():
        return {}  # nothing to judge the rest with (an archived trial keeps only the cache)
    if missing:
        config = run.config()
        # The run's own robot and task, where the config names them.
        scene = {key: getattr(config, key) for key in ("robot", "task") if hasattr(config, key)}
        env = gymnasium.make(ENV_ID, disable_env_checker=True, **scene)
        agent = load_agent(config, path / layout.FINAL_MODEL, env=None)
        records = run_policy(env, lambda obs: agent.predict(obs, deterministic=True)[0], episodes)
        env.close()
        for name in missing:
            figures[name] = judge(records, registry.load("teachers", name)()).style_success
        layout.write_json(
            path / CACHE,
            {
                "episodes": episodes,
                "style_success": figures,
                "env_steps": summaries[-1]["env_steps"],
            },
        )
    return {**figures, own[0]: own[1]}
