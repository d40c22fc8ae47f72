"""Run ``python -m converters.cli ARGS`` in a fresh process forked from one that has imported it.

A new interpreter spends about 0.4 s of CPU importing sympy, numpy, scipy and
the package before a command starts; the suite runs the command line some 150
times.  :func:`run` gives each run a process of its own all the same: a fork
of a server process that imported everything once, with its own working
directory, environment, exit status, and standard streams that are the
caller's pipes (passed over a Unix socket), so a test sees exactly what
``subprocess.run(capture_output=True)`` shows of ``python -m converters.cli``.
The child runs ``converters/cli/__main__.py`` as ``-m`` does and exits through
the interpreter's normal shutdown (atexit handlers, thread joins, flushes).

What a fork cannot reproduce is interpreter start-up itself: a run whose
``PYTHON*`` variables differ from the server's (a ``sitecustomize`` on
``PYTHONPATH``, say) gets a new interpreter, and so does ``serve``.
"""

from __future__ import annotations

import json
import os
import runpy
import signal
import socket
import struct
import subprocess
import sys
import threading

#: Imported by the server before it forks: what the commands import, costliest first.
PRELOAD = ("sympy", "numpy", "scipy.integrate", "scipy.optimize", "scipy.sparse.linalg",
           "lxml.etree", "converters.cli", "converters.cli.convert", "converters.analysis",
           "converters.registry", "converters.plan", "converters.emitters.python",
           "converters.emitters.matlab", "converters.emitters.octave",
           "converters.emitters.modelica", "converters.emitters.modelica_equations",
           "converters.emitters.fmu", "converters.verify.verifier", "converters.cli.validate",
           "converters.cli.analyze", "converters.cli.check", "converters.cli.verify")


# ------------------------------------------------------------------ the server side

def _send(sock: socket.socket, message: dict) -> None:
    data = json.dumps(message).encode()
    sock.sendall(struct.pack("!I", len(data)) + data)


def _recv_exact(sock: socket.socket, size: int) -> bytes:
    chunks, left = [], size
    while left:
        chunk = sock.recv(left)
        if not chunk:
            raise EOFError("the other side closed the socket")
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def _serve(sock: socket.socket) -> tuple[dict, list[int]]:
    """Answer requests until the socket closes; return (request, fds) only in a forked child."""
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(sock, 1 << 20, 3)
        except OSError:
            sys.exit(0)
        if not data:
            sys.exit(0)
        request = json.loads(data)
        pid = os.fork()
        if pid == 0:
            return request, fds
        for fd in fds:
            os.close(fd)
        _send(sock, {"pid": pid})
        _, status = os.waitpid(pid, 0)
        code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        _send(sock, {"returncode": code})


def _become(request: dict, fds: list[int], sock: socket.socket) -> None:
    """Turn this forked child into ``python -m converters.cli ARGS`` run as requested."""
    sock.close()
    for target, fd in enumerate(fds):
        os.dup2(fd, target)
        os.close(fd)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    sys.path[0] = os.getcwd()  # what ``-m`` puts first
    sys.argv = ["-m", *request["args"]]


def main() -> None:
    """Server: import :data:`PRELOAD`, then fork one child per request on fd 3."""
    import importlib

    sys.path[0] = os.getcwd()  # not tests/: the server imports as ``-m`` from the root would
    for name in PRELOAD:
        importlib.import_module(name)
    import gc

    gc.freeze()  # the children never traverse, hence never copy, what the server imported
    sock = socket.socket(fileno=int(sys.argv[1]))
    request, fds = _serve(sock)
    _become(request, fds, sock)
    runpy.run_module("converters.cli", run_name="__main__", alter_sys=True)


# ------------------------------------------------------------------ the caller's side

def _startup_env(env: dict[str, str]) -> dict[str, str]:
    """The variables a started interpreter reads before any command runs."""
    return {k: v for k, v in env.items() if k.startswith("PYTHON")}


class ForkServer:
    """A server process and the socket to it; :meth:`shared` keeps one per test process."""

    _shared: ForkServer | None = None

    @classmethod
    def shared(cls, root: str, env: dict[str, str]) -> ForkServer:
        """Return this process's server, started on first use (again if it has died)."""
        if cls._shared is None or cls._shared.process.poll() is not None:
            cls._shared = cls(root, env)
        return cls._shared

    def __init__(self, root: str, env: dict[str, str]):
        self.env = dict(env)
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        self.process = subprocess.Popen(
            [sys.executable, __file__, str(theirs.fileno())], cwd=root, env=env,
            pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        theirs.close()
        self.sock = ours
        self.lock = threading.Lock()

    def serves(self, env: dict[str, str]) -> bool:
        """Whether a run with ``env`` starts as this server's interpreter did."""
        return self.process.poll() is None and _startup_env(env) == _startup_env(self.env)

    def run(self, args: list[str], cwd: str, env: dict[str, str], stdin: bytes | None,
            timeout: float) -> subprocess.CompletedProcess:
        """Run the command line in a forked child, as ``subprocess.run`` would run it."""
        with self.lock:
            return self._run(args, cwd, env, stdin, timeout)

    def _run(self, args, cwd, env, stdin, timeout) -> subprocess.CompletedProcess:
        in_r, in_w = os.pipe() if stdin is not None else (os.dup(0), None)
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        request = json.dumps({"args": args, "cwd": cwd, "env": env}).encode()
        try:
            socket.send_fds(self.sock, [request], [in_r, out_w, err_w])
        finally:
            for fd in (in_r, out_w, err_w):
                os.close(fd)
        captured: dict[int, bytes] = {}

        def drain(fd: int) -> None:
            with open(fd, "rb") as stream:
                captured[fd] = stream.read()

        def feed() -> None:
            with open(in_w, "wb") as stream:
                try:
                    stream.write(stdin)
                except BrokenPipeError:
                    pass

        threads = [threading.Thread(target=drain, args=(fd,), daemon=True)
                   for fd in (out_r, err_r)]
        if in_w is not None:
            threads.append(threading.Thread(target=feed, daemon=True))
        for thread in threads:
            thread.start()
        self.sock.settimeout(timeout)
        pid = None
        try:
            pid = self._answer()["pid"]
            code = self._answer()["returncode"]
        except TimeoutError:
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
                self.sock.settimeout(None)
                self._answer()
            raise subprocess.TimeoutExpired(["-m", "converters.cli", *args], timeout) from None
        finally:
            self.sock.settimeout(None)
        for thread in threads:
            thread.join()
        return subprocess.CompletedProcess(["-m", "converters.cli", *args], code,
                                           captured[out_r], captured[err_r])

    def _answer(self) -> dict:
        (size,) = struct.unpack("!I", _recv_exact(self.sock, 4))
        return json.loads(_recv_exact(self.sock, size))


if __name__ == "__main__":
    main()
