"""The built wheel installs nothing under a generic top-level name, and leaves no package out."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# Where each installed package's source lives in the repository.
SOURCE_FOLDERS = {
    "custom_behaviors": ROOT / "custom_behaviors",
    "custom_behaviors/robots": ROOT / "robots",
    "custom_behaviors/tasks": ROOT / "tasks",
    "custom_behaviors/teachers": ROOT / "teachers",
}


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    out = tmp_path_factory.mktemp("wheel")
    # A copy of the sources: setuptools packs whatever an earlier build left in build/lib.
    source = tmp_path_factory.mktemp("source") / "custom-behaviors"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "runs", "*.egg-info", "__pycache__", ".pytest_cache"
        ),
    )
    # No build isolation: the venv's setuptools builds it, so the test needs no network.
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--wheel-dir",
            str(out),
            str(source),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    (wheel,) = out.glob("custom_behaviors-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        return archive.namelist()


@pytest.mark.slow
def test_wheel_top_level_names_are_only_the_projects(wheel_names: list[str]) -> None:
    top_level = {
        name.split("/")[0] for name in wheel_names if not name.split("/")[0].endswith(".dist-info")
    }
    assert top_level == {"custom_behaviors"}
    for generic in ("robots", "tasks", "teachers", "tests", "benchmarks", "docs"):
        assert generic not in top_level


@pytest.mark.slow
def test_wheel_holds_every_package_in_the_tree(wheel_names: list[str]) -> None:
    expected = set()
    for installed, folder in SOURCE_FOLDERS.items():
        for init in folder.rglob("__init__.py"):
            relative = init.parent.relative_to(folder).as_posix()
            expected.add(installed if relative == "." else f"{installed}/{relative}")
    packaged = {name.rsplit("/", 1)[0] for name in wheel_names if name.endswith("/__init__.py")}
    assert expected <= packaged, (
        f"packages missing from pyproject's list: {sorted(expected - packaged)}"
    )
