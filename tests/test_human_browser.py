"""The scoring page in a real browser (Debian's headless Chromium, driven by Playwright) on a
real tiny training run with `--teacher human`: keys, slider, skip, undo, double submit, refresh,
bad values, revision, a kill mid-round and `--resume`, then the SQLite file.

UPDATE_DOCS=1 also saves the page's screenshot to docs/scoring_page.png.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.training.run_directory import RunDirectory

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
ROOT = Path(__file__).resolve().parents[1]
# Rounds of 5 at 500 and 1000 env steps (the first inside the random warm-up), one evaluation
# at 600 so the second round shows its videos and a learning curve; a checkpoint at 600.
RUN = [
    *("--total-steps", "1000", "--warmup-steps", "300", "--eval-every", "600"),
    *("--eval-episodes", "2", "--checkpoint-every", "600", "--batch-size", "32"),
    *("--net-width", "32", "--reward-updates", "5", "--record-every", "0"),
    *("--stage1-scores", "5", "--stage1-every", "5", "--stage2-switch", "10", "--threads", "1"),
    *("--quiet", "--port", "0", "--no-browser"),
]

playwright = pytest.importorskip("playwright.sync_api")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.is_file(), reason="needs Debian's chromium (.ci/run)"),
]


def _train(*args: str) -> subprocess.Popen[str]:
    env = {**os.environ, "CI": "1"}  # never a browser window of its own
    return subprocess.Popen(
        [sys.executable, "-m", "custom_behaviors.cli", "train", *args],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _page_url(run_dir: Path, process: subprocess.Popen[str], timeout: float = 120.0) -> str:
    deadline = time.monotonic() + timeout
    while not (run_dir / "page.json").is_file():
        assert process.poll() is None, process.stdout.read() if process.stdout else ""
        assert time.monotonic() < deadline, "the page did not start"
        time.sleep(0.2)
    return json.loads((run_dir / "page.json").read_text())["url"]


def _episode(page) -> int:
    """The trajectory id the page is asking about now (waits for the next one)."""
    caption = page.locator("#current-caption[data-trajectory-id]")
    caption.wait_for(timeout=120_000)
    return int(caption.get_attribute("data-trajectory-id"))


def _next(page, previous: int) -> int:
    page.wait_for_function(
        f"document.getElementById('current-caption').dataset.trajectoryId !== '{previous}'",
        timeout=30_000,
    )
    return _episode(page)


def _message(page, text: str) -> None:
    page.wait_for_function(
        f"document.getElementById('message').textContent.includes({json.dumps(text)})",
        timeout=10_000,
    )


def test_a_person_teaches_through_the_page(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    process = _train("--teacher", "human", "--run-dir", str(run_dir), *RUN)
    try:
        with playwright.sync_playwright() as driver:
            browser = driver.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(_page_url(run_dir, process))
            page.wait_for_selector("text=Round 1: episode 1 of 5", timeout=120_000)
            first = _episode(page)
            page.keyboard.press("7")
            page.keyboard.press("h")
            page.keyboard.press("Enter")  # by keys: 7.5
            second = _next(page, first)
            page.locator("#slider").fill("3")
            assert page.locator("#value").text_content() == "3.0"
            page.click("#submit")  # by the slider: 3
            third = _next(page, second)
            page.click("#skip")
            fourth = _next(page, third)
            page.keyboard.press("u")  # undo: the skip reopened, answered again as a revision
            page.wait_for_selector(f"#current-caption[data-trajectory-id='{third}']")
            page.keyboard.press("4")
            page.keyboard.press("Enter")
            assert _next(page, third) == fourth
            page.keyboard.press("6")
            page.dblclick("#submit")  # a double click sends once
            fifth = _next(page, fourth)
            replies = page.evaluate(
                f"Promise.all([1, 2].map(() => api('/api/score', "
                f"{{round: 1, trajectory_id: {fourth}, score: 6}})))"
            )
            assert [r["data"].get("stored") for r in replies] == [False, False]
            page.reload()  # a refresh mid-round loses nothing
            assert _episode(page) == fifth
            page.wait_for_selector("text=Round 1: episode 5 of 5")
            for body, refusal in (
                (f"{{round: 1, trajectory_id: {fifth}, score: 11}}", "got 11"),
                (f"{{round: 1, trajectory_id: {fifth}, score: 'abc'}}", "got 'abc'"),
                (f"{{round: 1, trajectory_id: {fifth}, score: NaN}}", "got None"),
                ("{round: 1, trajectory_id: 999, score: 5}", "no episode with id 999"),
                (f"{{round: 0, trajectory_id: {fifth}, score: 5}}", "round 0 is over"),
            ):
                page.evaluate(f"send('/api/score', {body})")
                _message(page, refusal)
                assert "error" in page.locator("#message").get_attribute("class")
            page.keyboard.press("t")
            page.keyboard.press("Enter")  # 10: the round is answered, training goes on
            row = page.locator(f"#scored tr[data-trajectory-id='{first}']")
            row.locator("input").click()
            page.keyboard.type("abc")  # a number field takes no letters: it sends no number
            row.locator("button").click()
            _message(page, "refused")
            row.locator("input").fill("2.5")
            row.locator("button").click()  # revise an old score
            _message(page, "scored 2.5")

            page.wait_for_selector("text=Round 2: episode 1 of 5", timeout=180_000)
            page.wait_for_function(  # its video and its 4 references' play
                "[...document.querySelectorAll('.stage video')].length === 5 && "
                "[...document.querySelectorAll('.stage video')].every(v => v.readyState >= 2)",
                timeout=120_000,
            )
            assert page.evaluate("document.getElementById('current-video').videoWidth") == 320
            assert page.locator("#refs figcaption").count() == 4
            assert page.locator("#evals tbody tr").count() >= 1
            assert page.locator("#curve polyline").count() == 2
            assert "9090" in page.locator("#rerun-link").get_attribute("href")
            page.wait_for_function("document.querySelectorAll('#eval-videos video').length == 2")
            if os.environ.get("UPDATE_DOCS") == "1":
                page.screenshot(path=str(ROOT / "docs" / "scoring_page.png"), full_page=True)
            round2 = [_episode(page)]
            page.keyboard.press("5")
            page.keyboard.press("Enter")
            round2.append(_next(page, round2[0]))
            page.keyboard.press("5")
            page.keyboard.press("Enter")
            _next(page, round2[1])
            os.kill(process.pid, signal.SIGKILL)  # the server dies mid-round
            process.wait(timeout=30)
            with ScoringBuffer(run_dir / "scores.sqlite") as buffer:
                left = buffer.unanswered()
            assert len(left) == 3

            (run_dir / "page.json").unlink()
            process = _train("--resume", str(run_dir), "--quiet", "--port", "0", "--no-browser")
            page.goto(_page_url(run_dir, process))
            page.wait_for_selector("text=Round 2: episode 1 of 3", timeout=120_000)
            asked = page.evaluate("state.round.episodes.map(e => e.trajectory_id)")
            assert asked == left  # only the unanswered ones
            while process.poll() is None:  # then whatever rounds the rest of the run asks
                if page.evaluate("!!currentEpisode()"):
                    page.keyboard.press("8")
                    page.keyboard.press("Enter")
                time.sleep(0.3)
            assert process.returncode == 0, process.stdout.read() if process.stdout else ""
            browser.close()
    finally:
        if process.poll() is None:
            process.kill()

    with ScoringBuffer(run_dir / "scores.sqlite") as buffer:
        history = {t: [e.score for e in buffer.history(t)] for t in range(1, len(buffer) + 1)}
        teachers = {e.teacher for t in history for e in buffer.history(t)}
        latest = dict(zip(buffer.scored().ids.tolist(), buffer.scored().scores.tolist()))
    assert history[first] == [7.5, 2.5] and latest[first] == 2.5
    assert history[second] == [3.0]
    assert history[third] == [None, 4.0]  # a skip, then undo and a score
    assert history[fourth] == [6.0]  # the double submits stored once
    assert history[fifth] == [10.0]
    assert [history[t] for t in round2] == [[5.0], [5.0]]
    assert all(history[t] == [8.0] for t in left)  # asked once, after the resume
    assert teachers == {"human"}
    waits = RunDirectory(run_dir).metrics("page_round")  # the killed round 2 logged none
    assert [(row["round"], row["episodes"]) for row in waits][:2] == [(1, 5), (2, 3)]
    assert all(row["first_video_s"] is None or row["first_video_s"] >= 0 for row in waits)


def _history(run_dir: Path, trajectory_id: int) -> list[float | None]:
    with ScoringBuffer(run_dir / "scores.sqlite") as buffer:
        return [event.score for event in buffer.history(trajectory_id)]


def test_a_person_is_asked_again_about_a_surprising_score(tmp_path: Path) -> None:
    """`--recheck-scores on`: a 10 among zeros comes back with its first answer shown; a changed
    answer that disagrees with it comes back once more, and the last answer counts."""
    run_dir = tmp_path / "run"
    process = _train(
        "--teacher", "human", "--run-dir", str(run_dir), "--recheck-scores", "on", *RUN
    )
    notes: list[str] = []
    try:
        with playwright.sync_playwright() as driver:
            browser = driver.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
            page = browser.new_page()
            page.goto(_page_url(run_dir, process))
            page.wait_for_selector("text=Round 1: episode 1 of 5", timeout=120_000)
            episode = _episode(page)
            for _ in range(4):  # round 1: every episode 0
                page.keyboard.press("0")
                page.keyboard.press("Enter")
                episode = _next(page, episode)
            page.keyboard.press("0")
            page.keyboard.press("Enter")
            page.wait_for_selector("text=Round 2: episode 1 of 5", timeout=180_000)
            surprise = _episode(page)
            page.keyboard.press("t")
            page.keyboard.press("Enter")  # 10 among zeros
            episode = _next(page, surprise)
            for k in range(4):
                page.keyboard.press("0")
                page.keyboard.press("Enter")
                if k < 3:
                    episode = _next(page, episode)
            asked = 0
            while process.poll() is None:  # whatever rounds asked again the loop opens
                if not page.evaluate("!!currentEpisode() && state.round.again"):
                    time.sleep(0.2)
                    continue
                key = (
                    "(e => e && `${e.trajectory_id}:${e.earlier_answers.length}`)(currentEpisode())"
                )
                asking = page.evaluate(key)  # this ask of this episode
                shown = int(asking.split(":")[0])
                note = page.locator("#again-note").text_content()
                if shown == surprise:
                    notes.append(note)
                    refs = page.evaluate("currentEpisode().references.map(r => r.trajectory_id)")
                    assert refs and surprise not in refs  # never its own reference
                    assert page.locator("#value").text_content() == ("10.0", "1.0")[asked]
                    page.keyboard.press(("1", "2")[asked])  # changed, then decided
                    asked += 1
                answers = len(_history(run_dir, shown))
                page.keyboard.press("Enter")  # any other surprise: kept as it was
                deadline = time.monotonic() + 30
                while len(_history(run_dir, shown)) == answers:  # stored, even a kept one
                    assert time.monotonic() < deadline, "the answer was not stored"
                    time.sleep(0.1)
                page.wait_for_function(f"{key} !== {json.dumps(asking)}", timeout=30_000)
            output = process.stdout.read() if process.stdout else ""
            assert process.returncode == 0, output
            browser.close()
    finally:
        if process.poll() is None:
            process.kill()
    assert notes[0].startswith("You gave this 10.0, far from what your other scores suggest")
    assert notes[1].startswith("You gave this 10.0, then 1.0: once more, to decide")
    assert _history(run_dir, surprise) == [10.0, 1.0, 2.0]
    waits = RunDirectory(run_dir).metrics("page_round")
    assert [w["again"] for w in waits][:2] == [False, False] and waits[2]["again"]
    with ScoringBuffer(run_dir / "scores.sqlite") as buffer:
        assert buffer.scored().scores[buffer.scored().ids.tolist().index(surprise)] == 2.0
    assert "asked again or revised: 1 of the 10 episodes scored" in output
