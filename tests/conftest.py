"""The suite's guard on its ``povray`` marker.

Every test that runs POV-Ray -- directly, or through a bake, a render, a probe or a fixture
that bakes -- is marked ``@pytest.mark.povray`` (per test or per module, ``pytestmark``), so
``make check`` (``pytest -m "not povray"``) is a fast loop that needs no POV-Ray.

With ``POVSKY_TEST_NO_POVRAY=1`` in the environment (``make check`` sets it) the real binary is
hidden: ``povray`` on ``PATH`` and ``POVSKY_POVRAY`` both point at a stand-in that records who
called it (``PYTEST_CURRENT_TEST``, which pytest exports to subprocesses) and exits 1.  A test
that is not marked but runs povray then fails, and even if it tolerates povray's failure (a
probe falling back, a version read as "unknown") the session fails at its end, naming the
tests that called it.  Under pytest-xdist the workers inherit the stand-in from the controller,
which reads the record when all of them are done.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import pytest

HIDE_ENV = "POVSKY_TEST_NO_POVRAY"
LOG_ENV = "POVSKY_TEST_POVRAY_LOG"

_SHIM = """#!/bin/sh
# povsky's test suite: POV-Ray is hidden ({hide}=1); a test not marked povray called it.
printf '%s\\t%s\\n' "${{PYTEST_CURRENT_TEST:-outside a test}}" "povray $*" >> '{log}'
echo "povsky tests: POV-Ray is hidden ({hide}=1): mark this test @pytest.mark.povray" >&2
exit 1
"""


def _hide_povray() -> None:
    """Put the recording stand-in first on PATH and in POVSKY_POVRAY (once per run)."""
    if os.environ.get(LOG_ENV):  # an xdist worker: the controller has set it up
        return
    shim_dir = Path(tempfile.mkdtemp(prefix="povsky-no-povray-"))
    log = shim_dir / "calls.log"
    log.touch()
    shim = shim_dir / "povray"
    shim.write_text(_SHIM.format(hide=HIDE_ENV, log=log))
    shim.chmod(shim.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    os.environ["PATH"] = f"{shim_dir}{os.pathsep}{os.environ.get('PATH', '')}"
    os.environ["POVSKY_POVRAY"] = str(shim)
    os.environ[LOG_ENV] = str(log)


def pytest_configure(config: pytest.Config) -> None:
    if os.environ.get(HIDE_ENV, "") not in ("", "0"):
        _hide_povray()


def _called() -> list[str]:
    log = os.environ.get(LOG_ENV)
    if not log or not Path(log).exists():
        return []
    return [line for line in Path(log).read_text().splitlines() if line.strip()]


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if hasattr(session.config, "workerinput"):  # an xdist worker; the controller reports
        return
    calls = _called()
    if calls:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    if hasattr(config, "workerinput"):
        return
    calls = _called()
    if calls:
        tests = sorted({line.split("\t")[0].rsplit(" (", 1)[0] for line in calls})
        terminalreporter.section("povray called by tests not marked povray", red=True)
        for name in tests:
            terminalreporter.line(f"{name}: mark it @pytest.mark.povray")
        terminalreporter.line(f"({len(calls)} calls; with {HIDE_ENV}=1 POV-Ray is hidden)")
