"""The "Write your own teacher" example runs as written: loaded by path, it scores episodes.

The section lives in README.md once pasted there (heading "## Write your own teacher"), and in
docs/write_your_own_teacher.md until then.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from custom_behaviors.env import RobotTaskEnv
from custom_behaviors.reference_episodes import fingertip_press, run_episode, side_press, tip_press
from custom_behaviors.teacher import ScriptedTeacher, Teacher, load_teacher
from tests.episode_factory import STEPS, random_wander_episode, tip_press_episode

ROOT = Path(__file__).resolve().parents[1]
HEADING = "## Write your own teacher"


def _section() -> str:
    """The section's text, from README.md if it has the heading, else from docs/."""
    readme = ROOT / "README.md"
    text = readme.read_text() if readme.is_file() else ""
    if HEADING not in text:
        text = (ROOT / "docs" / "write_your_own_teacher.md").read_text()
    start = text.index(HEADING) + len(HEADING)
    following = re.search(r"^## ", text[start:], flags=re.MULTILINE)
    return text[start : start + following.start()] if following else text[start:]


def _python_block(section: str) -> str:
    blocks = re.findall(r"^```python\n(.*?)^```", section, flags=re.MULTILINE | re.DOTALL)
    assert len(blocks) == 1, f"expected one python block in the section, found {len(blocks)}"
    return blocks[0]


def _example_teacher(folder: Path) -> Teacher:
    """The section's teacher, written to `folder`/my_teacher.py and loaded by path."""
    section = _section()
    code = _python_block(section)
    classes = re.findall(r"^class (\w+)\((?:Scripted)?Teacher\):", code, flags=re.MULTILINE)
    assert len(classes) == 1, f"expected one teacher class in the example, found {classes}"
    class_name = classes[0]
    assert f"my_teacher.py:{class_name}" in section, (
        "the usage line should name the example's class"
    )

    path = folder / "my_teacher.py"
    path.write_text(code)
    teacher = load_teacher(f"{path}:{class_name}")
    assert isinstance(teacher, Teacher)
    return teacher


def test_the_example_teacher_loads_by_path_and_scores_episodes(tmp_path: Path) -> None:
    teacher = _example_teacher(tmp_path)

    rng = np.random.default_rng(0)
    pressed = tip_press_episode(rng, tilt_deg=45.0)
    wander = random_wander_episode(rng)
    pressed_score, wander_score = teacher.score(pressed), teacher.score(wander)
    assert isinstance(pressed_score, float) and 0.0 <= wander_score < pressed_score <= 10.0
    if isinstance(teacher, ScriptedTeacher):
        assert teacher.intent(pressed).shape == (STEPS,)


def test_scripted_presses_at_the_examples_own_tilt_satisfy_it(
    tmp_path: Path, env: RobotTaskEnv
) -> None:
    """In the env, presses with the fingertips at 45 degrees (its target) score high and satisfy
    it; vertical presses and side presses do not."""
    teacher = _example_teacher(tmp_path)
    for seed in (0, 1):
        target = run_episode(env, fingertip_press(45.0), seed)
        assert teacher.score(target) >= 9.0 and teacher.satisfied(target)
        for other in (tip_press, side_press):
            episode = run_episode(env, other, seed)
            assert teacher.score(episode) <= 2.0 and not teacher.satisfied(episode)
