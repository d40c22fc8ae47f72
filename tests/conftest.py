"""Shared fixtures: the docs/format.md example, a way to run the real CLI, and the xdist rules.

The suite runs spread over the cores by pytest-xdist (``scripts/test.sh``
passes ``-n auto``; ``--dist loadgroup`` is in pyproject.toml).  A module- or
session-scoped fixture is built once per worker process, so the tests that
share one are kept on one worker (:func:`pytest_collection_modifyitems`):
an expensive fixture (a real ``bgconvert check`` run, pre-commit's hook
environment, a BondGraphTools run) is then built once, not once per worker.
Those groups start first, the ``slow`` ones costliest first, so that the
longest chains do not run alone at the end.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

# The result cache (converters/core/cache.py) is off in the suite unless a test turns it on:
# each test computes what it checks, and nothing is written to the user's cache folder.
os.environ.setdefault("BGCONVERT_NO_CACHE", "1")

ROOT = Path(__file__).resolve().parents[1]


def benchmark_shape(shape: str, n: int) -> str:
    """Return the document of ``shape`` at size ``n``, as ``benchmarks/shapes.py`` writes it."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        from shapes import SHAPES
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return SHAPES[shape][0](n)


#: The complete example of docs/format.md, verbatim.
DC_MOTOR_XML = """<?xml version="1.0" encoding="UTF-8"?>
<bondgraph xmlns="urn:bgconvert:bondgraph" version="1" name="dc_motor">
  <description>DC motor with compliant shaft and inertial load</description>
  <parameters>
    <parameter name="V"  value="12"    unit="V"       description="supply voltage"/>
    <parameter name="Ra" value="1.2"   unit="Ohm"/>
    <parameter name="La" value="5e-3"  unit="H"/>
    <parameter name="K"  value="0.05"  unit="N.m/A"   description="torque constant"/>
    <parameter name="Jm" value="1e-4"  unit="kg.m2"/>
    <parameter name="bm" value="1e-5"  unit="N.m.s/rad"/>
    <parameter name="ks" value="50"    unit="N.m/rad"/>
    <parameter name="JL" value="2e-3"  unit="kg.m2"/>
    <parameter name="bL" value="1e-3"  unit="N.m.s/rad"/>
  </parameters>
  <elements>
    <element id="SE1" kind="Se" value="V*step(0.01)"/>
    <element id="J1"  kind="J1"/>
    <element id="R2"  kind="R"  r="Ra"/>
    <element id="I3"  kind="I"  i="La"/>
    <element id="GY"  kind="GY" r="K"/>
    <element id="J2"  kind="J1"/>
    <element id="R6"  kind="R"  r="bm"/>
    <element id="I7"  kind="I"  i="Jm"/>
    <element id="J3"  kind="J0"/>
    <element id="C9"  kind="C"  c="1/ks" q0="0"/>
    <element id="J4"  kind="J1"/>
    <element id="R11" kind="R"  r="bL"/>
    <element id="I12" kind="I"  i="JL" p0="0"/>
  </elements>
  <bonds>
    <bond id="1"  from="SE1" to="J1"/>
    <bond id="2"  from="J1"  to="R2"/>
    <bond id="3"  from="J1"  to="I3"/>
    <bond id="4"  from="J1"  to="GY"/>
    <bond id="5"  from="GY"  to="J2"/>
    <bond id="6"  from="J2"  to="R6"/>
    <bond id="7"  from="J2"  to="I7"/>
    <bond id="8"  from="J2"  to="J3"/>
    <bond id="9"  from="J3"  to="C9"/>
    <bond id="10" from="J3"  to="J4"/>
    <bond id="11" from="J4"  to="R11"/>
    <bond id="12" from="J4"  to="I12"/>
  </bonds>
  <outputs>
    <output name="omega_load" value="f12" unit="rad/s"/>
    <output name="current"    value="f3"  unit="A"/>
  </outputs>
  <experiment start="0" stop="0.5" points="1001" rtol="1e-8" atol="1e-10"/>
</bondgraph>
"""

