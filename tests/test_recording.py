"""Recording episodes to rerun and merging a run's recordings: read back with rerun's own reader."""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from custom_behaviors.episode import CONTACT_FIELDS, EpisodeRecord
from custom_behaviors.errors import UserError
from custom_behaviors.recording import EpisodeTrace, record_episodes, traces_for_episodes, view_run
from custom_behaviors.recording.series import FIT_SERIES_NAME, affine_fit
from custom_behaviors.recording.sidecar import load_sidecar
from custom_behaviors.recording.viewing import collect_traces
from custom_behaviors.reference_episodes import run_episode, side_press, tip_press
from custom_behaviors.teacher import load_teacher

ROOT = "/eval_20000/episode_0"


@pytest.fixture(scope="module", autouse=True)
def strict_rerun() -> Any:
    """Make rerun raise on bad data instead of logging a warning and carrying on."""
    before = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(before)


def made_up_reward(episode: EpisodeRecord) -> np.ndarray:
    """A deterministic stand-in for r_theta.

    It rises toward the button, plus a wiggle (so it is not affine in the intent).
    """
    distance = np.linalg.norm(episode.fingertip_position - episode.button_position, axis=1)
    return -3.0 * distance + 0.05 * np.sin(np.arange(len(episode)))


def trace_for(episode: EpisodeRecord, teacher_name: str, label: str) -> EpisodeTrace:
    intent = load_teacher(teacher_name).intent(episode)
    return EpisodeTrace(
        label=label,
        teacher=teacher_name,
        episode=episode,
        learned_reward=made_up_reward(episode),
        intent=intent,
    )


@pytest.fixture(scope="module")
def tip_trace(env: Any) -> EpisodeTrace:
    return trace_for(
        run_episode(env, tip_press, seed=3), "tip_vertical", "eval 20000 steps / episode 0"
    )


@pytest.fixture(scope="module")
def side_trace(env: Any) -> EpisodeTrace:
    return trace_for(
        run_episode(env, side_press, seed=4), "side_press", "eval 20000 steps / episode 1"
    )


@pytest.fixture(scope="module")
def recorded(
    tmp_path_factory: pytest.TempPathFactory,
    env: Any,
    tip_trace: EpisodeTrace,
    side_trace: EpisodeTrace,
) -> Path:
    path = tmp_path_factory.mktemp("run") / "recordings" / "eval_20000.rrd"
    return record_episodes(
        path,
        [tip_trace, side_trace],
        env.robot.urdf_path(),
        env.robot.joint_names,
        task_shapes=env.task.scene_shapes(),
    )


def read_rrd(path: Path) -> tuple[dict[str, dict[str, dict[int, Any]]], dict[str, dict[str, Any]]]:
    """(temporal, static): entity -> component -> step -> value, and entity -> component -> rows."""
    temporal: dict[str, dict[str, dict[int, Any]]] = {}
    static: dict[str, dict[str, Any]] = {}
    for chunk in RrdReader(path).stream():
        columns = chunk.to_record_batch().to_pydict()
        columns.pop("rerun.controls.RowId")
        if chunk.is_static:
            for name, values in columns.items():
                static.setdefault(chunk.entity_path, {}).setdefault(name, []).extend(values)
            continue
        steps = columns.pop("step")
        for name, values in columns.items():
            temporal.setdefault(chunk.entity_path, {}).setdefault(name, {}).update(
                zip(steps, values)
            )
    return temporal, static


