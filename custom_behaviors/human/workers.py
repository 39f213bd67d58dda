"""The render workers: plain subprocesses running render.py's job loop, fed from a queue.

Subprocesses and not multiprocessing: a spawned multiprocessing worker imports the parent's
main module again (for `custom-behaviors train` that is the whole training stack, ~15 s on a
busy 2-core machine before the first frame), and a forked one would copy torch's and the
server's threads. These import only the scene, and end when the training process's pipe
closes, however it ends.
"""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

WORKERS = 2  # the machines here have 2 cores; training waits while a round renders

Done = Callable[[str, float], None]


class Renderer:
    """Draws videos into one folder; `submit` returns at once.

    `done(name, seconds)` is called (from a worker's thread) when a video is written, with the
    seconds from `submit` to the file being there: the wait a person sees.
    """

    def __init__(self, folder: Path, robot: str, task: str) -> None:
        self.folder = Path(folder)
        self.jobs_folder = self.folder / ".jobs"
        self.jobs_folder.mkdir(parents=True, exist_ok=True)
        self._jobs: queue.Queue[tuple[str, float, Done | None] | None] = queue.Queue()
        self._pending: set[str] = set()
        self._errors: dict[str, str] = {}
        self._lock = threading.Lock()
        command = [sys.executable, "-m", "custom_behaviors.human.render", robot, task]
        self._workers = [
            subprocess.Popen(
                command,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
                bufsize=1,
                env={**os.environ, "OMP_NUM_THREADS": "1"},
            )
            for _ in range(WORKERS)
        ]
        for worker in self._workers:
            threading.Thread(target=self._feed, args=(worker,), daemon=True).start()

    def path(self, name: str) -> Path:
        return self.folder / f"{name}.mp4"

    def ready(self, name: str) -> bool:
        return self.path(name).is_file()

    def error(self, name: str) -> str | None:
        """Why the video `name` could not be drawn, if it failed."""
        return self._errors.get(name)

    def submit(self, name: str, states: np.ndarray, done: Done | None = None) -> None:
        """Draw `states` to FOLDER/NAME.mp4 unless it is there or already on its way."""
        if self.ready(name):
            if done is not None:
                done(name, 0.0)  # drawn before (e.g. before a restart): no wait
            return
        with self._lock:
            if name in self._pending:
                return
            self._pending.add(name)
        np.save(self.jobs_folder / f"{name}.npy", np.asarray(states))
        self._jobs.put((name, time.perf_counter(), done))

    def _feed(self, worker: subprocess.Popen[str]) -> None:
        assert worker.stdin is not None and worker.stdout is not None
        started = json.loads(worker.stdout.readline() or '{"error": "the worker exited"}')
        while (job := self._jobs.get()) is not None:
            name, asked, done = job
            if "error" in started:
                reply = {"error": f"the render worker could not start: {started['error']}"}
            else:
                states = self.jobs_folder / f"{name}.npy"
                line = json.dumps(
                    {"name": name, "states": str(states), "out": str(self.path(name))}
                )
                try:
                    worker.stdin.write(line + "\n")
                    reply = json.loads(worker.stdout.readline() or '{"error": "worker exited"}')
                except (OSError, ValueError) as failure:
                    reply = {"error": f"the render worker failed: {failure}"}
            with self._lock:
                self._pending.discard(name)
            if "error" in reply:
                self._errors[name] = reply["error"]
            elif done is not None:
                done(name, time.perf_counter() - asked)

    def close(self) -> None:
        """Stop the workers once the videos asked for are drawn (they end on end of input)."""
        for _ in self._workers:
            self._jobs.put(None)
        for worker in self._workers:
            if worker.stdin is not None:
                try:
                    worker.stdin.close()
                except OSError:
                    pass
