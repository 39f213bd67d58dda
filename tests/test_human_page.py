"""The scoring page's rules over HTTP, without a browser: what is stored, once, and what is
refused with a message. The browser tests (test_human_browser.py) go through the page."""

from __future__ import annotations

import json
import socket
import sqlite3
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.human.options import PageOptions
from custom_behaviors.human.server import PageServer, make_app
from custom_behaviors.human.state import OpenRound, PageState
from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.cross_evaluation import evaluate_runs
from custom_behaviors.training.preflight import check_plugins


class NoVideos:
    """A renderer with nothing drawn: the rules do not depend on videos."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def ready(self, name: str) -> bool:
        return False

    def error(self, name: str) -> None:
        return None


@pytest.fixture
def page(tmp_path: Path) -> tuple[TestClient, PageState, list[int]]:
    (tmp_path / "config.json").write_text(json.dumps(TrainConfig().to_dict()))
    with ScoringBuffer(tmp_path / "scores.sqlite") as buffer:
        ids = [
            buffer.add_trajectory(np.zeros((3, 26)), np.zeros((3, 4)), episode_index=10 + i)
            for i in range(3)
        ]
    videos = NoVideos(tmp_path / "videos")
    state = PageState(tmp_path, "human", videos, "127.0.0.1")  # type: ignore[arg-type]
    switched: list[bool] = []
    indices = {ids[0]: 10, ids[1]: 11}
    state.open_round(OpenRound(2, ids[:2], indices, {}, lambda: switched.append(True)))
    state.switched = switched  # type: ignore[attr-defined]
    return TestClient(make_app(state, token=None)), state, ids


def _events(state: PageState, trajectory_id: int) -> list[float | None]:
    with ScoringBuffer(state.run_dir / "scores.sqlite") as buffer:
        return [event.score for event in buffer.history(trajectory_id)]


def test_bad_values_are_refused_with_a_message_and_store_nothing(page) -> None:
    client, state, ids = page
    for value in (11, -0.5, 7.3, "abc", "7", True, None, [5]):
        body = {"round": 2, "trajectory_id": ids[0], "score": value}
        reply = client.post("/api/score", json=body)
        assert reply.status_code == 422, value
        assert "0 to 10 in half points" in reply.json()["error"]
    nan = client.post(
        "/api/score", content=f'{{"round": 2, "trajectory_id": {ids[0]}, "score": NaN}}'
    )
    assert nan.status_code == 422 and "nan" in nan.json()["error"]
    assert client.post("/api/score", content="{not json").status_code == 400
    unknown = client.post("/api/score", json={"round": 2, "trajectory_id": 999, "score": 5})
    assert unknown.status_code == 404 and "no episode with id 999" in unknown.json()["error"]
    other = client.post("/api/score", json={"round": 2, "trajectory_id": ids[2], "score": 5})
    assert other.status_code == 409 and "not in round 2" in other.json()["error"]
    stale = client.post("/api/score", json={"round": 1, "trajectory_id": ids[0], "score": 5})
    assert stale.status_code == 409 and "round 1 is over" in stale.json()["error"]
    assert _events(state, ids[0]) == []


def test_a_full_disk_is_a_message_and_the_answer_can_be_sent_again(
    page, monkeypatch: pytest.MonkeyPatch
) -> None:
    client, state, ids = page
    record = ScoringBuffer.record_score

    def full(*args: object, **kwargs: object) -> None:
        raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(ScoringBuffer, "record_score", full)
    body = {"round": 2, "trajectory_id": ids[0], "score": 7.5}
    reply = client.post("/api/score", json=body)
    assert reply.status_code == 507
    assert "disk is full" in reply.json()["error"] and "send it again" in reply.json()["error"]
    monkeypatch.setattr(ScoringBuffer, "record_score", record)  # space freed
    assert client.post("/api/score", json=body).json() == {"stored": True}
    assert _events(state, ids[0]) == [7.5]


def test_a_double_submit_stores_once_and_a_changed_one_only_by_revising(page) -> None:
    client, state, ids = page
    body = {"round": 2, "trajectory_id": ids[0], "score": 7.5}
    assert client.post("/api/score", json=body).json() == {"stored": True}
    assert client.post("/api/score", json=body).json()["stored"] is False
    changed = client.post("/api/score", json={**body, "score": 3})
    assert changed.status_code == 409 and "use Revise" in changed.json()["error"]
    assert client.post("/api/revise", json={"trajectory_id": ids[0], "score": 3}).json()["stored"]
    assert client.post("/api/revise", json={"trajectory_id": ids[0], "score": 3}).json() == {
        "stored": False,
        "message": "already stored",
    }
    assert _events(state, ids[0]) == [7.5, 3.0]  # every revision kept, the latest counts
    unanswered = client.post("/api/revise", json={"trajectory_id": ids[1], "score": 3})
    assert unanswered.status_code == 409 and "score it first" in unanswered.json()["error"]
    assert not state.round_done().is_set()
    skip = {"round": 2, "trajectory_id": ids[1], "skip": True}
    assert client.post("/api/score", json=skip).json() == {"stored": True}
    assert state.round_done().is_set()  # every episode answered: training goes on
    snapshot = client.get("/api/state").json()
    assert snapshot["round"]["waiting"] is False and snapshot["last_answered"] == ids[1]
    assert [(s["episode_index"], s.get("score"), s.get("skip")) for s in snapshot["scored"]] == [
        (11, None, True),
        (10, 3.0, None),
    ]
    again = client.post("/api/score", json=skip)  # a double click on the round's last answer
    assert again.status_code == 200 and again.json()["stored"] is False
    late = client.post("/api/score", json={"round": 2, "trajectory_id": ids[0], "score": 1})
    assert late.status_code == 409 and "use Revise" in late.json()["error"]
    state.open_round(OpenRound(3, ids[2:], {ids[2]: 12}, {}, lambda: None))
    stale = client.post("/api/score", json={"round": 2, "trajectory_id": ids[0], "score": 3})
    assert stale.status_code == 409 and "round 2 is over (round 3 is open)" in stale.json()["error"]


def test_the_page_moves_the_schedule_to_its_slower_stage(page) -> None:
    client, state, _ = page
    assert client.get("/api/state").json()["progress"]["stage"] == 1
    assert client.post("/api/stage2", json={}).json() == {"stage": 2}
    assert state.switched == [True]  # type: ignore[attr-defined]
    progress = client.get("/api/state").json()["progress"]
    assert progress["stage"] == 2 and progress["budget"] == 300


def test_an_exposed_page_requires_its_token(page) -> None:
    _, state, _ = page
    client = TestClient(make_app(state, token="s3cret"))
    refused = client.get("/api/state")
    assert refused.status_code == 401 and "token" in refused.json()["error"]
    assert client.get("/?token=wrong").status_code == 401
    assert client.get("/?token=s3cret").status_code == 200
    assert client.get("/api/state", headers={"X-Token": "s3cret"}).status_code == 200


def test_static_files_and_videos_are_served_by_name_only(page) -> None:
    client, _, _ = page
    assert '<script src="page/app.js">' in client.get("/").text
    assert client.get("/page/app.js").status_code == 200
    assert client.get("/page/..%2Fserver.py").status_code == 404
    assert client.get("/videos/traj_1.mp4").status_code == 404  # not drawn
    assert client.get("/videos/..%2Fscores.sqlite").status_code == 404


def test_eval_leaves_a_person_out_and_says_why_when_asked_for_one(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="person scoring on the page"):
        evaluate_runs([tmp_path], ["human"], 2)


def test_a_person_is_not_given_imitated_noise() -> None:
    with pytest.raises(UserError, match="drop --teacher-noise"):
        check_plugins(TrainConfig(teacher="human", teacher_noise="gauss:0.4"))


def test_a_port_the_page_cannot_have_is_a_message(page) -> None:
    _, state, _ = page
    with pytest.raises(UserError, match="cannot listen on 127.0.0.1:70000"):
        PageServer(state, PageOptions(port=70000))


def test_the_human_teacher_is_listed_like_the_others(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["teachers"]) == 0
    assert "human" in capsys.readouterr().out


def test_an_exposed_page_serves_only_with_the_token_it_prints(page) -> None:
    _, state, _ = page
    server = PageServer(state, PageOptions(host="0.0.0.0", port=0))
    assert server.token and server.url.endswith(f"/?token={server.token}")
    assert socket.gethostname() in server.url
    server.start()
    try:
        local = f"http://127.0.0.1:{server.port}/api/state"
        with pytest.raises(urllib.error.HTTPError, match="401"):
            urllib.request.urlopen(local, timeout=10)
        with urllib.request.urlopen(f"{local}?token={server.token}", timeout=10) as reply:
            assert json.loads(reply.read())["round"]["number"] == 2
    finally:
        server.stop()


def _asked_again(state: PageState, ids: list[int]) -> None:
    """Round 4 asks again about ids[0] (scored 9) and ids[1] (scored 2), as the loop does."""
    with ScoringBuffer(state.run_dir / "scores.sqlite") as buffer:
        buffer.record_score(ids[0], 9.0, "human")
        buffer.record_score(ids[1], 2.0, "human")
    before = {ids[0]: 1, ids[1]: 1}
    indices = {ids[0]: 10, ids[1]: 11}
    state.open_round(
        OpenRound(4, ids[:2], indices, {}, lambda: None, again=True, answers_before=before)
    )


def test_a_round_asked_again_shows_each_first_answer_and_stores_a_kept_one(page) -> None:
    client, state, ids = page
    _asked_again(state, ids)
    shown = client.get("/api/state").json()["round"]
    assert shown["again"] is True
    assert [(e["earlier_answers"], e["answer"]) for e in shown["episodes"]] == [
        ([{"score": 9.0}], None),
        ([{"score": 2.0}], None),
    ]
    keep = {"round": 4, "trajectory_id": ids[0], "score": 9.0}
    assert client.post("/api/score", json=keep).json() == {"stored": True}  # judged again
    assert client.post("/api/score", json=keep).json()["stored"] is False  # a double click
    changed = client.post("/api/score", json={**keep, "score": 1.0})
    assert changed.status_code == 409 and "use Revise" in changed.json()["error"]
    assert _events(state, ids[0]) == [9.0, 9.0] and not state.round_done().is_set()
    passed = {"round": 4, "trajectory_id": ids[1], "skip": True}
    assert client.post("/api/score", json=passed).json() == {"stored": True}
    assert state.round_done().is_set()  # every episode looked at again: training goes on
    assert _events(state, ids[1]) == [2.0]  # a pass keeps the first answer, storing nothing
    assert client.post("/api/score", json=passed).json()["stored"] is False
    late = client.post("/api/score", json={**passed, "skip": False, "score": 3.0})
    assert late.status_code == 409 and "use Revise" in late.json()["error"]
    shown = client.get("/api/state").json()["round"]
    assert [e["answer"] for e in shown["episodes"]] == [{"score": 9.0}, {"score": 2.0}]


def test_a_round_asked_again_takes_a_revision_from_the_list(page) -> None:
    client, state, ids = page
    _asked_again(state, ids)
    assert client.post("/api/revise", json={"trajectory_id": ids[0], "score": 1.5}).json()["stored"]
    assert not state.round_done().is_set()
    changed = {"round": 4, "trajectory_id": ids[1], "score": 0.5}
    assert client.post("/api/score", json=changed).json() == {"stored": True}
    assert state.round_done().is_set()
    assert _events(state, ids[0]) == [9.0, 1.5] and _events(state, ids[1]) == [2.0, 0.5]
