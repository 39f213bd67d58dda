"""Shared fixtures: one env per test module (building the scene costs ~0.5 s), one torch thread."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch

from custom_behaviors.env import RobotTaskEnv


@pytest.fixture(scope="module")
def env() -> RobotTaskEnv:
    environment = RobotTaskEnv()
    yield environment
    environment.close()


@pytest.fixture
def one_torch_thread() -> Iterator[None]:
    """One torch thread for the test: small nets on 2 threads crawl when other work holds the
    other core (10-40x measured; benchmarks/README.md, Threads). Results do not depend on it."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
