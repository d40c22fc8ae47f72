"""Against live servers: a worker past its memory limit, work orphaned by a killed server,
and the origins and host names a server is told to allow."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT
from service_live import check_error, live_server, processes_in_scratch, workers

sys.path.insert(0, str(ROOT / "benchmarks"))
from chain import chain_xml  # noqa: E402
from shapes import ladder  # noqa: E402

sys.path.remove(str(ROOT / "benchmarks"))

DC_MOTOR = ROOT / "corpus" / "dc_motor" / "dc_motor.xml"
APP = "http://app.example:3000"
#: Enough for a worker to convert a small model (the start-up probe passes near 500 MiB),
#: far too little to check a 20,000-resistor ladder (about 2 GiB).
MEMORY = 560
TIMEOUT = 120


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with live_server(
        tmp_path_factory.mktemp("dos"),
        "--workers",
        "1",
        "--memory",
        str(MEMORY),
        "--timeout",
        str(TIMEOUT),
        "--allow-origin",
        APP,
        "--allow-host",
        "app.example",
    ) as live:
        yield live


def _dc_motor(**extra) -> dict:
    return {"model": DC_MOTOR.read_text(), "filename": "dc_motor.xml", **extra}


def test_a_worker_past_its_memory_limit_is_a_422_and_is_replaced(server) -> None:
    (worker,) = workers(server)
    big = {"model": ladder(20_000), "filename": "ladder.xml"}
    # The client waits past the server's own --timeout, so a worker that hangs instead of
    # dying at its limit shows up as the server's time_limit answer, with the server's log.
    answer = server.post_json("/validate", big, timeout=TIMEOUT + 30)
    assert answer.status == 422, (answer.body[:2000], server.log_text()[-4000:])
    error = check_error(answer, 422, "memory_limit")
    assert f"{MEMORY} MiB" in error["message"] and '"job": true' in error["message"]
    assert "internal error" not in server.log_text()
    health = server.wait_idle()
    assert health["workers"] == 1
    assert workers(server) != [worker], "the worker that ran out of memory was kept"
    answer = server.post_json("/convert", _dc_motor(to="python"))
    assert answer.status == 200, answer.body[:500]
    assert server.scratch_entries() == []


def test_an_allowed_origin_may_send_work_and_read_the_answer(server) -> None:
    preflight = server.request(
        "OPTIONS",
        "/convert",
        headers={
            "Origin": APP,
            "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "content-type",
        },
    )
    assert preflight.status == 204
    assert preflight.headers["access-control-allow-origin"] == APP
    assert "POST" in preflight.headers["access-control-allow-methods"]
    assert "content-type" in preflight.headers["access-control-allow-headers"]
    body = json.dumps(_dc_motor(to="python")).encode()
    answer = server.request(
        "POST", "/convert", body, {"Origin": APP, "Content-Type": "application/json"}
    )
    assert answer.status == 200
    assert answer.headers["access-control-allow-origin"] == APP
    assert "Location" in answer.headers["access-control-expose-headers"]
    # Another origin gets neither the work nor the headers, and its preflight no approval.
    other = server.request(
        "POST",
        "/convert",
        body,
        {"Origin": "http://evil.example", "Content-Type": "application/json"},
    )
    check_error(other, 403, "cross_origin")
    refused = server.request(
        "OPTIONS",
        "/convert",
        headers={"Origin": "http://evil.example", "Access-Control-Request-Method": "POST"},
    )
    assert "access-control-allow-origin" not in refused.headers
    # The name --allow-host gives is answered to (a proxy's public name); others are not.
    named = server.request("GET", "/healthz", headers={"Host": "app.example"})
    assert named.status == 200
    # Behind a proxy that ends TLS, the server's own page at https://app.example posts with
    # Host: app.example to a server that speaks plain HTTP: the same origin.
    own = server.request(
        "POST",
        "/convert",
        body,
        {
            "Host": "app.example",
            "Origin": "https://app.example",
            "Content-Type": "application/json",
        },
    )
    assert own.status == 200 and "access-control-allow-origin" not in own.headers
    check_error(
        server.request("GET", "/healthz", headers={"Host": "evil.example"}), 400, "bad_host"
    )


def test_work_orphaned_by_a_killed_server_is_stopped_and_its_scratch_removed(
    tmp_path_factory,
) -> None:
    # A short directory: the fork server's socket lives in TMPDIR, and a socket's path is
    # at most 107 bytes.
    with live_server(
        tmp_path_factory.mktemp("orphans"),
        "--workers",
        "1",
        "--timeout",
        "300",
        "--verify-timeout",
        "300",
        killed=True,
    ) as live:
        (worker,) = workers(live)
        # Tens of seconds of work each: a conversion in the worker and the same as a job.
        slow = {"model": chain_xml(5000), "filename": "chain5000.xml", "to": "fmu"}
        job = live.post_json("/convert", {**slow, "job": True}).json()
        threading.Thread(
            target=lambda: _quietly(live.post_json, "/convert", slow, 30), daemon=True
        ).start()
        deadline = time.monotonic() + 60
        while True:
            health = live.get("/healthz").json()
            if health["running"] == 1 and health["jobs"]["running"] == 1:
                break
            assert time.monotonic() < deadline, health
            time.sleep(0.05)
        deadline = time.monotonic() + 30
        while len(processes_in_scratch(live)) < 2:  # each in its scratch directory
            assert time.monotonic() < deadline, processes_in_scratch(live)
            time.sleep(0.05)
        assert job["state"] in ("queued", "running")
        os.kill(live.process.pid, signal.SIGKILL)
        live.process.wait(10)
        deadline = time.monotonic() + 30
        while (
            Path(f"/proc/{worker}").exists()
            or processes_in_scratch(live)
            or list(live.tmp.glob("bgconvert-serve-*"))
        ):
            assert time.monotonic() < deadline, (
                f"orphans: {processes_in_scratch(live)}; worker alive: "
                f"{Path(f'/proc/{worker}').exists()}; left: {list(live.tmp.iterdir())}"
            )
            time.sleep(0.1)


def _quietly(call, *args) -> None:
    try:
        call(*args)
    except OSError:  # the server was killed under it
        pass
