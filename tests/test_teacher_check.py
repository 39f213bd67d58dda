"""check-teacher: reference episodes scored, a table, and warnings where a teacher cannot teach."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from custom_behaviors import reference_episodes
from custom_behaviors.cli import main
from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.reference_episodes import REFERENCE_GROUPS, ReferenceGroup, style_variants
from custom_behaviors.teacher import Teacher, load_teacher
from custom_behaviors.teacher_check import (
    check_references,
    check_table,
    check_warnings,
    rank_order,
    ranks,
    run_references,
    score_references,
)
from tests.test_readme_teacher_example import _example_teacher

BENCHMARK_TEACHERS = Path(__file__).resolve().parents[1] / "benchmarks" / "teachers"

GROUPS = {group.name: group for group in REFERENCE_GROUPS}
# A small set for the fast tests: 4 random episodes instead of 10, one of each other group.
FEW = (
    dataclasses.replace(GROUPS["random"], min_episodes=4),
    GROUPS["tip_vertical style"],
    GROUPS["side_press style"],
    GROUPS["tips tilt 45"],
    GROUPS["hover"],
)


@pytest.fixture(scope="module")
def few() -> dict[ReferenceGroup, list[EpisodeRecord]]:
    return run_references(FEW, episodes=1, seed=0, show_progress=False)


class Constant(Teacher):
    name = "constant"
    description = "every episode is a 5"

    def score(self, episode: EpisodeRecord) -> float:
        return 5.0


class Broken(Teacher):
    name = "broken"
    description = "raises on pressed episodes, gives 11 otherwise"

    def score(self, episode: EpisodeRecord) -> float:
        if episode.success:
            raise ZeroDivisionError("no press expected")
        return 11.0


class NeverPleased(Teacher):
    name = "never_pleased"
    description = "full marks, never satisfied"

    def score(self, episode: EpisodeRecord) -> float:
        return 10.0

    def satisfied(self, episode: EpisodeRecord) -> bool:
        return False


def test_tip_vertical_ranks_its_own_style_first(few: dict) -> None:
    results = score_references(load_teacher("tip_vertical"), few)
    rank_of = ranks(results)
    assert rank_of["tip_vertical style"] == 1 and rank_of["side_press style"] == len(FEW)
    table = check_table(results).splitlines()
    assert table[0].split()[:7] == ["group", "min", "median", "max", "full", "10", "satisfied"]
    style_row = next(line for line in table if line.startswith("tip_vertical style"))
    assert "10.00" in style_row and style_row.count("1/1") == 2
    random_row = next(line for line in table if line.startswith("random"))
    assert "0/4" in random_row
    assert rank_order(results).startswith("tip_vertical style > ")


def test_the_readme_example_ranks_its_45_degree_press_first(few: dict, tmp_path: Path) -> None:
    results = score_references(_example_teacher(tmp_path), few)
    assert ranks(results)["tips tilt 45"] == 1
    tilted = next(r for r in results if r.group.name == "tips tilt 45")
    assert tilted.full_marks == tilted.satisfied == 1


def test_a_flat_teacher_is_warned_about_its_random_episodes(few: dict) -> None:
    warnings = check_warnings(score_references(Constant(), few))
    assert any("random episodes barely vary: 100% of their pairs" in w for w in warnings)
    assert not any("satisfied() is true for no" in w for w in warnings)  # default: success


def test_a_broken_teacher_is_reported_by_name_and_group_not_raised(few: dict) -> None:
    results = score_references(Broken(), few)
    warnings = check_warnings(results)
    raised = next(w for w in warnings if "ZeroDivisionError" in w)
    assert "'broken'" in raised and "'tip_vertical style'" in raised
    bad = next(w for w in warnings if "random" in w and "11.0" in w)
    assert "and 3 more in this group" in bad
    assert all(not r.scores for r in results)
    assert "-" in check_table(results).splitlines()[1].split()
    assert ranks(results) == {} and rank_order(results) == ""


def test_saturation_and_an_unreachable_satisfied_are_warned(few: dict) -> None:
    warnings = check_warnings(score_references(NeverPleased(), few))
    assert any(w.startswith(f"{len(FEW)} groups score a full 10 at the median") for w in warnings)
    assert any(w.startswith("full marks without the style: random") for w in warnings)
    assert any(w.startswith("satisfied() is true for no reference episode") for w in warnings)


class PressFloor(Teacher):
    name = "press_floor"
    description = "any press a 10, anything else a 1"

    def score(self, episode: EpisodeRecord) -> float:
        return 10.0 if episode.success else 1.0


def test_only_a_style_without_late_and_brief_presses_gets_them() -> None:
    named = ["tips tilt 60", "tips tilt 45"]
    late, brief = style_variants(REFERENCE_GROUPS, named)  # the best-scoring style group only
    assert (late.name, brief.name) == ("late tips tilt 60", "brief tips tilt 60")
    assert late.variant_of == brief.variant_of == "tips tilt 60"
    # tip_vertical's press has its late and brief groups already, and a variant gets none.
    assert style_variants(REFERENCE_GROUPS, ["tips tilt 60", "tip_vertical style"]) == ()
    assert style_variants(REFERENCE_GROUPS, ["late tip press"]) == ()
    assert style_variants(REFERENCE_GROUPS, []) == ()


def test_a_plugin_style_is_checked_against_its_own_late_press() -> None:
    """TiltedTip60 pays its press per step held too: a tilt-60 press begun late still
    satisfies it but scores below a tilt-45 press that never does (measured: 1.89 and 5.23)."""
    teacher = load_teacher(f"{BENCHMARK_TEACHERS / 'tilted_tip_60.py'}:TiltedTip60")
    groups = [GROUPS[name] for name in ("tips tilt 60", "tips tilt 45", "hover")]
    by_group, results = check_references(teacher, groups, episodes=1, seed=0, show_progress=False)
    names = [r.group.name for r in results]
    assert names == [*(g.name for g in groups), "late tips tilt 60", "brief tips tilt 60"]
    assert [g.name for g in by_group] == names
    late = results[3]
    assert late.satisfied == 1 and late.median < results[1].median
    warning = next(w for w in check_warnings(results) if "near misses" in w)
    assert "late tips tilt 60 (" in warning and "<= tips tilt 45 (" in warning


def test_a_style_scored_below_a_near_miss_is_warned_about() -> None:
    """tip_vertical pays its press per step held, so a press begun late scores below a hover
    held all episode (measured: 2.86 against 3.79); a teacher that gives any press a 10 is
    not warned."""
    groups = [GROUPS[name] for name in ("late tip press", "brief tip press", "hover")]
    by_group = run_references(groups, episodes=1, seed=0, show_progress=False)
    warning = next(
        w
        for w in check_warnings(score_references(load_teacher("tip_vertical"), by_group))
        if w.startswith("the style does not outscore near misses")
    )
    assert "late tip press (" in warning and "1/1 satisfied) <= hover (3.7" in warning
    assert "brief tip press" not in warning  # 4.0 clears the hover by more than the band
    assert not any(
        "near misses" in w for w in check_warnings(score_references(PressFloor(), by_group))
    )


def test_the_check_is_deterministic_by_seed() -> None:
    group = dataclasses.replace(GROUPS["random"], min_episodes=2)
    teacher = load_teacher("tip_vertical")
    first, again = (
        score_references(teacher, run_references([group], 1, seed=3, show_progress=False))
        for _ in range(2)
    )
    assert first[0].scores == again[0].scores and len(set(first[0].scores)) == 2


def test_the_command_prints_the_table_and_exits_2_for_a_teacher_that_does_not_load(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(reference_episodes, "REFERENCE_GROUPS", (GROUPS["hover"],))
    assert main(["check-teacher", "tip_vertical", "--episodes", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "teacher 'tip_vertical'" in out and "rank order by median score: hover" in out
    assert "satisfied() is true for no reference episode" in out
    assert main(["check-teacher", "no_such_teacher"]) == 2
    assert "no_such_teacher" in capsys.readouterr().err
    assert main(["check-teacher", "tip_vertical", "--episodes", "0"]) == 2
    assert "--episodes must be at least 1, got 0" in capsys.readouterr().err


@pytest.mark.slow
def test_the_built_in_and_readme_teachers_pass_the_full_check_but_for_saturation(
    tmp_path: Path,
) -> None:
    """The whole default set (~43 episodes): each teacher ranks its style first, and none has
    flat random scores or a problem."""
    by_group = run_references(REFERENCE_GROUPS, episodes=3, seed=0, show_progress=False)
    for teacher, style in (
        (load_teacher("tip_vertical"), "tip_vertical style"),
        (load_teacher("side_press"), "side_press style"),
        (_example_teacher(tmp_path), "tips tilt 45"),
    ):
        results = score_references(teacher, by_group)
        assert ranks(results)[style] == 1, teacher.name
        warnings = check_warnings(results)
        assert not any("random episodes barely vary" in w for w in warnings), teacher.name
        assert not any(r.problems for r in results) and any(r.satisfied for r in results)
