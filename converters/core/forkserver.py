"""Run Python programs in processes forked from a server that has imported their modules.

A new interpreter spends about half a second of CPU importing sympy, numpy and
scipy before it does anything, which is most of the time of a small model's
run.  A fork server imports them once; each run is then a fork of it: a
process of its own, with the caller's working directory, environment,
standard streams (the caller's pipes, passed over a Unix socket) and exit
status.  The verifier runs emitted Python scripts this way
(:mod:`converters.verify.python_server`), and the tests the command line.

The protocol, on a stream socket pair: the caller sends a JSON request with
three file descriptors (stdin, stdout, stderr); the server forks, answers
``{"pid": N}`` and, when the child has ended, ``{"returncode": N}`` (minus the
signal for a killed child).  The child turns itself into the run with
:func:`become` and runs the program in its own way.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from converters.core.orphans import parent_death_signal


def send(sock: socket.socket, message: dict[str, Any]) -> None:
    """Send one length-prefixed JSON message."""
    data = json.dumps(message).encode()
    sock.sendall(struct.pack("!I", len(data)) + data)


def receive(sock: socket.socket) -> dict[str, Any]:
    """Receive one length-prefixed JSON message."""

    def exactly(size: int) -> bytes:
        chunks, left = [], size
        while left:
            chunk = sock.recv(left)
            if not chunk:
                raise EOFError("the fork server closed its socket")
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)

    (size,) = struct.unpack("!I", exactly(4))
    return json.loads(exactly(size))


@contextmanager
def exit_if_abandoned(sock: socket.socket) -> Iterator[None]:
    """While the server gets ready (its imports take seconds), exit if the caller goes away.

    A caller killed at its limit (a verification job at its time limit) closes
    its end: a server still importing would otherwise outlive it by those
    seconds.  A thread waits for the socket's hang-up alone, not its data, so
    a request sent meanwhile stays for :func:`serve`; it is joined before the
    server forks anything.
    """
    import select

    ready = threading.Event()

    def watch() -> None:
        poller = select.poll()
        poller.register(sock.fileno(), getattr(select, "POLLRDHUP", 0) | select.POLLHUP)
        while not ready.is_set():
            if poller.poll(100):
                os._exit(0)

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        yield
    finally:
        ready.set()
        watcher.join()


def serve(sock: socket.socket) -> tuple[dict[str, Any], list[int]]:
    """Fork one child per request until the socket closes; return (request, fds) in a child.

    The server process itself exits when the caller closes its end, and each
    child ends with the server, whatever ends it: a server killed outright, or
    ending on an error as its caller went, could not kill the run it waited
    for (:func:`converters.core.orphans.parent_death_signal`).
    """
    server = os.getpid()
    die_with_parent = parent_death_signal()
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(sock, 1 << 20, 3)
        except OSError:
            sys.exit(0)
        if not data:
            sys.exit(0)
        pid = os.fork()
        if pid == 0:
            sock.close()
            die_with_parent(server)
            return json.loads(data), fds
        for fd in fds:
            os.close(fd)
        try:
            send(sock, {"pid": pid})
            status = _wait_unless_abandoned(pid, sock)
        except OSError:  # the caller went between its request and the answer
            _kill(pid)
            sys.exit(0)
        code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        try:
            send(sock, {"returncode": code})
        except OSError:
            sys.exit(0)


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass


def _wait_unless_abandoned(pid: int, sock: socket.socket) -> int:
    """Wait for child ``pid``; if the caller goes away meanwhile, kill the child and exit.

    A caller killed at its limit (a verification job at its time limit) closes
    the socket: its run must not go on alone, outliving it.  The caller sends
    nothing while a run is on, so a readable socket is its end.
    """
    import select

    try:
        pidfd = os.pidfd_open(pid)
    except (AttributeError, OSError):  # no pidfd (not Linux 5.3+): poll the child
        pidfd = None
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return status
            watched = [sock.fileno()] if pidfd is None else [sock.fileno(), pidfd]
            readable, _, _ = select.select(watched, [], [], 0.05 if pidfd is None else None)
            if sock.fileno() in readable and not sock.recv(1, socket.MSG_PEEK):
                _kill(pid)
                sys.exit(0)
    finally:
        if pidfd is not None:
            os.close(pidfd)


def become(request: dict[str, Any], fds: list[int]) -> None:
    """Give this forked child the request's streams, working directory and environment."""
    for target, fd in enumerate(fds):
        os.dup2(fd, target)
        os.close(fd)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])


class ForkServer:
    """A server process, started as ``command FD``, and the socket to it.

    Parameters
    ----------
    command : list of str
        The server's command line; the socket's file descriptor is appended.
    env : dict
        The server's environment.
    cwd : str, optional
        The server's working directory.
    """

    def __init__(self, command: list[str], env: dict[str, str], cwd: str | None = None):
        self.env = dict(env)
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        self.process = subprocess.Popen(
            [*command, str(theirs.fileno())],
            cwd=cwd,
            env=env,
            pass_fds=[theirs.fileno()],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        theirs.close()
        self.sock = ours
        self.lock = threading.Lock()

    def alive(self) -> bool:
        """Whether the server still runs."""
        return self.process.poll() is None

    def close(self) -> None:
        """Close the socket, so that the server exits, and wait for it."""
        self.sock.close()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()

    def call(
        self, request: dict[str, Any], shown: list[str], stdin: bytes | None, timeout: float | None
    ) -> subprocess.CompletedProcess[bytes]:
        """Run ``request`` in a fork and capture its output, as ``subprocess.run`` would.

        ``shown`` is the command line the result and a ``TimeoutExpired`` name;
        without ``stdin`` the child reads nothing (``/dev/null``).
        """
        with self.lock:
            return self._call(request, shown, stdin, timeout)

    def _call(
        self, request: dict[str, Any], shown: list[str], stdin: bytes | None, timeout: float | None
    ) -> subprocess.CompletedProcess[bytes]:
        if stdin is None:
            in_r, in_w = os.open(os.devnull, os.O_RDONLY), None
        else:
            in_r, in_w = os.pipe()
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        try:
            socket.send_fds(self.sock, [json.dumps(request).encode()], [in_r, out_w, err_w])
        finally:
            for fd in (in_r, out_w, err_w):
                os.close(fd)
        captured: dict[int, bytes] = {}

        def drain(fd: int) -> None:
            with open(fd, "rb") as stream:
                captured[fd] = stream.read()

        def feed(fd: int, data: bytes) -> None:
            with open(fd, "wb") as stream:
                try:
                    stream.write(data)
                except BrokenPipeError:
                    pass

        threads = [threading.Thread(target=drain, args=(fd,), daemon=True) for fd in (out_r, err_r)]
        if in_w is not None and stdin is not None:
            threads.append(threading.Thread(target=feed, args=(in_w, stdin), daemon=True))
        for thread in threads:
            thread.start()
        pid = None
        self.sock.settimeout(timeout)
        try:
            pid = receive(self.sock)["pid"]
            code = receive(self.sock)["returncode"]
        except TimeoutError:
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
                self.sock.settimeout(None)
                receive(self.sock)
            raise subprocess.TimeoutExpired(shown, timeout or 0.0) from None
        finally:
            self.sock.settimeout(None)
        for thread in threads:
            thread.join()
        return subprocess.CompletedProcess(shown, code, captured[out_r], captured[err_r])
