"""The busy-machine note: given only when --threads asks for more cores than other work leaves."""

from __future__ import annotations

import subprocess
import sys

from custom_behaviors.training.thread_advice import busy_cores, busy_machine_note


def test_a_quiet_machine_or_one_thread_gets_no_note() -> None:
    assert busy_machine_note(2, busy=0.3, cores=2) is None
    assert busy_machine_note(1, busy=2.0, cores=2) is None
    assert busy_machine_note(2, busy=1.4, cores=4) is None
    assert busy_machine_note(2, busy=None, cores=2) is None  # unreadable: no guess


def test_threads_beside_other_work_are_told_what_to_give_instead() -> None:
    note = busy_machine_note(2, busy=1.0, cores=2)
    assert note is not None and "~1.0 of this machine's 2 cores" in note and "--threads 1" in note
    assert "--threads 3" in (busy_machine_note(8, busy=5.0, cores=8) or "")


def test_a_busy_loop_shows_up_as_a_busy_core() -> None:
    quiet = busy_cores()
    loop = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        busy = busy_cores(0.5)
    finally:
        loop.kill()
        loop.wait()
    assert quiet is not None and busy is not None
    assert busy >= 0.7  # the loop holds a core; others may add more
