"""`--teacher human`: you score each round's episodes on a local web page; training waits.

At the first scoring round the teacher starts the page's server (127.0.0.1 by default; see
options.py) and prints its address; at each round it renders the round's videos in worker
processes, picks each episode's 4 scored references, opens the round on the page and waits
until every episode of it has an answer. The page's server commits each answer to SQLite as
it is given, so a kill loses none and `train --resume RUN` asks only about the rest.
"""

from __future__ import annotations

import atexit
import json
import os
import sys
import threading
import time
import webbrowser
from pathlib import Path

import numpy as np
from tqdm import tqdm

from custom_behaviors.episode import EpisodeRecord
from custom_behaviors.human.options import PAGE
from custom_behaviors.human.references import references_for
from custom_behaviors.human.render import check_video_support
from custom_behaviors.human.server import PageServer
from custom_behaviors.human.state import OpenRound, PageState
from custom_behaviors.human.workers import Renderer
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.teacher import ScoringRound, Teacher
from custom_behaviors.training.run_directory import RunDirectory

EVAL_VIDEOS = 2  # evaluation episodes shown on the page, the first of each evaluation


def _say(message: str) -> None:
    tqdm.write(message, file=sys.stderr)  # above the progress bar, not through it


def has_display() -> bool:
    """A browser can open here: a display, and not a CI run."""
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    return bool(display) and not os.environ.get("CI")


