"""A tool in a session of its own dies with the process that started it (core/orphans.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from converters.core.orphans import dies_with_parent

STARTER = textwrap.dedent(
    """
    import subprocess, sys, threading
    from converters.core.orphans import dies_with_parent

    def run():  # started from a thread, as the verifier's runners start octave-cli
        tool = subprocess.Popen(
            {argv}, start_new_session=True, stdin=subprocess.DEVNULL
        )
        print(tool.pid, flush=True)
        tool.wait()

    threading.Thread(target=run).start()
    """
)


def _command(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/comm") as comm:
            return comm.read().strip()
    except FileNotFoundError:
        return ""


def _gone(pid: int, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as stat:
                if stat.read().rpartition(")")[2].split()[0] in ("Z", "X"):
                    return True
        except FileNotFoundError:
            return True
        time.sleep(0.05)
    return False


@pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="the parent-death signal is Linux's"
)
@pytest.mark.parametrize("guarded", [True, False], ids=["guarded", "unguarded"])
def test_a_tool_in_its_own_session_dies_with_its_killed_starter(guarded: bool) -> None:
    argv = dies_with_parent(["sleep", "600"]) if guarded else ["sleep", "600"]
    starter = subprocess.Popen(
        [sys.executable, "-c", STARTER.format(argv=argv)], stdout=subprocess.PIPE, text=True
    )
    tool = int(starter.stdout.readline())
    try:
        # Kill the starter only once the tool runs: setpriv sets the signal before it executes
        # the tool, and a parent that died before that moment is not watched (a window of a
        # millisecond after the start, which a kill at a time limit does not hit).
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and _command(tool) != "sleep":
            time.sleep(0.01)
        starter.send_signal(signal.SIGKILL)  # as the service kills a job at its time limit
        starter.wait()
        # Unguarded, the tool outlives its starter: what the guard is for.
        assert _gone(tool, 5 if guarded else 1) is guarded
    finally:
        try:
            os.kill(tool, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_without_setpriv_the_command_is_unchanged(monkeypatch) -> None:
    from converters.core import orphans

    monkeypatch.setattr(orphans.shutil, "which", lambda name: None)
    orphans._setpriv.cache_clear()
    try:
        assert dies_with_parent(["octave-cli", "x.m"]) == ["octave-cli", "x.m"]
    finally:
        orphans._setpriv.cache_clear()
