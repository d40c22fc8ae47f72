"""Tools started in a session of their own still die with the process that started them.

A tool runs in a session of its own so that a time-limit kill of its group
reaches everything it started.  That also takes it out of the starter's
session: when the starter is killed outright (the service kills a verification
job's whole session at the job's time limit), nothing kills the tool, which
runs on in the job's deleted scratch.  Linux's parent-death signal closes the
gap: the kernel sends SIGKILL to the tool when the thread that started it
ends.  ``setpriv`` (util-linux) sets it just before it executes the tool;
setting it from Python between fork and exec would need ``preexec_fn``, which
is not safe in a process with threads, as the verifier's runners are.  A
child forked without exec (a fork server's run) sets the signal itself, with
:func:`parent_death_signal`.
"""

from __future__ import annotations

import functools
import os
import shutil
import signal
import sys
from collections.abc import Callable


@functools.cache
def _setpriv() -> str | None:
    if not sys.platform.startswith("linux"):
        return None
    return shutil.which("setpriv")


def dies_with_parent(argv: list[str]) -> list[str]:
    """Return ``argv`` so that its process gets SIGKILL when its starting thread ends.

    The starting thread must wait for the process (as ``subprocess.run`` and
    a ``Popen`` followed by ``wait`` in the same thread do): the signal is sent
    when that thread ends, not the whole process.  Where ``setpriv`` is absent
    (not Linux, or util-linux not installed) ``argv`` is returned unchanged.
    """
    setpriv = _setpriv()
    if setpriv is None:
        return list(argv)
    return [setpriv, "--pdeathsig", "KILL", "--", *argv]


def parent_death_signal() -> Callable[[int], None]:
    """Return what a child forked from ``parent`` (no exec) calls to get SIGKILL when it ends.

    ``ctypes`` is loaded here, in the parent, so that the child only makes
    the prctl call; where prctl is missing (not Linux) the call does nothing.
    A child whose parent ended before the call exits at once.
    """
    if not sys.platform.startswith("linux"):
        return lambda parent: None
    try:
        import ctypes

        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return lambda parent: None
    set_parent_death_signal = 1  # PR_SET_PDEATHSIG, <linux/prctl.h>

    def die_with(parent: int) -> None:
        prctl(set_parent_death_signal, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:
            os._exit(1)

    return die_with