class HumanTeacher(Teacher):
    name = "human"
    description = "you: score episodes 0-10 on a local web page, each beside 4 scored references"
    interactive = True
    answers_again = True  # the page shows a round asked again with each episode's first answer

    def __init__(self) -> None:
        self._page: PageState | None = None
        self._server: PageServer | None = None
        self._db: ScoringBuffer | None = None  # the training thread's own connection
        self._labels: tuple[str, ...] = ()
        self._evaluation: list[np.ndarray] = []  # the evaluation being judged, its first states
        self._evaluations = 0
        self._eval_offset = 0  # evaluations a killed process drew videos of (RUN/videos/eval_N_K)
        self._judging = False  # between an evaluation's `score` calls and its `satisfied` calls

    def score(self, episode: EpisodeRecord) -> None:
        """A person is not asked about evaluation episodes (eval leaves this teacher out): no
        score, so evaluation reads task success. The first ones become the page's videos."""
        if not self._judging:  # evaluation asks `score` of each episode, then `satisfied`
            self._judging, self._evaluation = True, []
            self._evaluations += 1
        if len(self._evaluation) < EVAL_VIDEOS:
            self._evaluation.append(episode.observations)
            self._render_evaluation()
        return None

    def satisfied(self, episode: EpisodeRecord) -> bool:
        self._judging = False
        return episode.success

    def _render_evaluation(self) -> None:
        if self._page is None:
            return  # before the first round there is no page yet
        for k, states in enumerate(self._evaluation):
            name = f"eval_{self._eval_offset + self._evaluations}_{k}"
            self._page.renderer.submit(name, states)
            if name not in self._page.eval_videos:
                self._page.eval_videos = [*self._page.eval_videos, name][-EVAL_VIDEOS:]

    def _start(self, buffer_path: Path) -> PageState:
        check_video_support()
        run_dir = buffer_path.parent
        config = RunDirectory(run_dir).config()
        renderer = Renderer(run_dir / "videos", config.robot, config.task)
        drawn = [int(p.stem.split("_")[1]) for p in renderer.folder.glob("eval_*_*.mp4")]
        self._eval_offset = max(drawn, default=0)
        page = PageState(run_dir, self.name, renderer, PAGE.host)
        from custom_behaviors.env import RobotTaskEnv

        env = RobotTaskEnv(robot=config.robot, task=config.task)
        self._labels = tuple(env.observation_labels)
        env.close()
        self._server = PageServer(page, PAGE)
        self._server.start()
        atexit.register(self.close)
        self._db = ScoringBuffer(buffer_path)
        self._page = page
        # For scripts that drive the page (tests, benchmarks/human_page.py); the token too.
        (run_dir / "page.json").write_text(json.dumps({"url": self._server.url}))
        exposed = " (exposed: anyone with the token can score)" if PAGE.exposed else ""
        _say(f"scoring page: {self._server.url}{exposed}")
        if PAGE.open_browser and has_display():
            threading.Thread(target=webbrowser.open, args=(self._server.url,), daemon=True).start()
        self._render_evaluation()
        return page

    def score_round(self, scoring: ScoringRound) -> None:
        """Render, pick references, open the round on the page, and wait for its answers."""
        page = self._page or self._start(scoring.buffer_path)
        assert self._db is not None and self._server is not None
        opened = time.perf_counter()
        names = [f"traj_{episode.trajectory_id}" for episode in scoring.episodes]
        # What rendering makes the person wait: seconds from the round's start to its first
        # video and to its last, filled in as the workers finish (shown live on the page).
        wait: dict[str, float | int | None] = {
            "round": scoring.number,
            "again": scoring.again,  # a round asked again shares its number with the first ask
            "episodes": len(names),
            "first_video_s": None,
            "all_videos_s": None,
        }
        done_names: set[str] = set()

        def rendered(name: str, seconds: float) -> None:
            done_names.add(name)
            if wait["first_video_s"] is None:
                wait["first_video_s"] = round(seconds, 2)
            if len(done_names) == len(names):
                wait["all_videos_s"] = round(seconds, 2)

        page.render_waits.append(wait)
        for episode, name in zip(scoring.episodes, names):
            page.renderer.submit(name, episode.states, rendered)
        scored = self._db.scored()
        references = references_for(
            [(e.trajectory_id, e.states, e.actions) for e in scoring.episodes],
            scored,
            self._labels,
            scoring.predicted_return,
        )
        for ref in (ref for refs in references for ref in refs):  # drawn before, unless lost
            if not page.renderer.ready(f"traj_{ref.trajectory_id}"):
                states = self._db.trajectory(ref.trajectory_id).states
                page.renderer.submit(f"traj_{ref.trajectory_id}", states)
        page.open_round(
            OpenRound(
                number=scoring.number,
                trajectory_ids=[e.trajectory_id for e in scoring.episodes],
                episode_index={e.trajectory_id: e.episode_index for e in scoring.episodes},
                references={e.trajectory_id: r for e, r in zip(scoring.episodes, references)},
                switch_to_stage2=scoring.switch_to_stage2,
                again=scoring.again,
                answers_before={
                    e.trajectory_id: len(self._db.history(e.trajectory_id))
                    for e in scoring.episodes
                },
            )
        )
        done = page.round_done()
        if not scoring.again and all(self._db.history(e.trajectory_id) for e in scoring.episodes):
            done.set()  # answered before a restart, between storing and asking
        one = len(scoring.episodes) == 1
        surprised = "its score surprised" if one else "their scores surprised"
        what = f"to look at again ({surprised})" if scoring.again else "to score"
        _say(
            f"scoring round {scoring.number}: {len(scoring.episodes)} "
            f"episode{'' if one else 's'} {what} at "
            f"{self._server.url} - training waits"
        )
        while not done.wait(timeout=0.5):  # short waits, so Ctrl-C lands
            pass
        wait["round_s"] = round(time.perf_counter() - opened, 2)
        RunDirectory(page.run_dir).log("page_round", **wait)  # None: not drawn by then
        ready = ", ".join(
            f"{what} video after {wait[key]} s"
            for what, key in (("first", "first_video_s"), ("last", "all_videos_s"))
            if wait[key] is not None
        )
        ready = ready or "no video drawn yet"
        _say(f"scoring round {scoring.number} scored in {wait['round_s']:.1f} s ({ready})")

    def close(self) -> None:
        """Stop the page's server and its render workers (at exit; idempotent)."""
        if self._server is not None:
            self._server.stop()
            self._server = None
        if self._page is not None:
            self._page.renderer.close()
        self._db = None  # its thread closes it with the process; SQLite refuses others
