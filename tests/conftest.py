"""Shared fixtures: one env per test module (building the scene costs ~0.5 s)."""

from __future__ import annotations

import pytest

from custom_behaviors.env import RobotTaskEnv


@pytest.fixture(scope="module")
def env() -> RobotTaskEnv:
    environment = RobotTaskEnv()
    yield environment
    environment.close()
