"""The two-stage scoring schedule (paper, section 4.3), driven by the teacher's own scores.

Stage 1 scores `stage1_scores` of every `stage1_every` episodes. Once a round's mean teacher
score reaches `stage2_switch` the schedule moves to stage 2, `stage2_scores` of every
`stage2_every` episodes, for good. The budget ends all scoring. The switch reads only scores
the teacher gave, never the env's hidden truth, so a person can drive it as well as a script.

Not from the paper (the defaults are set in the run's config; measured in benchmarks/README.md,
"The stage switch"):
- the switch: the paper's is 2.5, a quarter of the scale. A round of reach-only episodes
  averages 2.5-3.5 under both built-in teachers, and a run that switched on it learned the
  style from 10 scores per 100 episodes. The scores loop's default is 5.0.
- `stage1_max_scores` ends stage 1 after that many scores whatever they were. A noisy teacher
  of a poor early policy may never give a round that averages the switch (its true scores span
  ~1 point, its noise ~0.9), and 5 scores every 10 episodes would then spend a 300-score budget
  by 60k env steps, leaving the rest of the run on a frozen reward.
- `pacing="budget"` spaces stage 2's rounds so that the scores left last to the run's last
  episode, rather than one round per 100 episodes (off by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

STAGE2_PACINGS = ("paper", "budget")


def episodes_left(total_steps: int, episodes_done: int, episode_steps: int) -> int:
    """Episodes a run has still to go: they are all one length (the env truncates, never ends
    early), so the step cap says how many."""
    return max(total_steps // episode_steps - episodes_done, 0)


@dataclass
class ScoringSchedule:
    stage1_scores: int
    stage1_every: int
    stage2_scores: int
    stage2_every: int
    stage2_switch: float
    budget: int
    stage1_max_scores: int = 0  # 0: stage 1 lasts until the switch, as in the paper
    pacing: str = "paper"  # or "budget": see the module docstring
    stage: int = 1
    episodes_since_round: int = 0
    paced_every: int | None = None  # stage 2's gap under budget pacing, as last worked out

    @property
    def every(self) -> int:
        if self.stage == 1:
            return self.stage1_every
        return self.stage2_every if self.paced_every is None else self.paced_every

    def episode_finished(self, scores_given: int, episodes_left: int | None = None) -> int:
        """Count one episode; the number of trajectories to score now (0: no round due).

        `episodes_left`: episodes the run has still to go after this one (None: unknown,
        as the paper's pacing needs)."""
        self.episodes_since_round += 1
        if self.stage == 1 and 0 < self.stage1_max_scores <= scores_given:
            # Stage 1 comes first, so every score given so far was given in stage 1.
            self.stage = 2
        if self.pacing == "budget" and self.stage == 2 and episodes_left is not None:
            self.paced_every = self._paced_gap(scores_given, episodes_left)
        if self.episodes_since_round < self.every or scores_given >= self.budget:
            return 0
        self.episodes_since_round = 0
        per_round = self.stage1_scores if self.stage == 1 else self.stage2_scores
        return min(per_round, self.budget - scores_given)

    def _paced_gap(self, scores_given: int, episodes_left: int) -> int:
        """Episodes per stage-2 round that spend the scores left on the episodes left, between
        stage 1's gap (never asked more often) and stage 2's (never less often)."""
        rounds_left = math.ceil(max(self.budget - scores_given, 1) / self.stage2_scores)
        gap = math.ceil((self.episodes_since_round + episodes_left) / rounds_left)
        return min(max(gap, self.stage1_every), self.stage2_every)

    def round_scored(self, scores: list[float]) -> None:
        """Move to stage 2 once a round's mean score reaches the switch."""
        if self.stage == 1 and scores and sum(scores) / len(scores) >= self.stage2_switch:
            self.stage = 2

    def switch_to_stage2(self) -> None:
        """Move to stage 2 now, for good: a person may judge the robot good enough before a
        round's mean reaches the switch (the paper lets its users do so)."""
        self.stage = 2

    def state_dict(self) -> dict[str, Any]:
        """What a checkpoint keeps; the stage sizes come back from the run's config."""
        return {"stage": self.stage, "episodes_since_round": self.episodes_since_round}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.stage = int(state["stage"])
        self.episodes_since_round = int(state["episodes_since_round"])
