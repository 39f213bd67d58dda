"""Sweeps: specs refused before anything starts, the report's figures, and a tiny sweep on a local
Ray (trials of 500 and 1,000 env steps): complete run directories, a report, and a killed sweep
resumed without training a finished trial again."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import tomllib

from custom_behaviors.cli import main
from custom_behaviors.errors import UserError
from custom_behaviors.sweep import commands, cross_check, report, runner
from custom_behaviors.sweep.archive import archive_sweep
from custom_behaviors.sweep.out_folder import SWEEP_FILE, check_out, read_sweep, write_sweep
from custom_behaviors.sweep.spec import load_spec, parse_spec
from custom_behaviors.training.config import TrainConfig
from custom_behaviors.training.run_directory import RunDirectory

ROOT = Path(__file__).resolve().parents[1]
# Real trials on small nets: seconds each, the whole code path.
TINY_BASE = """[base]
teacher = "side_press"
warmup_steps = 200
eval_every = 500
eval_episodes = 2
record_every = 0
reference_episodes = 0
example_episodes = 0
checkpoint_every = 500
stage1_every = 5
batch_size = 32
net_width = 32
reward_updates = 5
"""
GOOD = (
    TINY_BASE
    + """total_steps = 1000
[grid]
label_mode = ["adaptive", "hard"]
[seeds]
values = [0]
"""
)
RUN_FILES = (
    "config.json",
    "metrics.jsonl",
    "scores.sqlite",
    "model.zip",
    "reward_model.pt",
    "checkpoint/agent.zip",
    "checkpoint/replay_buffer.npz",
    "checkpoint/state.json",
)


def write_spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture
def no_ray_start(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(address: str | None) -> None:
        raise AssertionError("Ray was started for a sweep that should have been refused")

    monkeypatch.setattr(runner, "start_ray", refuse)


def changed(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


BAD_SPECS = [
    (GOOD + "[extra]\nx = 1\n", "unknown section [extra]"),
    (changed("reward_updates", "reward_update"), "base.reward_update: unknown setting"),
    (
        changed("label_mode =", "label_mood ="),
        "grid.label_mood: unknown setting 'label_mood'; did you mean 'label_mode'?",
    ),
    (changed('"hard"]', '"fuzzy"]'), "grid.label_mode[1]: --label-mode 'fuzzy': expected one of"),
    (changed("= 1000", '= "lots"'), "base.total_steps = 'lots': expected an integer"),
    (changed("= 1000", "= -5"), "base.total_steps: --total-steps -5: expected a positive number"),
    (changed("[seeds]\nvalues = [0]\n", ""), "no seeds"),
    (changed("values = [0]", "values = []"), "seeds.values = []"),
    (changed("= [0]", '= [0, "one"]'), "seeds.values[1] = 'one': expected an integer"),
    (changed('["adaptive", "hard"]', "[]"), "grid.label_mode = []: expected a non-empty list"),
    (changed("total_steps = 1000", "seed = 3"), "base.seed: seeds go in [seeds]"),
    (changed('"side_press"', '"nobody"'), "base.teacher: unknown teacher 'nobody'"),
    ("[base\n", "is not valid TOML"),
]


@pytest.mark.parametrize(("text", "expected"), BAD_SPECS)
def test_bad_specs_are_refused_naming_the_key_with_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_ray_start: None, text: str, expected: str
) -> None:
    out = tmp_path / "out"
    assert main(["sweep", str(write_spec(tmp_path, text)), "--out", str(out)]) == 2
    assert expected in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    "spec", sorted((ROOT / "benchmarks" / "sweeps").glob("*.toml")), ids=lambda path: path.name
)
def test_the_benchmark_specs_are_valid(spec: Path) -> None:
    trials = load_spec(spec).trials()
    # At least 3 seeds a setting: fewer is an anecdote, not a measurement.
    assert len(trials) >= 3 and len({trial.name for trial in trials}) == len(trials)


def test_trials_run_seed_by_seed_so_a_cut_short_sweep_compares_settings_at_equal_seeds() -> None:
    text = TINY_BASE + '[grid]\nlabel_mode = ["adaptive", "hard"]\n[seeds]\nvalues = [3, 1]\n'
    spec = parse_spec(tomllib.loads(text))
    assert [trial.name for trial in spec.trials()] == [
        "label_mode=adaptive-seed3",
        "label_mode=hard-seed3",
        "label_mode=adaptive-seed1",
        "label_mode=hard-seed1",
    ]


def test_only_runs_the_trials_it_names_in_the_specs_order(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    text = TINY_BASE + '[grid]\nlabel_mode = ["adaptive", "hard"]\n[seeds]\nvalues = [3, 1]\n'
    spec, out = write_spec(tmp_path, text), tmp_path / "out"
    ran: list[list[str]] = []
    monkeypatch.setattr(runner, "require_ray", lambda: None)
    monkeypatch.setattr(
        runner, "run_sweep", lambda trials, *_: ran.append([t.name for t in trials])
    )
    monkeypatch.setattr(commands, "_print_report", lambda *_: None)
    only = ["--only", "label_mode=hard-*", "--only", "*-seed3"]
    assert main(["sweep", str(spec), "--out", str(out), *only]) == 0
    assert ran == [["label_mode=adaptive-seed3", "label_mode=hard-seed3", "label_mode=hard-seed1"]]
    assert "--only picks 3 of the spec's 4 trials" in capsys.readouterr().out
    assert len(read_sweep(out)["trials"]) == 4  # the folder holds the whole spec


def test_an_only_pattern_matching_no_trial_is_refused_with_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_ray_start: None
) -> None:
    out = tmp_path / "out"
    command = ["sweep", str(write_spec(tmp_path, GOOD)), "--out", str(out)]
    assert main([*command, "--only", "label_mode=*", "--only", "*-seed9"]) == 2
    err = capsys.readouterr().err
    assert "--only '*-seed9' matches none of the spec's 2 trials" in err
    assert "e.g. label_mode=adaptive-seed0, label_mode=hard-seed0" in err
    assert not out.exists()


CALM = (
    "from custom_behaviors.teacher import Teacher\n\n"
    "class Calm(Teacher):\n"
    "    name = 'calm'\n"
    "    description = 'every episode is a 5'\n\n"
    "    def score(self, episode):\n"
    "        return 5.0\n"
)


def test_a_teacher_file_is_read_from_the_spec_folder_and_kept_absolute(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Trials run far from where the sweep started (Ray's working folders, `eval` on a trial
    # from anywhere): a relative teacher file in their config.json would not load there.
    teachers = tmp_path / "teachers"
    teachers.mkdir()
    (teachers / "calm.py").write_text(CALM)
    sweeps = tmp_path / "sweeps"
    sweeps.mkdir()
    text = '[grid]\nteacher = ["../teachers/calm.py:Calm", "side_press"]\n[seeds]\nvalues = [0]\n'
    spec_file = write_spec(sweeps, text)
    elsewhere = tmp_path / "far" / "away"
    elsewhere.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)  # where ../teachers/calm.py is no file

    trials = load_spec(spec_file).trials()
    assert [trial.name for trial in trials] == [
        "teacher=calm.py_Calm-seed0",
        "teacher=side_press-seed0",
    ]
    assert trials[0].settings["teacher"] == f"{(teachers / 'calm.py').resolve()}:Calm"
    assert trials[1].settings["teacher"] == "side_press"  # a registered name is left alone
    missing = write_spec(sweeps, text.replace("calm.py", "gone.py"), "missing.toml")
    with pytest.raises(UserError, match="grid.teacher\\[0\\]: .*no such file .*gone.py"):
        load_spec(missing)


def test_a_sweep_with_a_teacher_file_resumes_from_another_checkout(tmp_path: Path) -> None:
    """An archived sweep (benchmarks/results) holds its teacher file resolved in the checkout
    it ran in; the same spec in a fresh checkout resolves it elsewhere, and is the same spec."""
    specs = {}
    for checkout in ("first", "second"):
        (tmp_path / checkout / "teachers").mkdir(parents=True)
        (tmp_path / checkout / "teachers" / "calm.py").write_text(CALM)
        (tmp_path / checkout / "sweeps").mkdir()
        text = '[base]\nteacher = "../teachers/calm.py:Calm"\n[seeds]\nvalues = [0]\n'
        specs[checkout] = write_spec(tmp_path / checkout / "sweeps", text)
    out = tmp_path / "out"
    first = load_spec(specs["first"])
    write_sweep(out, first, specs["first"])
    trial = first.trials()[0]
    RunDirectory.create(out / "trials" / trial.name, TrainConfig.from_settings(trial.settings))
    check_out(out, load_spec(specs["second"]), specs["second"])  # accepted: no UserError
    # Another file of another name is another teacher: the trial's run is not its.
    (tmp_path / "second" / "teachers" / "calmer.py").write_text(CALM)
    other = write_spec(
        tmp_path / "second" / "sweeps",
        '[base]\nteacher = "../teachers/calmer.py:Calm"\n[seeds]\nvalues = [0]\n',
        "other.toml",
    )
    with pytest.raises(UserError, match="teacher 'calm.py:Calm' there, 'calmer.py:Calm' now"):
        check_out(out, load_spec(other), other)


def test_an_out_folder_of_another_spec_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_ray_start: None
) -> None:
    out = tmp_path / "out"
    first = write_spec(tmp_path, GOOD, "first.toml")
    write_sweep(out, parse_spec({"base": {}, "grid": {}, "seeds": {"values": [0]}}), first)
    held = (out / SWEEP_FILE).read_text()
    assert main(["sweep", str(first), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a sweep of a different spec (it differs in base, grid)" in err
    assert "another --out" in err
    assert (out / SWEEP_FILE).read_text() == held


def test_trials_run_under_other_defaults_are_not_resumed_by_the_same_spec(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], no_ray_start: None
) -> None:
    out = tmp_path / "out"
    path = write_spec(tmp_path, GOOD, "spec.toml")
    spec = load_spec(path)
    write_sweep(out, spec, path)
    trial = spec.trials()[0]
    # The trial's run as a session before a default changed wrote it: the paper's switch.
    old = TrainConfig.from_settings({**trial.settings, "stage2_switch": 2.5, "threads": 2})
    RunDirectory.create(out / "trials" / trial.name, old)
    held = sorted(str(p) for p in out.rglob("*"))
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"trial {trial.name} was run with other settings" in err
    assert "stage2_switch 2.5 there, 5.0 now" in err
    assert "in the spec's [base] (e.g. stage2_switch = 2.5)" in err
    assert "threads" not in err  # what a resume may change is not a different setting
    assert sorted(str(p) for p in out.rglob("*")) == held

    # The way on: the spec pins the value the trials ran with. A pin to another value is not.
    wrong = write_spec(tmp_path, GOOD.replace("[grid]", "stage2_switch = 4.0\n[grid]"), "w.toml")
    assert main(["sweep", str(wrong), "--out", str(out)]) == 2
    assert "stage2_switch 2.5 there, 4.0 now" in capsys.readouterr().err
    pinned = write_spec(tmp_path, GOOD.replace("[grid]", "stage2_switch = 2.5\n[grid]"), "p.toml")
    assert check_out(out, load_spec(pinned), pinned) == ["base"]
    assert sorted(str(p) for p in out.rglob("*")) == held  # checking writes nothing
    # Only [base] may move: another grid is another comparison, pinned or not.
    regrid = pinned.read_text().replace('"adaptive", "hard"', '"adaptive", "soft"')
    with pytest.raises(UserError, match="differs in base, grid"):
        check_out(out, parse_spec(tomllib.loads(regrid)), pinned)


def test_without_ray_the_sweep_says_how_to_install_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    monkeypatch.setitem(sys.modules, "ray.tune", None)
    out = tmp_path / "out"
    assert main(["sweep", str(write_spec(tmp_path, GOOD)), "--out", str(out)]) == 2
    assert 'pip install -e ".[sweep]"' in capsys.readouterr().err
    assert not out.exists()


def table_rows(text: str) -> list[list[str]]:
    """The setting rows of the first table in `text`, split into words."""
    settings = ("label_mode=", "total_steps=")
    rows: list[list[str]] = []
    for line in text.splitlines():
        if line.startswith(settings):
            rows.append(line.split())
        elif rows and not line.strip():
            break  # the table ended: the per-budget table comes next
    return rows


def fake_trial(path: Path, evals: list[tuple[int, int, float]], finished: bool) -> None:
    """A side_press run directory as training leaves it, for the report, from (env steps,
    scores used, style success) per evaluation; a finished one has tip_vertical's figure cached."""
    run = RunDirectory.create(path, TrainConfig(teacher="side_press"))
    for steps, scores, style in evals:
        run.log(
            "eval",
            env_steps=steps,
            scores_used=scores,
            wall_seconds=steps / 10,
            teacher="side_press",
            success=style,
            style_success=style,
            teacher_score=5.0,
        )
    if finished:
        steps, scores, style = evals[-1]
        run.log("summary", env_steps=steps, scores_used=scores, style_success=style)
        (path / "model.zip").write_bytes(b"")  # never loaded: the cache below answers
        (path / "cross_eval.json").write_text(
            json.dumps({"episodes": 3, "env_steps": steps, "style_success": {"tip_vertical": 0.25}})
        )


