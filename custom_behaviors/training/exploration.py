"""An exploration bonus from the reward ensemble's disagreement (RUNE: Liang, Shu, Lee and
Abbeel, "Reward Uncertainty for Exploration in Preference-based RL", ICLR 2022).

The agent's reward becomes r_theta + beta_t * sigma(s, a), sigma the standard deviation over
the ensemble's members and beta_t = beta_0 (1 - rho)^t, t the env steps so far. Where the
members agree the teacher's feedback has pinned r_theta down; where they disagree, no scored
episode went there. A policy that has settled on one behaviour none of whose episodes shows
the style (benchmarks/README.md, "The stage switch": 0% style success at a reward fidelity of
0.6-1.0) gets paid to try what the feedback has not covered.

Not RUNE's exactly: each member's rewards are put on the scale of its own scored steps before
the spread is taken. Bradley-Terry fixes a member's per-step reward only up to a constant (every
episode has the same length) and a scale set by how far its returns had to part, so the raw
spread would mostly measure how the members' offsets and scales differ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ExplorationSchedule:
    """beta_t = beta_0 (1 - decay)^t over env steps t; beta_0 = 0 is no bonus."""

    beta0: float
    decay: float

    def beta(self, env_steps: int) -> float:
        return self.beta0 * (1.0 - self.decay) ** max(env_steps, 0)


@dataclass
class MemberScales:
    """Each member's mean and standard deviation over the scored steps, (size,) each."""

    offsets: np.ndarray
    scales: np.ndarray

    @classmethod
    def fit(cls, member_rewards: np.ndarray) -> MemberScales:
        """From (size, N) rewards of the scored steps; a floor on the std, as for the agent's
        own scaling, so that a member rating every step alike is not blown up to noise."""
        rewards = member_rewards.astype(np.float64)
        return cls(rewards.mean(axis=1), np.maximum(rewards.std(axis=1), 1e-3))

    def disagreement(self, member_rewards: np.ndarray) -> np.ndarray:
        """(N,) standard deviation over members of their standardized rewards."""
        standardized = (member_rewards - self.offsets[:, None]) / self.scales[:, None]
        return standardized.std(axis=0)

    def to_lists(self) -> dict[str, list[float]]:
        return {"offsets": self.offsets.tolist(), "scales": self.scales.tolist()}

    @classmethod
    def from_lists(cls, state: dict[str, list[float]]) -> MemberScales:
        return cls(np.asarray(state["offsets"]), np.asarray(state["scales"]))
