"""LeanSAC is SB3's SAC: the same parameters from the same seed and buffer, and SB3 checkpoints."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC

from custom_behaviors.training.agents import load_agent, make_agent, without_sb3_log
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.lean_sac import LeanSAC

# fp32 throughout; the two should agree to rounding at most (they agree bitwise here).
TOLERANCE = {"rtol": 1e-6, "atol": 1e-7}
SETTINGS = {
    "policy_kwargs": {"net_arch": [64, 64], "optimizer_kwargs": {"fused": True}},
    "batch_size": 32,
    "learning_starts": 100,
    "buffer_size": 1000,
    "seed": 0,
    "device": "cpu",
}


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def make(algorithm: type[SAC], **overrides: object) -> SAC:
    # Pendulum: a cheap continuous env with non-unit action bounds (+-2), so the action
    # rescaling in _sample_action is exercised too.
    # SB3's configure(None, ...) would make a /tmp/SB3-<time> folder for every agent.
    return without_sb3_log(
        algorithm("MlpPolicy", gym.make("Pendulum-v1"), **{**SETTINGS, **overrides})
    )


def fill_buffer(agent: SAC, count: int = 200) -> None:
    rng = np.random.default_rng(1)
    obs_dim, act_dim = agent.observation_space.shape[0], agent.action_space.shape[0]
    for index in range(count):
        agent.replay_buffer.add(
            rng.normal(size=(1, obs_dim)).astype(np.float32),
            rng.normal(size=(1, obs_dim)).astype(np.float32),
            rng.uniform(-1, 1, size=(1, act_dim)).astype(np.float32),
            rng.normal(size=1).astype(np.float32),
            np.array([index % 50 == 49]),
            [{}],
        )


def twins(**overrides: object) -> tuple[SAC, LeanSAC]:
    """An SB3 SAC and a LeanSAC with the same parameters and the same replay buffer."""
    sb3, lean = make(SAC, **overrides), make(LeanSAC, **overrides)
    lean.policy.load_state_dict(sb3.policy.state_dict())
    if sb3.log_ent_coef is not None:
        with torch.no_grad():
            lean.log_ent_coef.copy_(sb3.log_ent_coef)
    fill_buffer(sb3)
    fill_buffer(lean)
    return sb3, lean


def state(agent: SAC) -> dict[str, torch.Tensor]:
    """Actor, critic and target-critic parameters and the entropy coefficient."""
    tensors = {name: value.detach().clone() for name, value in agent.policy.state_dict().items()}
    tensors["ent_coef"] = (
        agent.log_ent_coef.detach().exp().clone()
        if agent.log_ent_coef is not None
        else agent.ent_coef_tensor.clone()
    )
    return tensors


def assert_same(a: SAC, b: SAC) -> None:
    first, second = state(a), state(b)
    assert first.keys() == second.keys()
    assert any(name.startswith("critic_target.") for name in first)
    for name in first:
        torch.testing.assert_close(second[name], first[name], **TOLERANCE, msg=name)


def train_both(sb3: SAC, lean: LeanSAC, gradient_steps: int, seed: int) -> None:
    # Same draws for both: replay sampling reads numpy's global generator, actions torch's.
    for agent in (sb3, lean):
        np.random.seed(seed)
        torch.manual_seed(seed)
        agent.train(gradient_steps=gradient_steps, batch_size=agent.batch_size)


@pytest.mark.parametrize("ent_coef", ["auto", 0.1])
def test_one_train_call_matches_sb3(ent_coef: str | float) -> None:
    sb3, lean = twins(ent_coef=ent_coef)
    before = state(sb3)
    train_both(sb3, lean, gradient_steps=1, seed=3)
    assert not torch.equal(state(sb3)["actor.mu.weight"], before["actor.mu.weight"])
    assert_same(sb3, lean)


def test_several_train_calls_match_sb3() -> None:
    sb3, lean = twins(target_update_interval=2)
    for call, steps in enumerate((5, 1, 3)):
        train_both(sb3, lean, gradient_steps=steps, seed=call)
    assert_same(sb3, lean)
    assert sb3._n_updates == lean._n_updates == 9
    for key in ("train/actor_loss", "train/critic_loss", "train/ent_coef", "train/ent_coef_loss"):
        assert lean.logger.name_to_value[key] == pytest.approx(
            sb3.logger.name_to_value[key], rel=1e-5
        )


def test_a_different_draw_gives_different_parameters() -> None:
    """The comparison above can fail: one other replay draw is enough to tell them apart."""
    sb3, lean = twins()
    np.random.seed(0)
    torch.manual_seed(0)
    sb3.train(gradient_steps=1, batch_size=sb3.batch_size)
    np.random.seed(1)
    torch.manual_seed(0)
    lean.train(gradient_steps=1, batch_size=lean.batch_size)
    with pytest.raises(AssertionError):
        assert_same(sb3, lean)


def test_learn_from_the_same_seed_gives_the_same_run() -> None:
    """Acting (lean _sample_action) and training together, through SB3's own loop."""
    # One after the other: building an agent seeds the global generators that learn() draws from.
    sb3 = make(SAC)
    sb3.learn(300)
    lean = make(LeanSAC)
    lean.learn(300)
    assert_same(sb3, lean)
    np.testing.assert_array_equal(lean.replay_buffer.actions, sb3.replay_buffer.actions)
    again = make(LeanSAC)
    again.learn(300)
    assert_same(lean, again)


def test_checkpoints_load_both_ways(tmp_path: Path) -> None:
    sb3, lean = twins()
    train_both(sb3, lean, gradient_steps=2, seed=0)
    lean.save(tmp_path / "lean.zip")
    sb3.save(tmp_path / "sb3.zip")
    assert_same(lean, SAC.load(tmp_path / "lean.zip", device="cpu"))
    from_sb3 = LeanSAC.load(tmp_path / "sb3.zip", env=gym.make("Pendulum-v1"), device="cpu")
    assert isinstance(from_sb3, LeanSAC)
    assert_same(sb3, from_sb3)
    # The optimiser states came along: both go on to the same parameters.
    without_sb3_log(from_sb3)
    from_sb3.replay_buffer = lean.replay_buffer
    train_both(sb3, from_sb3, gradient_steps=2, seed=5)
    assert_same(sb3, from_sb3)


def test_algorithm_sac_builds_lean_sac_and_reads_sb3_checkpoints(tmp_path: Path) -> None:
    """`--algorithm sac` is LeanSAC; a checkpoint SB3's SAC wrote (older runs) still loads."""
    config = TrainConfig(algorithm="sac", net_width=64, batch_size=32, buffer_size=1000)
    env = gym.make("Pendulum-v1")
    assert isinstance(make_agent(config, env), LeanSAC)
    old = make(SAC)
    old.save(tmp_path / "agent.zip")
    loaded = load_agent(config, tmp_path / "agent.zip", env)
    assert isinstance(loaded, LeanSAC)
    assert_same(old, loaded)


def test_bf16_updates_stay_close_to_fp32_are_deterministic_and_follow_the_config(
    tmp_path: Path,
) -> None:
    """--sac-precision bf16: fp32 weights moved by bf16 products, so near fp32's but not equal;
    the same seed gives the same weights; a checkpoint loads with the config's precision."""
    fp32, bf16, again = make(LeanSAC), make(LeanSAC), make(LeanSAC)
    for agent in (bf16, again):
        agent.policy.load_state_dict(fp32.policy.state_dict())
        agent.update_precision = "bf16"
    for agent in (fp32, bf16, again):
        fill_buffer(agent)
        np.random.seed(4)
        torch.manual_seed(4)
        agent.train(gradient_steps=3, batch_size=agent.batch_size)
    assert_same(bf16, again)
    with pytest.raises(AssertionError):
        assert_same(fp32, bf16)
    for name, value in state(fp32).items():
        torch.testing.assert_close(state(bf16)[name], value, rtol=0.05, atol=0.02, msg=name)

    config = TrainConfig(net_width=64, batch_size=32, buffer_size=1000, sac_precision="bf16")
    env = gym.make("Pendulum-v1")
    assert make_agent(config, env).update_precision == "bf16"
    bf16.save(tmp_path / "agent.zip")
    assert load_agent(TrainConfig(), tmp_path / "agent.zip", env).update_precision == "fp32"
    assert load_agent(config, tmp_path / "agent.zip", env).update_precision == "bf16"


def test_bf16_steps_see_the_weights_the_step_before_wrote() -> None:
    """Autocast caches its bf16 copies of the weights until its context exits, and an optimiser
    step does not refresh them: two gradient steps in one bf16 call must equal two calls."""
    together, apart = make(LeanSAC), make(LeanSAC)
    apart.policy.load_state_dict(together.policy.state_dict())
    for agent, calls in ((together, [2]), (apart, [1, 1])):
        agent.update_precision = "bf16"
        fill_buffer(agent)
        np.random.seed(6)
        torch.manual_seed(6)
        for steps in calls:
            agent.train(gradient_steps=steps, batch_size=agent.batch_size)
    assert_same(together, apart)