@pytest.fixture
def two_teachers(monkeypatch: pytest.MonkeyPatch) -> None:
    """The installed teachers are the two that the fake trials' cross-teacher caches cover."""
    for module in (cross_check, report):
        monkeypatch.setattr(module, "installed_teachers", lambda: ["side_press", "tip_vertical"])


@pytest.fixture
def partial_sweep(tmp_path: Path, two_teachers: None) -> Path:
    """A label-mode sweep cut short: adaptive seeds 0-1 finished, seed 2 running; hard seed 0
    running, past the target already, seeds 1-2 not begun. (env steps, scores, style) rows."""
    out = tmp_path / "out"
    grid = {"label_mode": ["adaptive", "hard"]}
    spec = parse_spec({"grid": grid, "seeds": {"values": [0, 1, 2]}})
    write_sweep(out, spec, tmp_path / "spec.toml")
    trials = out / "trials"
    fake_trial(trials / "label_mode=adaptive-seed0", [(1000, 5, 0.5), (2000, 10, 0.9)], True)
    fake_trial(trials / "label_mode=adaptive-seed1", [(1000, 10, 1.0), (2000, 15, 1.0)], True)
    fake_trial(trials / "label_mode=adaptive-seed2", [(1000, 5, 0.0)], False)
    fake_trial(trials / "label_mode=hard-seed0", [(1000, 5, 0.2), (2000, 10, 0.95)], False)
    return out


