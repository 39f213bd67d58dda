"""One process at a time on a run directory.

An advisory `flock` on RUN/.lock, held for the life of the training process. The kernel drops
it when the process ends however it ends (a `kill -9` too), so a dead run never leaves its
directory stuck; the file keeps the holder's PID only to name it in the refusal.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from custom_behaviors.errors import UserError

LOCK_FILE = ".lock"


class RunLock:
    """Take with `RunLock.acquire(run_path)`; `release()` (or process exit) gives it back."""

    def __init__(self, path: Path, descriptor: int) -> None:
        self.path, self._descriptor = path, descriptor

    @classmethod
    def acquire(cls, run_path: Path) -> RunLock:
        path = Path(run_path) / LOCK_FILE
        descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(descriptor, 64, 0).decode(errors="replace").strip() or "unknown"
            os.close(descriptor)
            raise UserError(
                f"{run_path} is in use by another training process (pid {holder}); wait for it "
                f"to end or stop it (kill {holder}), then resume"
            ) from None
        os.ftruncate(descriptor, 0)
        os.pwrite(descriptor, f"{os.getpid()}\n".encode(), 0)
        return cls(path, descriptor)

    def release(self) -> None:
        if self._descriptor >= 0:
            os.close(self._descriptor)  # closing the descriptor drops the flock
            self._descriptor = -1
