"""Run emitted Python scripts in processes forked from one that has imported numpy and scipy.

``python model.py --csv out.csv`` spends about 0.5 s of CPU importing numpy
and scipy before it integrates anything, which is most of the time of a small
model: ``bgconvert check`` of a corpus paid it once per model.  A
:class:`PythonServer` imports them once; each script then runs in a fork of it,
a process of its own with the script's directory, environment, arguments,
standard streams and exit status, run as ``__main__`` the way ``python
model.py`` runs it, and ending through the interpreter's normal shutdown.

A fork cannot reproduce what a new interpreter does before the script starts,
so :func:`forkable` sends to a new interpreter any script whose directory holds
a module named like one the server has imported or like a standard module:
there, a fresh ``python model.py`` could import that file instead, and the fork
would hide it.
"""

from __future__ import annotations

import atexit
import io
import json
import os
import runpy
import signal
import socket
import struct
import subprocess
import sys
import threading
from pathlib import Path

#: What emitted Python scripts import (converters.emitters.python), imported once.
PRELOAD = ("numpy", "scipy.integrate", "scipy.sparse", "scipy.sparse.linalg", "scipy.optimize")


def _send(sock: socket.socket, message: dict) -> None:
    data = json.dumps(message).encode()
    sock.sendall(struct.pack("!I", len(data)) + data)


def _receive(sock: socket.socket) -> dict:
    def exactly(size: int) -> bytes:
        data = b""
        while len(data) < size:
            chunk = sock.recv(size - len(data))
            if not chunk:
                raise EOFError("the Python server closed its socket")
            data += chunk
        return data

    (size,) = struct.unpack("!I", exactly(4))
    return json.loads(exactly(size))


def _serve(sock: socket.socket) -> tuple[dict, list[int]]:
    """Fork one child per request until the socket closes; return only in a child."""
    while True:
        try:
            data, fds, _, _ = socket.recv_fds(sock, 1 << 20, 3)
        except OSError:
            sys.exit(0)
        if not data:
            sys.exit(0)
        pid = os.fork()
        if pid == 0:
            return json.loads(data), fds
        for fd in fds:
            os.close(fd)
        _send(sock, {"pid": pid})
        _, status = os.waitpid(pid, 0)
        code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
        _send(sock, {"returncode": code})


def main() -> None:
    """The server: import :data:`PRELOAD`, then run one script per request in a fork."""
    import gc
    import importlib

    del sys.path[0]  # this module's directory: nothing a script would see
    for name in PRELOAD:
        importlib.import_module(name)
    gc.freeze()  # the children never traverse, hence never copy, what was imported here
    sock = socket.socket(fileno=int(sys.argv[1]))
    request, fds = _serve(sock)
    sock.close()
    for target, fd in enumerate(fds):
        os.dup2(fd, target)
        os.close(fd)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    script = os.path.abspath(request["script"])
    sys.path.insert(0, os.path.dirname(script))
    sys.argv = [request["script"], *request["args"]]
    runpy.run_path(script, run_name="__main__")


def forkable(script: Path) -> bool:
    """Whether ``script`` runs in a fork as it would in a new interpreter (module docstring)."""
    taken = set(sys.stdlib_module_names) | {name.partition(".")[0] for name in PRELOAD}
    taken |= {"scipy", "numpy"}
    for entry in script.parent.iterdir():
        name = entry.stem if entry.suffix in (".py", ".pyc", ".so") else entry.name
        if name in taken or name.partition(".")[0] in taken:
            return False
    return True


class PythonServer:
    """A server process and the socket to it; :func:`shared` keeps one per process."""

    def __init__(self, env: dict[str, str]):
        self.env = dict(env)
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_STREAM)
        self.process = subprocess.Popen(
            [sys.executable, "-m", "converters.verify.python_server", str(theirs.fileno())],
            env=env, pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        theirs.close()
        self.sock = ours
        self.lock = threading.Lock()

    def close(self) -> None:
        """Close the socket, so the server exits, and wait for it."""
        self.sock.close()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()

    def alive(self) -> bool:
        """Whether the server still answers."""
        return self.process.poll() is None

    def run(self, script: str, args: list[str], cwd: Path, env: dict[str, str],
            timeout: float | None, text: bool = True) -> subprocess.CompletedProcess:
        """Run ``python script ARGS`` in a fork, as ``subprocess.run(capture_output=True,
        text=text, timeout=timeout)`` would; raise ``subprocess.TimeoutExpired`` likewise."""
        with self.lock:
            return self._run(script, args, cwd, env, timeout, text)

    def _run(self, script, args, cwd, env, timeout, text) -> subprocess.CompletedProcess:
        devnull = os.open(os.devnull, os.O_RDONLY)
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        request = {"script": script, "args": args, "cwd": str(cwd), "env": env}
        try:
            socket.send_fds(self.sock, [json.dumps(request).encode()], [devnull, out_w, err_w])
        finally:
            for fd in (devnull, out_w, err_w):
                os.close(fd)
        captured: dict[int, bytes] = {}

        def drain(fd: int) -> None:
            with open(fd, "rb") as stream:
                captured[fd] = stream.read()

        readers = [threading.Thread(target=drain, args=(fd,), daemon=True)
                   for fd in (out_r, err_r)]
        for reader in readers:
            reader.start()
        pid = None
        self.sock.settimeout(timeout)
        try:
            pid = _receive(self.sock)["pid"]
            code = _receive(self.sock)["returncode"]
        except TimeoutError:
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
                self.sock.settimeout(None)
                _receive(self.sock)
            raise subprocess.TimeoutExpired([sys.executable, script, *args], timeout) from None
        finally:
            self.sock.settimeout(None)
        for reader in readers:
            reader.join()
        out, err = captured[out_r], captured[err_r]
        if text:  # decoded with universal newlines, as subprocess does
            out, err = (io.TextIOWrapper(io.BytesIO(b)).read() for b in (out, err))
        return subprocess.CompletedProcess([sys.executable, script, *args], code, out, err)


_SHARED: dict[int, PythonServer] = {}


def shared(env: dict[str, str]) -> PythonServer | None:
    """Return this process's server for ``env`` (started on first use), or None for a new
    interpreter when ``env`` would start Python differently from the server."""
    server = _SHARED.get(os.getpid())
    if server is None or not server.alive():
        server = _SHARED[os.getpid()] = PythonServer(env)
        atexit.register(server.close)
    startup = {k: v for k, v in env.items() if k.startswith(("PYTHON", "OMP_", "OPENBLAS_",
                                                              "MKL_"))}
    theirs = {k: v for k, v in server.env.items() if k.startswith(("PYTHON", "OMP_",
                                                                   "OPENBLAS_", "MKL_"))}
    return server if startup == theirs else None


if __name__ == "__main__":
    main()
