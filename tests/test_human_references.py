"""The 4 references beside an episode to score, and when the page opens a browser."""

from __future__ import annotations

import numpy as np
import pytest

from custom_behaviors.errors import UserError
from custom_behaviors.human.references import choose_references, fingertip_path
from custom_behaviors.human.teacher import has_display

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
