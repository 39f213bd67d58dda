"""Failures that lose nothing: a teacher that raises, a full disk, and two processes on one run."""

from __future__ import annotations

import errno
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.training import trainer as trainer_module
from custom_behaviors.training.run_lock import RunLock
from tests.test_training import TINY

FRAGILE = """
from custom_behaviors.teacher import Teacher

CALLS = []


class Fragile(Teacher):
    name = "fragile"
    description = "breaks on its third score"

    def score(self, episode):
        CALLS.append(1)
        if BROKEN and len(CALLS) == 3:
            raise ZeroDivisionError("division by zero in my teacher")
        return float(len(CALLS) % 10)
"""


def _unanswered(db: sqlite3.Connection) -> list[int]:
    query = "SELECT id FROM trajectories WHERE id NOT IN (SELECT trajectory_id FROM score_events)"
    return [row[0] for row in db.execute(query + " ORDER BY id")]


def _scores(run_dir: Path) -> list[float]:
    with sqlite3.connect(run_dir / "scores.sqlite") as db:
        return [row[0] for row in db.execute("SELECT score FROM score_events ORDER BY seq")]


@pytest.mark.slow
def test_a_full_disk_is_a_message_keeps_the_last_checkpoint_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run_dir = tmp_path / "run"
    save = trainer_module.save_replay_buffer
    calls = []

    def full_on_the_second(buffer: object, path: Path) -> None:
        calls.append(path)
        if len(calls) == 2:
            path.write_bytes(b"half a buffer")
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        save(buffer, path)

    monkeypatch.setattr(trainer_module, "save_replay_buffer", full_on_the_second)
    assert main(["train", "--teacher", "side_press", "--run-dir", str(run_dir), *TINY]) == 2
    err = capsys.readouterr().err
    assert "the disk is full" in err and "No space left on device" in err
    assert f"custom-behaviors train --resume {run_dir}" in err and "Traceback" not in err
    assert not (run_dir / "checkpoint.partial").exists()  # the half-written one is gone
    state = (run_dir / "checkpoint" / "state.json").read_text()
    assert '"env_steps": 600' in state  # the first checkpoint, whole
    scored = _scores(run_dir)
    assert len(scored) == 5  # the round at 1000 steps, after the last checkpoint, is kept too

    monkeypatch.setattr(trainer_module, "save_replay_buffer", save)  # space freed
    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    assert _scores(run_dir)[:5] == scored


@pytest.mark.slow
def test_a_raising_teacher_is_a_message_keeps_its_scores_and_resumes_once_fixed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plugin = tmp_path / "fragile.py"
    plugin.write_text("BROKEN = True\n" + FRAGILE)
    run_dir = tmp_path / "run"
    args = [*TINY]
    # The first round, at 1000, fails; the checkpoint written then resumes into the next, at 2000.
    args[args.index("--total-steps") + 1] = "2000"
    args[args.index("--eval-every") + 1] = "2000"  # no evaluation scores before the first round
    assert main(["train", "--teacher", f"{plugin}:Fragile", "--run-dir", str(run_dir), *args]) == 2
    err = capsys.readouterr().err
    assert "teacher 'fragile' raised while scoring episode" in err
    assert "ZeroDivisionError: division by zero in my teacher" in err and "Traceback" not in err
    assert _scores(run_dir) == [1.0, 2.0]  # both scores given before the failure are kept
    assert (run_dir / "checkpoint" / "state.json").is_file()

    with sqlite3.connect(run_dir / "scores.sqlite") as db:
        unanswered = _unanswered(db)
    assert len(unanswered) == 3  # the episode it raised on and the two after it

    plugin.write_text("BROKEN = False\n" + FRAGILE)
    assert main(["train", "--resume", str(run_dir), "--quiet"]) == 0
    scores = _scores(run_dir)
    # The round is finished first (the fixed teacher's calls count from 1 again), then the next.
    assert scores[:5] == [1.0, 2.0, 1.0, 2.0, 3.0] and len(scores) == 10
    with sqlite3.connect(run_dir / "scores.sqlite") as db:
        assert _unanswered(db) == []
        first_asked = db.execute(
            "SELECT trajectory_id FROM score_events ORDER BY seq LIMIT 3 OFFSET 2"
        ).fetchall()
    assert [row[0] for row in first_asked] == unanswered


def test_a_second_process_on_a_run_is_refused_naming_the_holder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run_dir = tmp_path / "run"
    assert (
        main(
            [
                "train",
                "--teacher",
                "side_press",
                "--run-dir",
                str(run_dir),
                "--total-steps",
                "1",
                "--warmup-steps",
                "1",
                "--eval-episodes",
                "1",
                "--record-every",
                "0",
                "--quiet",
            ]
        )
        == 0
    )
    capsys.readouterr()
    holder = RunLock.acquire(run_dir)
    try:
        assert main(["train", "--resume", str(run_dir), "--total-steps", "2", "--quiet"]) == 2
        assert (
            f"is in use by another training process (pid {os.getpid()})" in capsys.readouterr().err
        )
        with pytest.raises(UserError, match="in use"):
            RunLock.acquire(run_dir)
    finally:
        holder.release()
    RunLock.acquire(run_dir).release()  # free again once released


def test_a_killed_holder_leaves_no_stuck_lock(tmp_path: Path) -> None:
    code = (
        f"from custom_behaviors.training.run_lock import RunLock; import time; "
        f"RunLock.acquire({str(tmp_path)!r}); print('held', flush=True); time.sleep(60)"
    )
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(UserError, match=f"pid {child.pid}"):
            RunLock.acquire(tmp_path)
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    deadline = time.time() + 5
    while True:  # the kernel drops the flock with the process
        try:
            RunLock.acquire(tmp_path).release()
            break
        except UserError:
            assert time.time() < deadline
            time.sleep(0.05)


def test_a_reader_that_stops_reading_is_no_traceback() -> None:
    """`custom-behaviors teachers | head -0`: the pipe is closed before the listing is written."""
    command = [
        sys.executable,
        "-c",
        "import sys; from custom_behaviors.cli import main; sys.exit(main(['teachers']))",
    ]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()  # before Python has even started: every write meets a closed pipe
    stderr = process.stderr.read().decode()
    assert process.wait(timeout=60) == 141
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr
