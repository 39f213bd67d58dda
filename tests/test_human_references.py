"""The 4 references beside an episode to score, and when the page opens a browser."""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.human.references import choose_references, fingertip_path, references_for
from custom_behaviors.human.teacher import has_display
from custom_behaviors.reward_learning.scoring_records import ScoredSet

LABELS = ("button_x", "button_y", "button_z", "x", "button_from_fingertip_x",
          "button_from_fingertip_y", "button_from_fingertip_z")  # fmt: skip


def _line(start: float, steps: int = 20) -> np.ndarray:
    """A fingertip path along x from `start`, metres."""
    return np.column_stack(
        [np.linspace(start, start + 0.1, steps), np.zeros(steps), np.zeros(steps)]
    )


def test_the_fingertip_path_is_the_button_minus_its_offset_from_the_fingertip() -> None:
    states = np.array([[0.5, 0.1, 0.08, 9.0, 0.1, -0.1, -0.2]])
    np.testing.assert_allclose(fingertip_path(states, LABELS), [[0.4, 0.2, 0.28]], atol=1e-7)
    with pytest.raises(UserError, match="button_from_fingertip"):
        fingertip_path(states[:, :3], LABELS[:3])


def test_two_nearest_by_path_then_two_other_nearest_by_learned_return() -> None:
    paths = [_line(start) for start in (0.0, 0.3, 0.01, 0.5, 0.02)]
    returns = [50.0, 10.0, 40.0, 11.0, 12.0]
    # Episode to score: its path is near ids 1 and 3's (starts 0.0, then 0.01), its return 10.5.
    chosen = choose_references(_line(0.002), 10.5, [1, 2, 3, 4, 5], paths, returns, [9, 2, 8, 3, 7])
    assert [(r.trajectory_id, r.kind) for r in chosen] == [
        (1, "path"),
        (3, "path"),
        (2, "return"),
        (4, "return"),
    ]
    assert [r.score for r in chosen] == [9, 8, 2, 3]
    assert chosen[0].distance < chosen[1].distance and chosen[2].distance == 0.5
    assert choose_references(_line(0.0), 0.0, [7], paths[:1], [1.0], [5.0])[0].kind == "path"
    assert choose_references(_line(0.0), 0.0, [], [], [], []) == []


def _states(start: float) -> np.ndarray:
    """Observations whose fingertip path is `_line(start)` (button at the origin)."""
    path = _line(start)
    return np.column_stack([np.zeros((len(path), 3)), np.zeros(len(path)), -path])


def test_an_episode_asked_again_is_never_its_own_reference() -> None:
    states = [_states(start) for start in (0.0, 0.01, 0.3, 0.5, 0.6)]
    actions = [np.zeros((20, 4))] * 5
    scored = ScoredSet(np.arange(1, 6), states, actions, np.array([9.0, 8, 2, 3, 7]), ["t"] * 5)

    def flat(states: np.ndarray, actions: np.ndarray) -> float:
        return 0.0  # every learned return alike, so the path alone decides

    (again,) = references_for([(1, states[0], actions[0])], scored, LABELS, flat)
    assert 1 not in [r.trajectory_id for r in again] and again[0].trajectory_id == 2
    (new,) = references_for([(9, states[0], actions[0])], scored, LABELS, flat)
    assert new[0].trajectory_id == 1 and new[0].distance == 0.0  # a new episode, the same path


def test_a_browser_opens_only_with_a_display_and_never_under_ci(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "CI"):
        monkeypatch.delenv(name, raising=False)
    assert not has_display()
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    assert has_display()
    monkeypatch.setenv("CI", "true")
    assert not has_display()
