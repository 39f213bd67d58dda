"""check-teacher --teacher-noise: what imperfections keep of a teacher's order of episodes."""

from __future__ import annotations

import dataclasses

import pytest

from custom_behaviors import reference_episodes
from custom_behaviors.cli import main
from custom_behaviors.reference_episodes import REFERENCE_GROUPS
from custom_behaviors.teacher import load_teacher
from custom_behaviors.teacher_check import run_references
from custom_behaviors.teacher_noise_check import (
    noise_warnings,
    order_kept,
    order_table,
    score_with_noise,
)

GROUPS = {group.name: group for group in REFERENCE_GROUPS}
RANDOM, HOVER = GROUPS["random"], GROUPS["hover"]


def test_pairs_are_counted_kept_tied_reversed_or_skipped_by_hand() -> None:
    # Clean scores 1, 1.5, 5 (random) and 5.1 (hover); two imperfect draws each; band 0.2.
    scored = {
        RANDOM: [(1.0, (1.0, 3.0)), (1.5, (2.0, 3.1)), (5.0, (None, 2.0))],
        HOVER: [(5.1, (5.0, 5.0))],  # 5.0 against 5.1 is within the band: not an ordered pair
    }
    random, close, every = order_kept(scored)
    # (1, 1.5): kept (1 < 2), tied (3.0 and 3.1). (1, 5): skipped, reversed (3 > 2).
    # (1.5, 5): skipped, reversed (3.1 > 2).
    assert random.ordered == 3
    assert (random.kept, random.tied, random.reversed, random.skipped) == (
        1 / 6,
        1 / 6,
        2 / 6,
        2 / 6,
    )
    assert close.ordered == 1 and (close.kept, close.tied) == (0.5, 0.5)  # (1, 1.5) alone
    # All pairs add (1, 5.1) and (1.5, 5.1), kept in both draws: 5 ordered pairs, 10 draws.
    assert every.ordered == 5
    assert (every.kept, every.tied, every.reversed, every.skipped) == (0.5, 0.1, 0.2, 0.2)
    table = order_table([random, close, every]).splitlines()
    assert table[0].split() == ["pairs", "ordered", "kept", "tied", "reversed", "skipped"]
    assert table[2].split() == ["random", "episodes", "3", "17%", "17%", "33%", "33%"]


def test_the_warning_names_the_noise_and_what_random_pairs_keep() -> None:
    scored = {RANDOM: [(1.0, (1.0, 2.0)), (2.0, (1.0, 1.0))]}  # kept 0 of 2: reversed, tied
    (warning,) = noise_warnings(order_kept(scored), "gauss:9")
    assert warning.startswith("under --teacher-noise gauss:9, only 0% of the pairs")
    assert "50% tie, 50% reverse" in warning
    assert noise_warnings(order_kept({RANDOM: [(1.0, (1.0,)), (2.0, (2.0,))]}), "x") == []


def test_imperfect_scores_are_seeded_and_the_clean_teacher_orders_the_pairs() -> None:
    group = dataclasses.replace(RANDOM, min_episodes=4)
    by_group = run_references([group], 1, seed=0, show_progress=False)
    teacher = load_teacher("side_press")
    first, again = (score_with_noise(teacher, "gauss:0.8", by_group, seed=5) for _ in range(2))
    assert first == again
    other = score_with_noise(teacher, "gauss:0.8", by_group, seed=6)
    assert [draws for _, draws in first[group]] != [draws for _, draws in other[group]]
    clean = [teacher.score(episode) for episode in by_group[group]]
    assert [score for score, _ in first[group]] == clean
    assert all(len(draws) == 20 for _, draws in first[group])
    # Rounding draws nothing: every draw is the clean score rounded.
    exact = score_with_noise(teacher, "integer", by_group, seed=0)
    assert all(draws == (round(score),) * 20 for score, draws in exact[group])


def test_the_command_prints_the_order_table_and_refuses_a_bad_noise_before_running(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(
        reference_episodes, "REFERENCE_GROUPS", (dataclasses.replace(RANDOM, min_episodes=3),)
    )
    args = ["check-teacher", "tip_vertical", "--episodes", "1", "--quiet"]
    assert main([*args, "--teacher-noise", "gauss:0.4,integer"]) == 0
    out = capsys.readouterr().out
    assert "under --teacher-noise gauss:0.4,integer (20 draws per episode)" in out
    assert "random episodes" in out and "close (< 1 point apart)" in out
    assert main([*args, "--teacher-noise", "gauss:-1"]) == 2
    captured = capsys.readouterr()
    assert "gauss" in captured.err and "-1" in captured.err and captured.out == ""
