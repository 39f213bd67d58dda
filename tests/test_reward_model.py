"""The reward net r_theta: shape of the net, masking, determinism, saving, and learning.

The learning tests use the synthetic problem of
`custom_behaviors.reward_learning.synthetic_scores`, with a known per-step reward: states in
R^8 move along noisy straight paths of 50-100 steps; the true reward is tanh(w . s); a
trajectory's score is its true return mapped linearly to 0-10. They train a 3 x 64 net (the
default 3 x 256 is ~8x slower on these CPUs and is timed in benchmarks/reward_speed.py).
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from custom_behaviors.errors import UserError
from custom_behaviors.reward_learning.ranking import kendall_tau_b
from custom_behaviors.reward_learning.reward_model import (
    FIT_WINDOW,
    RewardModel,
    RewardModelConfig,
    masked_returns,
)
from custom_behaviors.reward_learning.scoring_buffer import ScoredSet
from custom_behaviors.reward_learning.synthetic_scores import (
    ACTION_DIM,
    STATE_DIM,
    SyntheticProblem,
    make_problem,
    train_and_judge,
)

OBS_DIM, ACT_DIM = STATE_DIM, ACTION_DIM
SMALL = RewardModelConfig(hidden_sizes=(64, 64, 64))


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _scored(states: list[np.ndarray], scores: np.ndarray) -> ScoredSet:
    actions = [np.zeros((len(s), ACT_DIM), dtype=np.float32) for s in states]
    n = len(states)
    return ScoredSet(np.arange(n), states, actions, np.asarray(scores, float), ["t"] * n)


@pytest.fixture(scope="module")
def problem() -> SyntheticProblem:
    return make_problem(num_train=100, num_test=200, seed=0)


def _fidelity(problem: SyntheticProblem, scores: np.ndarray, label_mode: str, steps: int) -> float:
    """Kendall tau between learned and true returns of the 200 held-out trajectories."""
    tau, stats = train_and_judge(problem, scores, replace(SMALL, label_mode=label_mode), steps)
    assert np.isfinite(stats["loss"]) and 0.0 <= stats["accuracy"] <= 1.0
    return tau


def test_the_net_is_the_papers() -> None:
    model = RewardModel(26, 4)
    layers = list(model.net.body)
    linears = [m for m in layers if isinstance(m, nn.Linear)]
    shapes = [(m.in_features, m.out_features) for m in linears]
    assert shapes == [(26, 256), (256, 256), (256, 256), (256, 1)]
    assert sum(isinstance(m, nn.LeakyReLU) for m in layers) == 3 and isinstance(layers[-1], nn.Tanh)
    with_actions = RewardModel(26, 4, RewardModelConfig(input="state_action"))
    assert with_actions.net.body[0].in_features == 30
    assert model.optimizer.param_groups[0]["lr"] == 1e-3 and model.config.batch_size == 128


def test_predicted_rewards_are_bounded_per_transition() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, SMALL)
    states = np.random.default_rng(0).normal(scale=50, size=(1000, OBS_DIM))
    rewards = model.predict_rewards(states, batch_size=300)  # chunks of 300, a short last one
    assert rewards.shape == (1000,) and rewards.dtype == np.float32
    assert np.all(np.abs(rewards) <= 1.0)
    first = model.predict_rewards(states[:10])  # other chunk sizes: other BLAS kernels
    np.testing.assert_allclose(rewards[:10], first, rtol=1e-5, atol=1e-6)
    state_action = RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, input="state_action"))
    with pytest.raises(ValueError, match="actions"):
        state_action.predict_rewards(states)
    assert state_action.predict_rewards(states, np.zeros((1000, ACT_DIM))).shape == (1000,)
    with pytest.raises(ValueError, match="shape"):
        model.predict_rewards(np.zeros((5, OBS_DIM + 1)))


def test_padding_never_changes_a_return() -> None:
    model = RewardModel(OBS_DIM, ACT_DIM, SMALL)
    rng = np.random.default_rng(1)
    short, long = rng.normal(size=(7, OBS_DIM)), rng.normal(size=(90, OBS_DIM))
    alone = model.predict_returns([short])[0]
    together = model.predict_returns([long, short])
    assert together[1] == pytest.approx(alone, rel=1e-5, abs=1e-5)
    assert alone == pytest.approx(float(model.predict_rewards(short).sum()), rel=1e-5, abs=1e-5)
    # The mask, not the zeros, removes padding: garbage in the padded steps changes nothing.
    inputs = torch.full((1, 20, OBS_DIM), 1e3)
    inputs[0, :7] = torch.from_numpy(short.astype(np.float32))
    mask = torch.zeros(1, 20)
    mask[0, :7] = 1.0
    with torch.inference_mode():
        assert float(masked_returns(model.net, inputs, mask)[0]) == pytest.approx(alone, rel=1e-5)


def test_the_same_seed_gives_the_same_model(problem: SyntheticProblem) -> None:
    scored = _scored(problem.train[:20], problem.scores[:20])
    torch.manual_seed(123)
    outside = torch.rand(1)
    models = [RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, seed=s)) for s in (7, 7, 8)]
    torch.manual_seed(123)
    assert torch.equal(torch.rand(1), outside), "building a model moved the global torch RNG"
    for model in models:
        model.update(scored, 3, np.random.default_rng(0))
    a, b, c = (m.net.state_dict() for m in models)
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_save_and_load_round_trip(tmp_path: Path, problem: SyntheticProblem) -> None:
    config = replace(
        SMALL, input="state_action", label_mode="soft", pair_sampling="entropy", seed=3
    )
    model = RewardModel(OBS_DIM, ACT_DIM, config)
    scored = _scored(problem.train[:20], problem.scores[:20])
    model.update(scored, 2, np.random.default_rng(0))
    model.save(tmp_path / "reward_model.pt")
    loaded = RewardModel.load(tmp_path / "reward_model.pt")
    assert loaded.config == config and (loaded.obs_dim, loaded.act_dim) == (OBS_DIM, ACT_DIM)
    states, actions = problem.test[0], np.ones((len(problem.test[0]), ACT_DIM))
    predicted = model.predict_rewards(states, actions)
    np.testing.assert_array_equal(loaded.predict_rewards(states, actions), predicted)
    # The optimiser state comes back too: one more identical update stays identical.
    model.update(scored, 1, np.random.default_rng(5))
    loaded.update(scored, 1, np.random.default_rng(5))
    predicted = model.predict_rewards(states, actions)
    np.testing.assert_array_equal(loaded.predict_rewards(states, actions), predicted)


def test_bad_checkpoints_and_configs_are_refused(tmp_path: Path) -> None:
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(UserError, match="not a reward model checkpoint"):
        RewardModel.load(tmp_path / "junk.pt")
    torch.save({"weights": torch.zeros(2)}, tmp_path / "other.pt")
    with pytest.raises(UserError, match="not a custom-behaviors reward model"):
        RewardModel.load(tmp_path / "other.pt")
    with pytest.raises(UserError, match="no reward model file"):
        RewardModel.load(tmp_path / "missing.pt")
    with pytest.raises(UserError, match="label_mode"):
        RewardModelConfig(label_mode="fuzzy")  # type: ignore[arg-type]
    with pytest.raises(UserError, match="input"):
        RewardModelConfig(input="pixels")  # type: ignore[arg-type]
    with pytest.raises(UserError, match="precision 'fp16'"):
        RewardModelConfig(precision="fp16")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="at least 2"):
        one = _scored([np.zeros((5, OBS_DIM))], [3.0])
        RewardModel(OBS_DIM, ACT_DIM, SMALL).update(one, 1, np.random.default_rng(0))


def test_learned_returns_rank_held_out_trajectories(problem: SyntheticProblem) -> None:
    # Hard labels: on clean scores they give the best ranking (see the next test).
    assert _fidelity(problem, problem.scores, "hard", steps=300) >= 0.9


def test_bf16_training_learns_as_fp32_does_and_keeps_fp32_weights(
    problem: SyntheticProblem,
) -> None:
    fidelity = {}
    for precision in ("fp32", "bf16"):
        config = replace(SMALL, label_mode="hard", precision=precision)
        # 100 steps: on a CPU without native bf16 (AMD Zen 2) each bf16 step is emulated and
        # ~10x an fp32 one; both reach tau 0.925 here, as at 300 steps (0.940).
        fidelity[precision], stats = train_and_judge(problem, problem.scores, config, 100)
        assert np.isfinite(stats["loss"])
    # benchmarks/reward_precision.py measured the paper's 3 x 256 net within 0.005 of fp32 on
    # this problem; 0.03 leaves room for this small net's own rounding and for other CPUs.
    assert fidelity["bf16"] >= 0.9 and abs(fidelity["bf16"] - fidelity["fp32"]) < 0.03, fidelity
    model = RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, precision="bf16"))
    model.update(_scored(problem.train[:20], problem.scores[:20]), 2, np.random.default_rng(0))
    assert all(p.dtype == torch.float32 for p in model.net.parameters())
    assert model.predict_rewards(problem.test[0]).dtype == np.float32


def test_bf16_training_is_deterministic_by_seed(problem: SyntheticProblem) -> None:
    scored = _scored(problem.train[:20], problem.scores[:20])
    models = [RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, precision="bf16")) for _ in range(2)]
    for model in models:
        model.update(scored, 3, np.random.default_rng(0))
    a, b = (m.net.state_dict() for m in models)
    assert all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.slow
def test_adaptive_labels_lose_less_to_noisy_scores_than_hard_ones(
    problem: SyntheticProblem,
) -> None:
    # Noise as in the paper's robustness study: s' ~ N(s, 0.8), in steps of 0.5, clipped.
    noisy = problem.noisy_scores(0.8, seed=2)
    tau = {
        (mode, kind): _fidelity(problem, scores, mode, steps=200)
        for mode in ("hard", "adaptive")
        for kind, scores in (("clean", problem.scores), ("noisy", noisy))
    }
    loss_hard = tau["hard", "clean"] - tau["hard", "noisy"]
    loss_adaptive = tau["adaptive", "clean"] - tau["adaptive", "noisy"]
    assert loss_adaptive <= loss_hard, tau
    # Not "adaptive >= hard": measured by benchmarks/label_noise.py (5 seeds), adaptive labels
    # trail hard ones by 0.014 at 200 steps and match them (+0.004 +- 0.02) only at 2000; with
    # clean scores they trail by 0.03-0.05. Smoothed labels cap each pair's Bradley-Terry logit.
    assert tau["adaptive", "noisy"] >= tau["hard", "noisy"] - 0.05, tau
    assert tau["adaptive", "noisy"] >= 0.6, tau


def test_fit_accuracy_stops_an_update_once_a_window_of_steps_orders_its_pairs(
    problem: SyntheticProblem,
) -> None:
    scored = _scored(problem.train[:20], problem.scores[:20])
    full = RewardModel(OBS_DIM, ACT_DIM, SMALL)
    early = RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, fit_accuracy=0.97))
    rng_full, rng_early = np.random.default_rng(4), np.random.default_rng(4)
    ran = full.update(scored, 150, rng_full)
    stopped = early.update(scored, 150, rng_early)
    assert ran["steps"] == 150
    assert FIT_WINDOW <= stopped["steps"] < 150
    # The same seed stops at the same step with the same weights.
    twin = RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, fit_accuracy=0.97))
    assert twin.update(scored, 150, np.random.default_rng(4))["steps"] == stopped["steps"]
    for name, weights in early.net.state_dict().items():
        assert torch.equal(weights, twin.net.state_dict()[name]), name
    # Every pair was drawn up front, so the caller's generator moved as far either way.
    assert rng_full.random() == rng_early.random()
    # A model that stopped early orders its own pairs nearly as well as one that ran on.
    returns = [m.predict_returns(scored.states) for m in (early, full)]
    taus = [kendall_tau_b(r, scored.scores) for r in returns]
    assert taus[0] >= 0.9 and taus[1] >= 0.9


def test_fit_accuracy_that_no_window_reaches_takes_every_step(problem: SyntheticProblem) -> None:
    # One trajectory scored 20 ways: no return can order a pair of copies, so no window fits.
    states = [problem.train[0]] * 20
    scores = np.linspace(0.0, 9.5, 20)
    model = RewardModel(OBS_DIM, ACT_DIM, replace(SMALL, fit_accuracy=0.97))
    assert model.update(_scored(states, scores), 30, np.random.default_rng(0))["steps"] == 30
    with pytest.raises(UserError, match="fit_accuracy 1.5"):
        RewardModelConfig(fit_accuracy=1.5)
