"""Teachers from outside the project: by file path, by module, and by entry point."""

from __future__ import annotations

import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from custom_behaviors import registry
from custom_behaviors.errors import UserError
from custom_behaviors.teacher import Teacher, load_teacher
from custom_behaviors.teacher_listing import teacher_rows, teacher_table
from tests.episode_factory import random_wander_episode, tip_press_episode

GOOD_TEACHER = textwrap.dedent(
    """
    from custom_behaviors.teacher import Teacher

    class {cls}(Teacher):
        name = "{name}"
        description = "scores 10 if the button was pressed, else 0"

        def __init__(self, pressed_score: float = 10.0) -> None:
            self.pressed_score = pressed_score

        def score(self, episode):
            return self.pressed_score if episode.success else 0.0
    """
)
FAKE_MODULES = ("fake_good_teacher", "fake_broken_teacher", "fake_nameless_teacher", "fake_pkg")


@pytest.fixture
def clean_modules() -> Iterator[None]:
    """Forget the fake plugin modules after each test, so each test imports afresh."""
    yield
    for module in list(sys.modules):
        if module.split(".")[0] in FAKE_MODULES:
            del sys.modules[module]


@pytest.fixture
def installed_plugins(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, clean_modules: None) -> Path:
    """A fake installed distribution registering three teachers by entry point.

    A `*.dist-info` folder with METADATA and entry_points.txt on sys.path is exactly what
    `pip install` leaves behind, so importlib.metadata finds it as an installed package.
    """
    site = tmp_path / "site"
    dist_info = site / "fake_teachers-0.1.dist-info"
    dist_info.mkdir(parents=True)
    (dist_info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: fake-teachers\nVersion: 0.1\n"
    )
    (dist_info / "entry_points.txt").write_text(
        "[custom_behaviors.teachers]\n"
        "good_fake = fake_good_teacher:GoodFake\n"
        "broken_fake = fake_broken_teacher:Broken\n"
        "nameless_fake = fake_nameless_teacher:Nameless\n"
    )
    (site / "fake_good_teacher.py").write_text(
        GOOD_TEACHER.format(cls="GoodFake", name="good_fake")
    )
    (site / "fake_broken_teacher.py").write_text("import a_dependency_that_is_not_installed\n")
    (site / "fake_nameless_teacher.py").write_text(
        "from custom_behaviors.teacher import Teacher\n"
        "class Nameless(Teacher):\n"
        "    description = 'forgot its name'\n"
        "    def score(self, episode):\n"
        "        return 1.0\n"
    )
    monkeypatch.syspath_prepend(str(site))
    return site


def test_a_teacher_in_a_file_loads_by_path(tmp_path: Path, clean_modules: None) -> None:
    plugin = tmp_path / "my_teachers" / "pressed.py"
    plugin.parent.mkdir()
    plugin.write_text(GOOD_TEACHER.format(cls="Pressed", name="pressed"))
    teacher = load_teacher(f"{plugin}:Pressed", pressed_score=8.5)
    assert isinstance(teacher, Teacher) and teacher.name == "pressed"
    rng = np.random.default_rng(0)
    assert teacher.score(tip_press_episode(rng)) == 8.5
    assert teacher.score(random_wander_episode(rng)) == 0.0


def test_a_missing_file_or_class_is_a_user_error(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="no such file"):
        load_teacher(f"{tmp_path / 'absent.py'}:Absent")
    plugin = tmp_path / "pressed.py"
    plugin.write_text(GOOD_TEACHER.format(cls="Pressed", name="pressed"))
    with pytest.raises(UserError, match="'Pressd' is not defined there"):
        load_teacher(f"{plugin}:Pressd")


def test_a_teacher_in_a_package_loads_by_module(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, clean_modules: None
) -> None:
    package = tmp_path / "fake_pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "styles.py").write_text(GOOD_TEACHER.format(cls="Styled", name="styled"))
    monkeypatch.syspath_prepend(str(tmp_path))
    teacher = load_teacher("fake_pkg.styles:Styled")
    assert teacher.name == "styled" and type(teacher).__module__ == "fake_pkg.styles"


def test_an_entry_point_teacher_is_found_by_name_and_only_it_is_imported(
    installed_plugins: Path,
) -> None:
    found = registry.registered("teachers")
    assert {"good_fake", "broken_fake", "nameless_fake", "tip_vertical", "side_press"} <= set(found)
    assert found["good_fake"].distribution == "fake-teachers"
    assert found["good_fake"].target == "fake_good_teacher:GoodFake"
    assert "fake_good_teacher" not in sys.modules  # listing names imports nothing

    teacher = load_teacher("good_fake")
    assert teacher.name == "good_fake"
    assert teacher.score(tip_press_episode(np.random.default_rng(0))) == 10.0
    assert "fake_good_teacher" in sys.modules
    assert "fake_broken_teacher" not in sys.modules and "fake_nameless_teacher" not in sys.modules


def test_an_unknown_name_lists_the_installed_teachers(installed_plugins: Path) -> None:
    with pytest.raises(UserError) as caught:
        load_teacher("tip_verticle")
    message = str(caught.value)
    assert "'tip_verticle'" in message
    for name in ("tip_vertical", "side_press", "good_fake"):
        assert name in message


def test_a_plugin_whose_import_fails_is_named_with_its_cause(installed_plugins: Path) -> None:
    with pytest.raises(UserError) as caught:
        load_teacher("broken_fake")
    message = str(caught.value)
    assert "'broken_fake'" in message and "fake_broken_teacher:Broken" in message
    assert "ModuleNotFoundError" in message and "a_dependency_that_is_not_installed" in message


def test_a_plugin_that_breaks_the_contract_fails_at_load_naming_it(installed_plugins: Path) -> None:
    with pytest.raises(UserError) as caught:
        load_teacher("nameless_fake")
    message = str(caught.value)
    assert "'nameless_fake'" in message and "TypeError" in message and "Nameless" in message


def test_the_listing_shows_every_teacher_and_the_broken_ones_with_their_error(
    installed_plugins: Path,
) -> None:
    rows = {row.name: row for row in teacher_rows()}
    assert rows["tip_vertical"].loaded and "fingertips" in rows["tip_vertical"].description
    assert (
        rows["tip_vertical"].source
        == "custom-behaviors: custom_behaviors.teachers.tip_vertical:TipVertical"
    )
    assert rows["side_press"].loaded and "side" in rows["side_press"].description
    assert (
        rows["good_fake"].loaded
        and rows["good_fake"].source == "fake-teachers: fake_good_teacher:GoodFake"
    )
    assert (
        not rows["broken_fake"].loaded
        and "a_dependency_that_is_not_installed" in rows["broken_fake"].description
    )
    assert not rows["nameless_fake"].loaded and "'name'" in rows["nameless_fake"].description

    table = teacher_table()
    lines = table.splitlines()
    assert lines[0].split() == ["name", "description", "from"]
    assert any(
        line.startswith("good_fake ") and "scores 10 if the button was pressed" in line
        for line in lines
    )
    assert "ModuleNotFoundError" in table
    assert (
        table.index("broken_fake") < table.index("ModuleNotFoundError") < table.index("good_fake")
    )