def test_the_report_reads_partial_sweeps(
    partial_sweep: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = partial_sweep
    assert main(["sweep-report", str(out), "--cross-episodes", "3"]) == 0
    text = capsys.readouterr().out
    rows = {row[0]: " ".join(row[1:]) for row in table_rows(text)}
    # finished, reached 90% (of the finished seeds), then at the first 90%: env steps, scores
    # used, wall s; then the final style success judged by side_press (the runs' own final
    # evaluations) and by tip_vertical. A seed counts toward "reached" once it has finished.
    assert (
        rows["label_mode=adaptive"]
        == "2 of 3 2 of 2 1500 (1000-2000) 10 scores 150 (100-200) 95% (90-100%) 25%"
    )
    assert rows["label_mode=hard"] == "0 of 3 0 of 0 - - - - -"
    assert (out / "report.txt").read_text().startswith(text.split("\n\n")[0])
    assert (out / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # A lower target counts seeds at their first evaluation at or above it.
    assert main(["sweep-report", str(out), "--cross-episodes", "3", "--target", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "reached 50%" in text.splitlines()[0]
    rows = {row[0]: " ".join(row[1:]) for row in table_rows(text)}
    assert rows["label_mode=adaptive"].startswith("2 of 3 2 of 2 1000 8 (5-10) scores")
    assert main(["sweep-report", str(out), "--target", "1.5"]) == 2
    assert "--target 1.5: expected a fraction in (0, 1]" in capsys.readouterr().err


def test_the_report_reads_style_success_at_feedback_budgets(
    partial_sweep: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = partial_sweep
    args = ["sweep-report", str(out), "--cross-episodes", "3", "--at-feedback", "20,5,10"]
    assert main(args) == 0
    budgets = capsys.readouterr().out.split("\n\n")[1]
    assert budgets.splitlines()[0].split() == [
        "setting",
        *("at", "5", "feedback"),
        *("at", "10", "feedback"),
        *("at", "20", "feedback"),
    ]
    rows = {row[0]: " ".join(row[1:]) for row in table_rows(budgets)}
    # At 5: seed 0's first evaluation, seed 1 had none yet (its first came at 10), the running
    # seed 2 is there. At 10: the running seed has not used 10. At 20: the finished seeds hold.
    assert rows["label_mode=adaptive"] == "25% (0-50%) [2] 95% (90-100%) [2] 95% (90-100%) [2]"
    assert rows["label_mode=hard"] == "20% [1] 95% [1] -"

    assert main(["sweep-report", str(out), "--cross-episodes", "3", "--at-feedback", ""]) == 0
    assert "at 5 feedback" not in capsys.readouterr().out
    assert main(["sweep-report", str(out), "--at-feedback", "50,x"]) == 2
    assert "--at-feedback '50,x': 'x' is not a positive whole number" in capsys.readouterr().err


def test_an_archive_keeps_what_the_report_needs_and_counts_as_finished_trials(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], two_teachers: None
) -> None:
    out, dest = tmp_path / "out", tmp_path / "archive"
    spec = parse_spec({"grid": {"label_mode": ["adaptive"]}, "seeds": {"values": [0, 1]}})
    write_sweep(out, spec, tmp_path / "spec.toml")
    fake_trial(out / "trials/label_mode=adaptive-seed0", [(1000, 5, 0.5), (2000, 10, 0.9)], True)
    fake_trial(out / "trials/label_mode=adaptive-seed1", [(1000, 5, 0.0)], False)
    (out / "trials/label_mode=adaptive-seed0/checkpoint").mkdir()  # large: stays behind
    assert main(["sweep-report", str(out), "--cross-episodes", "3"]) == 0
    original = capsys.readouterr().out.split("\n\nreport:")[0]

    # The live report counts the running seed 1 at 5 feedback; the archive's, written from the
    # archived trials, does not.
    assert main(["sweep-report", str(out), "--at-feedback", "5", "--cross-episodes", "3"]) == 0
    assert "25% (0-50%) [2]" in capsys.readouterr().out
    assert main(["sweep-archive", str(out), str(dest), "--at-feedback", "5"]) == 0
    printed = capsys.readouterr().out
    assert "1 finished trials (label_mode=adaptive-seed0)" in printed
    assert "50% [1]" in printed and "50% [1]" in (dest / "report.txt").read_text()
    assert "[2]" not in (dest / "report.txt").read_text()
    kept = sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file())
    assert kept == [
        "curves.png",
        "report.txt",
        "sweep.json",
        "trials/label_mode=adaptive-seed0/config.json",
        "trials/label_mode=adaptive-seed0/cross_eval.json",
        "trials/label_mode=adaptive-seed0/metrics.jsonl",
    ]
    # The archive reports the same figures without the final model, and a sweep resumed from a
    # copy of it would run only the unfinished seed.
    assert main(["sweep-report", str(dest), "--cross-episodes", "3"]) == 0
    assert capsys.readouterr().out.split("\n\nreport:")[0] == original
    pending = [t.name for t in spec.trials() if not runner.is_finished(dest / "trials" / t.name)]
    assert pending == ["label_mode=adaptive-seed1"]

    # Refreshed in place when it is this sweep's archive; refused, untouched, when it is not.
    assert main(["sweep-archive", str(out), str(dest)]) == 0
    other = tmp_path / "other"
    other.mkdir()
    (other / "note.txt").write_text("mine")
    assert main(["sweep-archive", str(out), str(other)]) == 2
    assert "is not an archive of the sweep" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".partial")] == []
    assert [p.name for p in other.iterdir()] == ["note.txt"]


def test_an_archive_goes_on_from_a_sweep_that_pinned_an_old_default_and_keeps_its_trials(
    tmp_path: Path, two_teachers: None
) -> None:
    out, dest = tmp_path / "out", tmp_path / "archive"
    seeds = {"seeds": {"values": [0, 1]}, "grid": {"label_mode": ["adaptive"]}}
    write_sweep(out, parse_spec(seeds), tmp_path / "spec.toml")
    fake_trial(out / "trials/label_mode=adaptive-seed0", [(1000, 5, 0.9)], True)
    archive_sweep(out, dest)
    # OUT goes on under a spec whose [base] pins what seed 0 ran with (today's default here),
    # and its seed 0 is being trained on (unfinished) when seed 1 is archived.
    pinned = parse_spec({**seeds, "base": {"stage2_switch": TrainConfig().stage2_switch}})
    assert check_out(out, pinned, tmp_path / "pinned.toml") == ["base"]
    write_sweep(out, pinned, tmp_path / "pinned.toml")
    fake_trial(out / "trials/label_mode=adaptive-seed1", [(1000, 5, 0.8)], True)
    shutil.rmtree(out / "trials/label_mode=adaptive-seed0")
    fake_trial(out / "trials/label_mode=adaptive-seed0", [(1000, 5, 0.9)], False)
    assert archive_sweep(out, dest) == ["label_mode=adaptive-seed0", "label_mode=adaptive-seed1"]
    assert read_sweep(dest)["spec"]["base"] == {"stage2_switch": TrainConfig().stage2_switch}
    # An archive whose trials ran with another value than the pin is another sweep's.
    other = parse_spec({**seeds, "base": {"stage2_switch": 2.5}})
    write_sweep(out, other, tmp_path / "other.toml")
    with pytest.raises(UserError, match="is not an archive of the sweep"):
        archive_sweep(out, dest)


def test_a_spec_with_more_seeds_goes_on_in_the_same_folder_and_archive(
    tmp_path: Path, two_teachers: None
) -> None:
    out, dest = tmp_path / "out", tmp_path / "archive"
    grid = {"grid": {"label_mode": ["adaptive"]}}
    write_sweep(out, parse_spec({**grid, "seeds": {"values": [0]}}), tmp_path / "spec.toml")
    fake_trial(out / "trials/label_mode=adaptive-seed0", [(1000, 5, 0.9)], True)
    archive_sweep(out, dest)
    held = sorted(str(p) for p in out.rglob("*"))
    more = parse_spec({**grid, "seeds": {"values": [2, 0, 1]}})
    assert check_out(out, more, tmp_path / "more.toml") == ["seeds"]
    assert sorted(str(p) for p in out.rglob("*")) == held  # checking writes nothing
    # A seed dropped is another comparison, with or without seeds added.
    for values in ([1], [1, 2]):
        with pytest.raises(UserError, match="differs in seeds"):
            check_out(out, parse_spec({**grid, "seeds": {"values": values}}), tmp_path / "x.toml")
    write_sweep(out, more, tmp_path / "more.toml")
    fake_trial(out / "trials/label_mode=adaptive-seed1", [(1000, 5, 0.8)], True)
    # The archive of the one-seed sweep takes the new seed, and keeps the old.
    assert archive_sweep(out, dest) == ["label_mode=adaptive-seed0", "label_mode=adaptive-seed1"]
    assert read_sweep(dest)["spec"]["seeds"] == [2, 0, 1]


@pytest.mark.slow
def test_a_killed_sweep_resumes_without_rerunning_finished_trials(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """One sweep on a local Ray, killed and resumed (Ray starts twice: one test, for the suite's
    time): complete run directories, a report, and no finished trial trained again."""
    pytest.importorskip("ray")
    out = tmp_path / "out"
    grid = "[grid]\ntotal_steps = [500, 1000]\n[seeds]\nvalues = [0]\n"
    spec = write_spec(tmp_path, TINY_BASE + grid)
    short, long = (out / "trials" / f"total_steps={n}-seed0" for n in (500, 1000))
    command = [
        sys.executable,
        "-m",
        "custom_behaviors.cli",
        "sweep",
        str(spec),
        "--out",
        str(out),
        "--max-concurrent",
        "1",
        "--cross-episodes",
        "0",
    ]
    # Its own session: the kill takes the driver and the Ray it started, as a killed job would.
    sweep = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        deadline = time.monotonic() + 150
        while not (RunDirectory(short).metrics("summary") and (long / "checkpoint").is_dir()):
            assert sweep.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline, "the sweep took too long"
            time.sleep(0.3)
    finally:
        with contextlib.suppress(ProcessLookupError):  # already gone: the assertion says why
            os.killpg(sweep.pid, signal.SIGKILL)
        sweep.wait()
    assert not RunDirectory(long).metrics("summary"), "the long trial finished before the kill"
    short_metrics = (short / "metrics.jsonl").read_text()
    long_metrics = (long / "metrics.jsonl").read_text()

    resume = ["sweep", str(spec), "--out", str(out), "--cross-episodes", "1"]
    assert main(resume) == 0
    text = capsys.readouterr().out
    assert "1 already finished, 1 to run" in text
    # Each evaluation of a running trial is a line, so an hour-long trial shows its progress.
    assert "total_steps=1000-seed0: 1000 env steps, style success " in text
    assert (short / "metrics.jsonl").read_text() == short_metrics  # not trained again
    resumed = (long / "metrics.jsonl").read_text()
    assert resumed.startswith(long_metrics)  # the same run, appended to: resumed, not restarted
    for trial, steps in ((short, 500), (long, 1000)):
        for file in RUN_FILES:
            assert (trial / file).is_file(), (trial.name, file)
        run = RunDirectory.open(trial)
        assert run.config().threads == 1 and run.config().total_steps == steps
        assert [e["env_steps"] for e in run.metrics("eval")] == list(range(500, steps + 1, 500))
        assert run.metrics("summary")[-1]["env_steps"] == steps
    assert [row[:3] for row in table_rows(text)] == [
        ["total_steps=500", "1", "of"],
        ["total_steps=1000", "1", "of"],
    ]
    assert "final side_press" in text and "final tip_vertical" in text
    assert (out / "curves.png").is_file() and (out / "report.txt").is_file()
    # The trials are ordinary runs: `eval` works on one.
    assert main(["eval", str(long), "--episodes", "1"]) == 0
    capsys.readouterr()

    # Started again, a finished sweep trains nothing and starts no Ray.
    before = {p: p.read_bytes() for p in out.glob("trials/*/metrics.jsonl")}
    assert main(resume) == 0
    assert "2 already finished, 0 to run" in capsys.readouterr().out
    assert {p: p.read_bytes() for p in out.glob("trials/*/metrics.jsonl")} == before
    # A spec that pins in [base] what the trials ran with goes on with them, and says so.
    pin = f"confirm_after = {TrainConfig().confirm_after}\n"
    pinned = write_spec(tmp_path, TINY_BASE + pin + grid, "pinned.toml")
    assert main(["sweep", str(pinned), "--out", str(out), "--cross-episodes", "0"]) == 0
    text = capsys.readouterr().out
    assert "[base] differs from the one" in text and "2 already finished, 0 to run" in text
    assert read_sweep(out)["spec"]["base"]["confirm_after"] == TrainConfig().confirm_after
    assert {p: p.read_bytes() for p in out.glob("trials/*/metrics.jsonl")} == before


def test_a_running_trials_evaluation_is_one_line_naming_its_feedback() -> None:
    trial = {"name": "feedback=preferences-seed0", "settings": {"feedback": "preferences"}}
    result = {"env_steps": 35000.0, "style_success": 0.95, "feedback_used": 130.0}
    assert runner.evaluation_line(trial, result) == (
        "feedback=preferences-seed0: 35000 env steps, style success 95%, 130 preferences used"
    )
    old = {"name": "t-seed1", "settings": {}}  # no feedback setting: scores, as before it
    assert "25 scores used" in runner.evaluation_line(
        old, {"env_steps": 5000, "style_success": 0.0, "scores_used": 25}
    )


def test_a_finished_seed_holds_its_last_value_and_a_running_one_is_left_out() -> None:
    from custom_behaviors.sweep.curves import seed_band

    done = [{"env_steps": 5, "style_success": 1.0}]
    running = [{"env_steps": 5, "style_success": 0.0}, {"env_steps": 10, "style_success": 0.5}]
    slow = [{"env_steps": 5, "style_success": 0.0}]
    x, median, low, high = seed_band([done, running, slow], "env_steps", [True, False, False])
    assert list(x) == [5, 10]
    assert list(median) == [0.0, 0.75] and list(low) == [0.0, 0.5] and list(high) == [1.0, 1.0]


def run_figures(**overrides: object) -> dict[str, object]:
    """An evaluation's or a summary's figures as training logs them."""
    figures = dict(
        env_steps=5000,
        scores_used=25,
        feedback_used=25,
        feedback_kind="scores",
        wall_seconds=60.0,
        teacher="side_press",
        success=1.0,
        style_success=0.9,
        teacher_score=8.0,
    )
    return {**figures, **overrides}


def test_a_finished_trials_line_says_what_its_reward_ranks_first(tmp_path: Path) -> None:
    run = RunDirectory.create(tmp_path / "trial", TrainConfig(teacher="side_press"))
    run.log("summary", **run_figures())
    assert "its reward ranks" not in runner.result_line("t", run.path)  # none logged: none said
    run.log("summary", **run_figures(reference_first="hover", reference_first_score=0.8))
    line = runner.result_line("t", run.path)
    assert line.startswith("t: style success 90%") and line.endswith("ranks 'hover' first")


def test_the_report_says_what_the_final_rewards_rank_first(
    partial_sweep: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = partial_sweep
    assert main(["sweep-report", str(out), "--cross-episodes", "3"]) == 0
    assert "final reward ranks first" not in capsys.readouterr().out  # no trial logged it
    ranked = {"seed0": ("hover", 3.8, -0.25), "seed1": ("side_press style", 10.0, 0.5)}
    for seed, (group, score, fidelity) in ranked.items():
        figures = run_figures(
            env_steps=3000,
            reference_first=group,
            reference_first_score=score,
            reference_fidelity=fidelity,
        )
        RunDirectory(out / "trials" / f"label_mode=adaptive-{seed}").log("eval", **figures)
    assert main(["sweep-report", str(out), "--cross-episodes", "3"]) == 0
    text = capsys.readouterr().out.split("\n\n")[2]
    rows = {row[0]: " ".join(row[1:]) for row in table_rows(text)}
    # Finished seeds only: the running seed 2 and hard's running seed 0 logged none.
    assert (
        rows["label_mode=adaptive"]
        == "hover (1), side_press style (1) 6.9 (3.8-10.0) 0.12 (-0.25 to 0.50)"
    )
    assert rows["label_mode=hard"] == "- - -"
    assert "final reward ranks first:" in (out / "report.txt").read_text()


def test_a_trial_cut_before_its_first_checkpoint_starts_clean_and_keeps_the_cut_start(
    tmp_path: Path,
) -> None:
    from custom_behaviors.reward_learning.scoring_buffer import ScoringBuffer
    from custom_behaviors.sweep.trial import open_trainer

    path = tmp_path / "trials" / "base-seed0"
    config = TrainConfig.from_settings({"teacher": "side_press", "threads": 1})
    run = RunDirectory.create(path, config)
    with ScoringBuffer(run.scores_path) as buffer:  # a round's score, then the sweep was stopped
        trajectory = buffer.add_trajectory(np.zeros((3, 26)), np.zeros((3, 3)), {})
        buffer.record_score(trajectory, 4.0, "side_press")
    trainer = open_trainer(path, config)
    try:
        assert trainer.loop.scores_used == 0 and trainer.agent.num_timesteps == 0  # clean
    finally:
        trainer.close()
    aside = tmp_path / "trials" / "base-seed0.cut-start"
    with ScoringBuffer(aside / "scores.sqlite") as buffer:
        assert buffer.num_scores_given == 1  # set aside, not deleted
    assert (path / "config.json").is_file()