def series(
    temporal: dict[str, dict[str, dict[int, Any]]], entity: str
) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of a Scalars entity, in step order."""
    by_step = temporal[entity]["Scalars:scalars"]
    steps = np.array(sorted(by_step))
    return steps, np.array([by_step[step][0] for step in steps])


def test_affine_fit_is_least_squares_and_handles_a_flat_reward() -> None:
    rng = np.random.default_rng(0)
    reward, intent = rng.normal(size=50), rng.uniform(size=50)
    fit = affine_fit(reward, intent)
    np.testing.assert_allclose([fit.scale, fit.offset], np.polyfit(reward, intent, 1), rtol=1e-9)
    np.testing.assert_allclose(fit.correlation, np.corrcoef(reward, intent)[0, 1], rtol=1e-9)
    exact = affine_fit(2.0 * intent - 1.0, intent)  # an affine reward maps back onto the intent
    np.testing.assert_allclose(exact.apply(2.0 * intent - 1.0), intent, atol=1e-12)
    flat = affine_fit(np.full(50, 3.0), intent)
    assert (flat.scale, flat.offset, flat.correlation) == (0.0, pytest.approx(intent.mean()), 0.0)


def test_series_hold_the_episode_step_by_step(recorded: Path, tip_trace: EpisodeTrace) -> None:
    temporal, static = read_rrd(recorded)
    episode, steps_expected = tip_trace.episode, np.arange(1, len(tip_trace.episode) + 1)

    steps, intent = series(temporal, f"{ROOT}/plots/reward/intent")
    np.testing.assert_array_equal(steps, steps_expected)
    np.testing.assert_allclose(intent, tip_trace.intent)
    steps, fitted = series(temporal, f"{ROOT}/plots/reward/learned_fit")
    np.testing.assert_array_equal(steps, steps_expected)
    expected = np.polyval(
        np.polyfit(tip_trace.learned_reward, tip_trace.intent, 1), tip_trace.learned_reward
    )
    np.testing.assert_allclose(fitted, expected, atol=1e-9)
    assert not np.allclose(fitted, tip_trace.learned_reward)  # it is on the intent's scale, not raw

    _, depth_mm = series(temporal, f"{ROOT}/plots/press_depth")
    np.testing.assert_allclose(depth_mm, 1000.0 * episode.press_depth)
    _, contact = series(temporal, f"{ROOT}/plots/contact")
    np.testing.assert_array_equal(contact, 1 * episode.fingertip_contact + 2 * episode.side_contact)
    assert 1.0 in contact  # the scripted tip press does touch with the fingertips

    assert static[f"{ROOT}/plots/reward/learned_fit"]["SeriesLines:names"] == [[FIT_SERIES_NAME]]
    assert "affine fit to intent" in FIT_SERIES_NAME
    assert static[f"{ROOT}/plots/reward/intent"]["SeriesLines:names"] == [["intent (tip_vertical)"]]
    assert "eval 20000 steps / episode 0" in static[f"{ROOT}/about"]["TextDocument:text"][0][0]


def _matrix(quaternion_xyzw: Any, translation: Any) -> np.ndarray:
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=np.float64)
    pose = np.eye(4)
    pose[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    pose[:3, 3] = translation
    return pose


def _frame_pose(temporal: dict, static: dict, root: str, frame: str, step: int) -> np.ndarray:
    """World pose of a named frame at a step, composed from the recorded transforms alone."""
    parents: dict[str, tuple[str, np.ndarray]] = {}
    rest = static[f"{root}/scene/tf_static"]  # the URDF's joints at rest, one row each
    for child, parent, quaternion, translation in zip(
        rest["Transform3D:child_frame"],
        rest["Transform3D:parent_frame"],
        rest["Transform3D:quaternion"],
        rest["Transform3D:translation"],
    ):
        parents[child[0]] = (parent[0], _matrix(quaternion[0], translation[0]))
    for entity, components in temporal.items():
        if entity.startswith(
            f"{root}/scene/joints/"
        ):  # the animated joints override their rest pose
            parents[components["Transform3D:child_frame"][step][0]] = (
                components["Transform3D:parent_frame"][step][0],
                _matrix(
                    components["Transform3D:quaternion"][step][0],
                    components["Transform3D:translation"][step][0],
                ),
            )
    base = {name: rows[0][0] for name, rows in static[f"{root}/scene/robot_base"].items()}
    parents[base["Transform3D:child_frame"]] = (
        base["Transform3D:parent_frame"],
        _matrix((0, 0, 0, 1), base["Transform3D:translation"]),
    )
    pose = np.eye(4)
    while frame in parents:
        frame, transform = parents[frame]
        pose = transform @ pose
    assert frame == f"tf#{root}/scene", (
        f"the robot's frames end at {frame!r}, not the scene's world frame"
    )
    return pose


def test_the_arm_moves_and_its_recorded_transforms_put_the_tcp_where_the_simulator_had_it(
    recorded: Path, tip_trace: EpisodeTrace
) -> None:
    temporal, static = read_rrd(recorded)
    last = len(tip_trace.episode)
    moved = [
        entity
        for entity, components in temporal.items()
        if entity.startswith(f"{ROOT}/scene/joints/")
        and not np.allclose(
            components["Transform3D:quaternion"][1], components["Transform3D:quaternion"][last]
        )
    ]
    assert moved, "no joint's transform changed between the first and last step"
    assert len([e for e in temporal if e.startswith(f"{ROOT}/scene/joints/")]) == 7
    for step in (1, last // 2, last):
        tcp = _frame_pose(temporal, static, ROOT, "eval_20000/episode_0/panda_hand_tcp", step)[
            :3, 3
        ]
        np.testing.assert_allclose(tcp, tip_trace.episode.ee_position[step - 1], atol=1e-3)
    assert static[f"{ROOT}/scene/robot"]["CoordinateFrame:frame"] == [
        ["eval_20000/episode_0/panda_link0"]
    ]
    geometry = [e for e in static if e.startswith(f"{ROOT}/scene/robot/")]
    assert geometry and all("/collision_geometries/" in e for e in geometry)  # the default: hulls


def test_scene_has_table_button_and_a_tcp_path_coloured_by_reward(
    recorded: Path, tip_trace: EpisodeTrace
) -> None:
    temporal, static = read_rrd(recorded)
    episode = tip_trace.episode
    assert static[f"{ROOT}/scene/table"]["Boxes3D:half_sizes"]
    base_center = static[f"{ROOT}/scene/button/base"]["Cylinders3D:centers"][0][0]
    np.testing.assert_allclose(base_center[:2], episode.button_position[0, :2], atol=1e-6)
    cap = temporal[f"{ROOT}/scene/button/cap"]["Cylinders3D:centers"]
    deepest = int(np.argmax(episode.press_depth)) + 1
    assert episode.press_depth[deepest - 1] > 0.005  # the press is real, so the cap must move
    np.testing.assert_allclose(
        cap[1][0][2] - cap[deepest][0][2],
        episode.press_depth[deepest - 1] - episode.press_depth[0],
        atol=1e-6,
    )

    path = {name: rows[0] for name, rows in static[f"{ROOT}/scene/tcp_path"].items()}
    strips = np.array(path["LineStrips3D:strips"])
    assert strips.shape == (len(episode) - 1, 2, 3)
    np.testing.assert_allclose(strips[:, 1], episode.ee_position[1:], atol=1e-6)
    colors = np.array(path["LineStrips3D:colors"], dtype=np.uint64)
    highest = int(np.argmax(tip_trace.learned_reward[1:]))
    lowest = int(np.argmin(tip_trace.learned_reward[1:]))
    assert colors[highest] != colors[lowest]
    tcp = temporal[f"{ROOT}/scene/tcp"]["Points3D:positions"]
    np.testing.assert_allclose(tcp[len(episode)][0], episode.ee_position[-1], atol=1e-6)


def test_each_trace_has_its_own_root_and_robot_and_the_file_has_a_blueprint(recorded: Path) -> None:
    temporal, static = read_rrd(recorded)
    for index in (0, 1):
        root = f"/eval_20000/episode_{index}"
        assert f"{root}/plots/reward/learned_fit" in temporal
        assert static[f"{root}/scene/robot"]["CoordinateFrame:frame"] == [
            [f"eval_20000/episode_{index}/panda_link0"]
        ]
    assert static["/eval_20000/episode_1/plots/reward/intent"]["SeriesLines:names"] == [
        ["intent (side_press)"]
    ]
    reader = RrdReader(recorded)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1


def test_rerun_itself_verifies_the_file(recorded: Path) -> None:
    """`rerun rrd verify`: the viewer's own loader reads every chunk and knows every component."""
    import rerun_cli

    executable = Path(rerun_cli.__file__).with_name("rerun")
    result = subprocess.run(
        [str(executable), "rrd", "verify", str(recorded)], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_files_get_the_usual_permissions_and_no_partial_files_stay(recorded: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    for path in (recorded, recorded.with_suffix(".npz")):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask  # not tempfile's private 0600
    assert sorted(p.name for p in recorded.parent.iterdir()) == ["eval_20000.npz", "eval_20000.rrd"]


def test_sidecar_holds_the_same_arrays(
    recorded: Path, tip_trace: EpisodeTrace, side_trace: EpisodeTrace, env: Any
) -> None:
    contents = load_sidecar(recorded.with_suffix(".npz"))
    assert contents.scene_model.joint_names == tuple(env.robot.joint_names)
    assert (
        Path(contents.scene_model.urdf_path).read_text() == Path(env.robot.urdf_path()).read_text()
    )
    assert contents.scene_model.task_shapes == env.task.scene_shapes()
    for loaded, original in zip(contents.traces, (tip_trace, side_trace)):
        assert (loaded.label, loaded.teacher) == (original.label, original.teacher)
        np.testing.assert_array_equal(loaded.learned_reward, original.learned_reward)
        np.testing.assert_array_equal(loaded.intent, original.intent)
        np.testing.assert_array_equal(
            loaded.episode.joint_positions, original.episode.joint_positions
        )
        np.testing.assert_array_equal(loaded.episode.side_contact, original.episode.side_contact)
        for name in CONTACT_FIELDS:
            np.testing.assert_array_equal(
                getattr(loaded.episode, name), getattr(original.episode, name)
            )
        assert loaded.episode.touching_links == original.episode.touching_links


def test_a_sidecar_from_before_the_contact_geometry_reads_as_no_contact_measured(
    recorded: Path, tmp_path: Path
) -> None:
    with np.load(recorded.with_suffix(".npz")) as data:
        old = {key: data[key] for key in data.files if key.rsplit(".", 1)[-1] not in CONTACT_FIELDS}
    path = tmp_path / "old.npz"
    np.savez_compressed(path, **old)
    episode = load_sidecar(path).traces[0].episode
    assert episode.contact_point.shape == (len(episode), 3) and not episode.contact_point.any()
    assert episode.contact_force.shape == (len(episode),) and not episode.contact_force.any()


def test_record_refuses_a_reward_that_is_not_one_value_per_step(
    tmp_path: Path, tip_trace: EpisodeTrace, env: Any
) -> None:
    short = EpisodeTrace(
        tip_trace.label,
        tip_trace.teacher,
        tip_trace.episode,
        tip_trace.learned_reward[:-1],
        tip_trace.intent,
    )
    with pytest.raises(ValueError, match="learned_reward"):
        record_episodes(
            tmp_path / "eval_1.rrd", [short], env.robot.urdf_path(), env.robot.joint_names
        )
    assert not list(tmp_path.iterdir())


def test_traces_for_episodes_label_each_episode_with_its_reward_and_the_teachers_intent(
    tip_trace: EpisodeTrace, side_trace: EpisodeTrace
) -> None:
    teacher = load_teacher("side_press")
    episodes = [tip_trace.episode, side_trace.episode]
    traces = traces_for_episodes(episodes, teacher, made_up_reward, label_prefix="eval 900 steps")
    assert [trace.label for trace in traces] == [
        "eval 900 steps / episode 0",
        "eval 900 steps / episode 1",
    ]
    for trace, episode in zip(traces, episodes):
        assert trace.teacher == "side_press" and trace.episode is episode
        np.testing.assert_array_equal(trace.learned_reward, made_up_reward(episode))
        np.testing.assert_array_equal(trace.intent, teacher.intent(episode))


def test_a_teacher_without_intent_records_the_learned_reward_alone(
    tmp_path: Path, tip_trace: EpisodeTrace, env: Any
) -> None:
    """A person gives scores, not per-step intent: the run's recordings still show the arm and
    r_theta, unfitted, and `view` reads them back."""
    person = load_teacher("human")
    (trace,) = traces_for_episodes(
        [tip_trace.episode], person, made_up_reward, label_prefix="eval 900 steps"
    )
    assert trace.intent is None and trace.teacher == person.name
    path = record_episodes(
        tmp_path / "recordings" / "eval_900.rrd",
        [trace],
        env.robot.urdf_path(),
        env.robot.joint_names,
        task_shapes=env.task.scene_shapes(),
    )
    temporal, static = read_rrd(path)
    root = "/eval_900/episode_0"
    steps, learned = series(temporal, f"{root}/plots/reward/learned")
    np.testing.assert_array_equal(steps, np.arange(1, len(trace.episode) + 1))
    np.testing.assert_allclose(learned, made_up_reward(tip_trace.episode))
    assert f"{root}/plots/reward/intent" not in temporal
    assert f"{root}/scene/tcp_path" in static or any(
        entity.startswith(f"{root}/scene") for entity in temporal
    )
    assert "no per-step intent" in static[f"{root}/about"]["TextDocument:text"][0][0]
    (loaded,) = load_sidecar(path.with_suffix(".npz")).traces
    assert loaded.intent is None
    np.testing.assert_array_equal(loaded.learned_reward, trace.learned_reward)


def test_tasks_and_the_package_load_without_rerun() -> None:
    """Every task imports the scene model from this package: that must not pull in rerun."""
    code = (
        "import sys, custom_behaviors.recording, custom_behaviors.tasks.push_button; "
        "assert 'rerun' not in sys.modules, 'rerun loaded'; "
        "from custom_behaviors.recording import record_episodes; assert 'rerun' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.fixture(scope="module")
def run_dir(
    tmp_path_factory: pytest.TempPathFactory,
    env: Any,
    tip_trace: EpisodeTrace,
    side_trace: EpisodeTrace,
) -> Path:
    """A run with recordings at 900 and 10000 env steps (numeric order differs from name order)."""
    run = tmp_path_factory.mktemp("merge_run")
    urdf, joints = env.robot.urdf_path(), env.robot.joint_names
    shapes = env.task.scene_shapes()
    record_episodes(
        run / "recordings" / "eval_900.rrd",
        [tip_trace, side_trace],
        urdf,
        joints,
        task_shapes=shapes,
    )
    record_episodes(
        run / "recordings" / "eval_10000.rrd",
        [side_trace, tip_trace, tip_trace],
        urdf,
        joints,
        task_shapes=shapes,
    )
    return run


def roots_in(path: Path) -> set[str]:
    return {entity.rsplit("/plots/", 1)[0] for entity in read_rrd(path)[0] if "/plots/" in entity}


def test_view_merges_every_recording_of_a_run(run_dir: Path) -> None:
    path = view_run(run_dir, episode=None, mode="save", robot_meshes="collision")
    assert path == run_dir / "recordings" / "view.rrd"
    expected = {f"/eval_900/episode_{k}" for k in range(2)} | {
        f"/eval_10000/episode_{k}" for k in range(3)
    }
    assert roots_in(path) == expected
    traces, _ = collect_traces(run_dir)
    assert [root for root, _ in traces][:2] == [
        "/eval_900/episode_0",
        "/eval_900/episode_1",
    ]  # oldest first
    assert len(RrdReader(path).blueprints()) == 1
    view_run(
        run_dir, episode=None, mode="save", robot_meshes="collision"
    )  # its own output is not an input
    assert roots_in(path) == expected


def test_view_filters_one_episode_and_draws_its_visual_meshes(run_dir: Path) -> None:
    path = view_run(run_dir, episode=2, mode="save")
    assert roots_in(path) == {"/eval_10000/episode_2"}  # eval_900 has no episode 2
    _, static = read_rrd(path)
    assert any(
        "/scene/robot/visual_geometries/" in entity for entity in static
    )  # one episode: full meshes


def test_view_user_errors(tmp_path: Path, run_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(UserError, match="not a run directory"):
        view_run(tmp_path / "missing", None, "save")
    (tmp_path / "empty" / "recordings").mkdir(parents=True)
    with pytest.raises(UserError, match="no recordings yet"):
        view_run(tmp_path / "empty", None, "save")
    with pytest.raises(UserError, match=r"--episode 3 is out of range.*eval_900: 2, eval_10000: 3"):
        view_run(run_dir, 3, "save")
    with pytest.raises(UserError, match=">= 0"):
        view_run(run_dir, -1, "save")
    with pytest.raises(UserError, match="mode"):
        view_run(run_dir, None, "show")  # type: ignore[arg-type]
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(UserError, match="no display"):
        view_run(run_dir, None, "spawn")
    (tmp_path / "foreign" / "recordings").mkdir(parents=True)
    (tmp_path / "foreign" / "recordings" / "eval_5.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="eval_5.npz cannot be read"):
        view_run(tmp_path / "foreign", None, "save")


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def test_view_serves_the_web_viewer_until_stopped(
    run_dir: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stop, web_port = threading.Event(), _free_port()
    done: list[Path] = []
    server = threading.Thread(
        target=lambda: done.append(
            view_run(
                run_dir,
                0,
                "serve",
                robot_meshes="collision",
                grpc_port=_free_port(),
                web_port=web_port,
                open_browser=False,
                stop=stop,
            )
        )
    )
    server.start()
    try:
        deadline, status = time.monotonic() + 20.0, None
        while status is None and time.monotonic() < deadline:
            try:
                with urllib.request.urlopen(
                    f"http://127.0.0.1:{web_port}/", timeout=1.0
                ) as response:
                    status = response.status
            except OSError:
                time.sleep(0.1)
        assert status == 200, "the web viewer never answered"
    finally:
        stop.set()
        server.join(timeout=10.0)
    assert not server.is_alive() and done == [run_dir / "recordings" / "view.rrd"]
    assert f"open http://127.0.0.1:{web_port}/?url=rerun%2Bhttp" in capsys.readouterr().out


def test_reward_plot_script_draws_a_png_from_a_sidecar(
    run_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib.util

    script = Path(__file__).resolve().parents[1] / "docs" / "make_reward_plot.py"
    spec = importlib.util.spec_from_file_location("make_reward_plot", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "plot.png"
    assert (
        module.main([str(run_dir), "--out", str(out), "--recording", "eval_900", "--episode", "1"])
        == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert (
        module.pick_trace(run_dir, None, 0).label == "eval 20000 steps / episode 1"
    )  # newest: eval_10000
    assert module.main([str(run_dir), "--out", str(out), "--episode", "7"]) == 2
    assert "out of range" in capsys.readouterr().err
