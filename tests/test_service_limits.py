"""The service's limits against a live server with small ones: body size and time, header
time, connections per client, the bodies held in flight, conversion time, workers that die,
the queue, and the bounds of jobs."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT
from service_live import check_error, live_server, processes_in_scratch, workers

sys.path.insert(0, str(ROOT / "benchmarks"))
from chain import chain_xml  # noqa: E402

sys.path.remove(str(ROOT / "benchmarks"))

DC_MOTOR = ROOT / "corpus" / "dc_motor" / "dc_motor.xml"
V8 = ROOT / "corpus" / "ic_engine_v8" / "ic_engine_v8.xml"
MAX_BYTES = 4_000_000
MAX_INFLIGHT = 8_000_000
TIMEOUT = 2
BODY_TIMEOUT = 6
HEADER_TIMEOUT = 2
CONNECTIONS = 6
VERIFY_TIMEOUT = 4
JOB_TTL = 8
#: Far more than TIMEOUT: 5000 cells (10,000 states) to an FMU takes tens of seconds
#: (analysis, then gcc); the worker is killed after TIMEOUT, so it costs no more than that.
SLOW = {"model": chain_xml(5000), "filename": "chain5000.xml", "to": "fmu"}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with live_server(
        tmp_path_factory.mktemp("limits"),
        "--workers",
        "1",
        "--queue",
        "1",
        "--timeout",
        str(TIMEOUT),
        "--max-bytes",
        str(MAX_BYTES),
        "--max-inflight",
        str(MAX_INFLIGHT),
        "--body-timeout",
        str(BODY_TIMEOUT),
        "--header-timeout",
        str(HEADER_TIMEOUT),
        "--client-connections",
        str(CONNECTIONS),
        "--max-jobs",
        "2",
        "--max-results",
        "2",
        "--job-ttl",
        str(JOB_TTL),
        "--verify-timeout",
        str(VERIFY_TIMEOUT),
    ) as live:
        yield live


@pytest.fixture(autouse=True)
def _clean_scratch(server):
    yield
    server.wait_idle()
    # A killed worker or job is cleaned up by the server after the answer: give it time,
    # then require that nothing is left.
    deadline = time.monotonic() + 30
    while server.scratch_entries() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert server.scratch_entries() == [], "a request left its scratch directory behind"
    assert processes_in_scratch(server) == []


def _dc_motor(**extra) -> dict:
    return {"model": DC_MOTOR.read_text(), "filename": "dc_motor.xml", **extra}


def _converts(server) -> None:
    answer = server.post_json("/convert", _dc_motor(to="python"))
    assert answer.status == 200, answer.body[:1000]
    assert "dc_motor.py" in answer.json()["files"]


def _raw(server, head: bytes) -> socket.socket:
    sock = socket.create_connection((server.host, server.port), timeout=60)
    sock.sendall(head)
    return sock


def _read_answer(sock: socket.socket) -> tuple[int, dict]:
    data = b""
    while b"\r\n\r\n" not in data or len(data) < _expected_length(data):
        chunk = sock.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    status = int(head.split()[1])
    return status, json.loads(body)


def _expected_length(data: bytes) -> int:
    head, _, _ = data.partition(b"\r\n\r\n")
    for line in head.split(b"\r\n")[1:]:
        name, _, value = line.partition(b":")
        if name.strip().lower() == b"content-length":
            return len(head) + 4 + int(value)
    return 0


def _post_head(length: int | None) -> bytes:
    size = (
        f"Content-Length: {length}\r\n" if length is not None else "Transfer-Encoding: chunked\r\n"
    )
    return (
        f"POST /convert HTTP/1.1\r\nHost: localhost\r\nContent-Type: application/json\r\n{size}\r\n"
    ).encode()


# ------------------------------------------------------------------ the body


def test_a_declared_200_megabyte_body_is_refused_before_it_is_sent(server) -> None:
    sock = _raw(server, _post_head(200 * 1024 * 1024))
    try:
        status, body = _read_answer(sock)
    finally:
        sock.close()
    assert status == 413
    assert body["error"]["code"] == "too_large"
    assert str(MAX_BYTES) in body["error"]["message"]
    _converts(server)


def test_a_chunked_body_is_refused_as_soon_as_it_passes_the_limit(server) -> None:
    sock = _raw(server, _post_head(None))
    try:
        chunk = b"x" * 65536
        for _ in range(MAX_BYTES // len(chunk) + 2):  # past the limit, and no final chunk
            sock.sendall(f"{len(chunk):x}\r\n".encode() + chunk + b"\r\n")
        status, body = _read_answer(sock)
    finally:
        sock.close()
    assert status == 413 and body["error"]["code"] == "too_large"
    _converts(server)


def test_slow_bodies_hold_no_place_and_are_cut_at_the_body_time_limit(server) -> None:
    # One worker and a queue of one: clients that never finish their bodies (slowloris)
    # hold no place, so an honest request is served meanwhile; the slow ones get a 408.
    slow = [_raw(server, _post_head(1000) + b'{"model": ') for _ in range(3)]
    try:
        time.sleep(0.5)
        assert server.get("/healthz").json()["admitted"] == 0
        _converts(server)
        t0 = time.monotonic()
        answers = [_read_answer(sock) for sock in slow]
        assert time.monotonic() - t0 < BODY_TIMEOUT + 10
    finally:
        for sock in slow:
            sock.close()
    for status, body in answers:
        assert status == 408 and body["error"]["code"] == "body_timeout"


def test_headers_that_do_not_come_are_cut_at_the_header_time_limit(server) -> None:
    started = _raw(server, b"POST /convert HTTP/1.1\r\nHost: localhost\r\nContent-Ty")
    silent = _raw(server, b"")
    try:
        t0 = time.monotonic()
        status, body = _read_answer(started)
        assert status == 408 and body["error"]["code"] == "header_timeout"
        assert f"{HEADER_TIMEOUT} s" in body["error"]["message"]
        assert silent.recv(100) == b""  # a connection that sent nothing is closed, no answer
        assert time.monotonic() - t0 < HEADER_TIMEOUT + 10
        assert started.recv(100) == b""
    finally:
        started.close()
        silent.close()
    _converts(server)


def test_one_client_holds_a_bounded_number_of_connections(server) -> None:
    held = [_raw(server, b"") for _ in range(CONNECTIONS)]
    try:
        time.sleep(0.3)
        extra = _raw(server, b"GET /healthz HTTP/1.1\r\nHost: localhost\r\n\r\n")
        status, body = _read_answer(extra)
        extra.close()
        assert status == 503 and body["error"]["code"] == "busy"
        assert f"{CONNECTIONS} connections" in body["error"]["message"]
    finally:
        for sock in held:
            sock.close()
    deadline = time.monotonic() + 10
    while True:  # the server sees the closed connections go
        try:
            if server.get("/healthz").status == 200:
                break
        except OSError:
            pass
        assert time.monotonic() < deadline
        time.sleep(0.1)


def test_the_bodies_the_server_holds_are_bounded(server) -> None:
    # Three clients each send most of a 3.9 MB body: 7.5 MB held, under the 8 MB bound.
    size = 3_900_000
    senders = [_raw(server, _post_head(size) + b"x" * 2_500_000) for _ in range(3)]
    try:
        deadline = time.monotonic() + 10
        while server.get("/healthz").json()["limits"]["inflight"] < 7_000_000:
            assert time.monotonic() < deadline
            time.sleep(0.05)
        # A fourth that says it brings 3.9 MB more is refused before its body is read.
        fourth = _raw(server, _post_head(size))
        status, body = _read_answer(fourth)
        fourth.close()
        assert status == 503 and body["error"]["code"] == "busy"
        assert "holds" in body["error"]["message"] and "MiB" in body["error"]["message"]
        # One that brings no length is counted as it comes, and refused when it would pass.
        chunked = _raw(server, _post_head(None))
        chunk = b"y" * 65536
        try:
            for _ in range(40):
                chunked.sendall(f"{len(chunk):x}\r\n".encode() + chunk + b"\r\n")
        except OSError:
            pass  # the server answered and closed before the last chunks
        status, body = _read_answer(chunked)
        chunked.close()
        assert status == 503 and body["error"]["code"] == "busy"
    finally:
        for sock in senders:
            sock.close()
    deadline = time.monotonic() + 10
    while server.get("/healthz").json()["limits"]["inflight"]:
        assert time.monotonic() < deadline, "the bodies of closed connections are still held"
        time.sleep(0.05)
    _converts(server)


def test_a_full_queue_is_a_503_that_says_what_is_running(server) -> None:
    # Two conversions that run to the time limit take the worker and the one queue place.
    answers: list = []
    threads = [
        threading.Thread(target=lambda: answers.append(server.post_json("/convert", SLOW)))
        for _ in range(2)
    ]
    for thread in threads:
        thread.start()
    deadline = time.monotonic() + 60
    while (health := server.get("/healthz").json())["admitted"] < 2:
        assert time.monotonic() < deadline, health
        time.sleep(0.05)
    busy = server.post_json("/convert", _dc_motor(to="python"))
    error = check_error(busy, 503, "busy")
    assert busy.headers["retry-after"].isdigit()
    assert "1 conversion is running and 1 waiting" in error["message"], error["message"]
    for thread in threads:
        thread.join(120)
    assert sorted(a.status for a in answers) == [422, 422]
    _converts(server)


# ------------------------------------------------------------------ the conversion time limit


def test_a_conversion_past_the_time_limit_is_killed_and_the_next_succeeds(server) -> None:
    before = server.get("/healthz").json()["killed_at_time_limit"]
    (worker,) = workers(server)
    # With one worker the server still serves while the killed one is replaced: /healthz
    # (a load balancer's check) never says otherwise.
    polled: list[int] = []
    polling = threading.Event()

    def poll() -> None:
        while not polling.is_set():
            polled.append(server.get("/healthz").status)
            time.sleep(0.02)

    poller = threading.Thread(target=poll)
    poller.start()
    try:
        t0 = time.monotonic()
        error = check_error(server.post_json("/convert", SLOW), 422, "time_limit")
        assert time.monotonic() - t0 < TIMEOUT + 10
        _converts(server)  # waits for the fresh worker
    finally:
        polling.set()
        poller.join()
    assert f"{TIMEOUT} s" in error["message"] and '"job": true' in error["message"]
    assert polled and set(polled) == {200}, polled
    health = server.wait_idle()
    assert health["killed_at_time_limit"] == before + 1
    assert not Path(f"/proc/{worker}").exists(), "the worker outlived its time limit"
    assert workers(server) != [worker]
    _converts(server)


def test_a_worker_killed_mid_request_is_a_503_and_is_replaced(server) -> None:
    died = server.get("/healthz").json()["died"]
    answers = []
    request = threading.Thread(target=lambda: answers.append(server.post_json("/convert", SLOW)))
    request.start()
    deadline = time.monotonic() + 30
    while server.get("/healthz").json()["running"] < 1:
        assert time.monotonic() < deadline
        time.sleep(0.02)
    (worker,) = workers(server)
    os.kill(worker, signal.SIGKILL)  # as the OOM killer would
    request.join(60)
    answer = answers[0]
    error = check_error(answer, 503, "worker_lost")
    assert answer.headers["retry-after"].isdigit()
    assert "killed by SIGKILL" in error["message"] and "retry" in error["message"]
    assert "internal error" not in server.log_text()
    health = server.wait_idle()
    assert health["died"] == died + 1 and health["workers"] == 1
    _converts(server)


def test_an_idle_worker_that_dies_is_seen_and_replaced(server) -> None:
    health = server.wait_idle()
    (worker,) = workers(server)
    os.kill(worker, signal.SIGKILL)
    deadline = time.monotonic() + 30
    while (after := server.get("/healthz").json())["died"] == health["died"]:
        assert time.monotonic() < deadline, after
        time.sleep(0.02)
    assert after["status"] == "ok"  # a worker is starting: the server still serves
    _converts(server)  # not a 500: the dead worker is not handed a request
    assert workers(server) != [worker] and server.wait_idle()["workers"] == 1


# ------------------------------------------------------------------ verification jobs


def test_verification_jobs_are_bounded_cancelled_and_killed_at_their_limit(server) -> None:
    # The engine is checked within the 2 s --timeout or not: a /verify of a model too large
    # to check within it is still a job, which checks it under the jobs' own limit.
    body = {"model": V8.read_text(), "filename": V8.name}  # every target: minutes of work
    started = server.post_json("/verify", body)
    assert started.status == 202, started.body[:500]
    first = started.json()
    # Conversions sent as jobs start at once (no validation first), queued behind the
    # verification. Two jobs are queued or running at most: a submission is refused exactly
    # when two are (on a loaded machine the verification may have ended meanwhile, and the
    # next job run: then one more is taken before the refusal).
    as_job = {**body, "to": "fmu", "job": True}
    taken = []
    while True:
        answer = server.post_json("/convert", as_job)
        if answer.status != 202:
            break
        taken.append(answer.json())
        assert len(taken) <= 4, "jobs are taken past the bound"
    check_error(answer, 503, "busy")
    assert 1 <= int(answer.headers["retry-after"]) <= VERIFY_TIMEOUT
    jobs = server.get("/healthz").json()["jobs"]
    assert jobs["queued"] + jobs["running"] == 2, jobs
    assert taken[-1]["state"] == "queued"  # one job runs at a time
    for job in taken:
        cancelled = server.request("DELETE", job["url"])
        assert cancelled.status == 200 and cancelled.json()["state"] in ("cancelled", "error")
        check_error(server.get(job["url"]), 404, "not_found")
    deadline = time.monotonic() + VERIFY_TIMEOUT + 60
    job = first
    while job["state"] in ("queued", "running"):
        assert time.monotonic() < deadline, job
        time.sleep(0.3)
        job = server.get(first["url"]).json()
    assert job["state"] == "error"
    assert job["error"]["code"] == "time_limit"
    assert job["seconds"] < VERIFY_TIMEOUT + 5
    assert processes_in_scratch(server) == [], "a tool of the job outlived it"
    # A finished job makes room for the next one.
    third = server.post_json("/verify", body)
    assert third.status == 202
    server.request("DELETE", third.json()["url"])
    server.request("DELETE", first["url"])


def test_a_model_too_large_to_check_in_time_is_still_verified_as_a_job(server) -> None:
    # /verify checks the model first, to refuse a bad one at once; 10,000 states cannot be
    # checked within the 2 s --timeout, and the job (under its own limit) does it instead.
    started = server.post_json("/verify", {**SLOW, "targets": "python"})
    assert started.status == 202, started.body[:500]
    job = started.json()
    assert job["kind"] == "verify" and job["model"] == "chain5000"
    assert server.request("DELETE", job["url"]).status == 200


def test_finished_jobs_are_kept_for_their_ttl_and_then_said_to_be_gone(server) -> None:
    deadline = time.monotonic() + JOB_TTL + 60
    while sum(server.get("/healthz").json()["jobs"].values()):  # earlier tests' jobs expire
        assert time.monotonic() < deadline
        time.sleep(0.2)
    body = _dc_motor(to="python", job=True)
    jobs = [server.post_json("/convert", body).json() for _ in range(2)]
    for job in jobs:
        while job["state"] in ("queued", "running"):
            assert time.monotonic() < deadline, job
            time.sleep(0.1)
            job = server.get(job["url"]).json()
        assert job["state"] == "done"
    # Two results are kept at most: a third job waits until the first is forgotten, and is
    # told how long; the kept ones are not thrown away for it.
    refused = server.post_json("/convert", body)
    error = check_error(refused, 503, "busy")
    wait = int(refused.headers["retry-after"])
    assert 1 <= wait <= JOB_TTL and "--job-ttl" in error["message"]
    assert all(server.get(job["url"] + "/result").status == 200 for job in jobs)
    time.sleep(wait + 0.5)
    gone = check_error(server.get(jobs[0]["url"]), 404, "not_found")
    assert f"--job-ttl of {JOB_TTL} s" in gone["message"] and "ended at" in gone["message"]
    third = server.post_json("/convert", body)
    assert third.status == 202
    for job in (jobs[1], third.json()):
        server.request("DELETE", job["url"])


# ------------------------------------------------------------------ the process limits


def test_resource_limits_bind_every_process_started_after_them() -> None:
    script = (
        "import resource, subprocess, sys\n"
        "from converters.service.limits import apply_limits\n"
        "apply_limits(512, cpu_seconds=7, file_mb=3)\n"
        "child = ('import resource\\n'\n"
        "         'print(*(resource.getrlimit(getattr(resource, n))[0] for n in\\n'\n"
        '         \'        ("RLIMIT_AS", "RLIMIT_CPU", "RLIMIT_FSIZE", "RLIMIT_CORE")))\\n\'\n'
        "         'try:\\n    bytearray(600 * 2**20)\\nexcept MemoryError:\\n    print(\"refused\")')\n"
        "print(subprocess.run([sys.executable, '-c', child], capture_output=True, text=True)"
        ".stdout)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
    )
    assert out.returncode == 0, out.stderr
    limits, refused = out.stdout.split("\n")[:2]
    assert limits.split() == [str(512 * 2**20), "7", str(3 * 2**20), "0"]
    assert refused == "refused"