# The two-tank orifice of issue 16, written for the wrong causality: the tank (C) imposes
# the effort on the orifice, which must then give its flow from e = (f/Cd)^2.
ORIFICE_XML = """<?xml version="1.0" encoding="UTF-8"?>
<bondgraph xmlns="urn:bgconvert:bondgraph" version="1" name="orifice">
  <parameters><parameter name="Cd" value="0.6"/><parameter name="A" value="2"/></parameters>
  <elements>
    <element id="tank" kind="C" c="A"/>
    <element id="J" kind="J0"/>
    <element id="orifice" kind="R"><law>e = (f/Cd)^2</law></element>
  </elements>
  <bonds>
    <bond id="1" from="J" to="tank"/>
    <bond id="2" from="J" to="orifice"/>
  </bonds>
</bondgraph>
"""


def run_cli(
    *args: str,
    cwd: Path | None = None,
    stdin: bytes | None = None,
    timeout: float = 60,
    fresh: bool = False,
) -> subprocess.CompletedProcess:
    """Run ``python -m converters.cli ARGS`` as a user would and capture its output.

    Each run is a process of its own, forked from a server that has already imported
    the package (tests/cli_forkserver.py), unless ``fresh`` asks for a new interpreter
    (or the run needs one: another start-up environment, or ``serve``).
    """
    argv, env = [str(a) for a in args], _env()
    server = _fork_server()
    if fresh or (argv and argv[0] == "serve") or not server.serves(env):
        return subprocess.run(
            [sys.executable, "-m", "converters.cli", *argv],
            cwd=cwd or ROOT,
            input=stdin,
            capture_output=True,
            timeout=timeout,
            env=env,
        )
    return server.run(argv, str(cwd or ROOT), env, stdin, timeout)


def _fork_server():
    from cli_forkserver import ForkServer

    return ForkServer.shared(str(ROOT), _env())


def _env() -> dict[str, str]:
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


@pytest.fixture
def dc_motor_xml(tmp_path: Path) -> Path:
    """The docs/format.md example written to a temporary file."""
    path = tmp_path / "dc_motor.xml"
    path.write_text(DC_MOTOR_XML, encoding="utf-8")
    return path


#: Wider-scoped fixtures that cost nothing to build twice: they group nothing.
_CHEAP_SHARED = {
    "tmp_path_factory",
    "worker_id",
    "testrun_uid",
    "monkeypatch_session",
    "cache",
    "pytestconfig",
    "record_testsuite_property",
    "doctest_namespace",
}


def shared_fixture(item: pytest.Item) -> str | None:
    """Return the module- or session-scoped fixture ``item`` uses, as ``defining-module::name``."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    shared = sorted(
        f"{defs[-1].baseid}::{name}"
        for name, defs in info.name2fixturedefs.items()
        if defs and defs[-1].scope in ("module", "package", "session") and name not in _CHEAP_SHARED
    )
    return shared[0] if shared else None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Keep the tests of one shared fixture on one xdist worker; run those groups first.

    The order is a stable sort, the same in every worker, as xdist requires.
    """
    grouped = set()
    for item in items:
        if item.get_closest_marker("xdist_group") is not None:
            grouped.add(item.nodeid)
            continue
        fixture = shared_fixture(item)
        if fixture is not None:
            item.add_marker(pytest.mark.xdist_group(fixture))
            grouped.add(item.nodeid)
    items.sort(key=lambda item: _schedule_rank(item, grouped))


def _schedule_rank(item: pytest.Item, grouped: set[str]) -> tuple[int, float]:
    """Order of the tests: the ``slow`` ones, costliest first, then the grouped, then the rest.

    xdist keeps this order (``--no-loadscope-reorder`` in pyproject.toml), so each worker
    starts with the longest chain left: the minutes spent building pre-commit's hook
    environment overlap the rest of the suite instead of ending it.
    """
    slow = item.get_closest_marker("slow")
    if slow is not None:
        return 0, -float(slow.kwargs.get("minutes", 0))
    return (1 if item.nodeid in grouped else 2), 0.0
