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

In parallel (``make test``: pytest-xdist, ``--dist loadgroup``) a module whose tests share a
module-scoped fixture (a bake made once for the module) stays on one worker
(``xdist_group``: the module's path); the tests of the other modules go one by one to whichever
worker is free.  Workers take the modules that share a fixture and run POV-Ray first, then the
other POV-Ray tests, then the rest, so no long module starts last.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# Hypothesis without its per-example deadline (200 ms) or its too-slow health check: they
# measure wall time, and on a loaded machine (workers beside povray processes) a plain numpy
# example sometimes takes longer -- a failure of the machine, not of the code.
settings.register_profile("povsky", deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
# In CI (CI=true, as .ci/run is started) every property test draws the same examples run after
# run (derandomize: examples from a hash of the test), so a landing's result does not depend on
# the draw; the edit loop keeps exploring new examples.  POVSKY_HYPOTHESIS_PROFILE overrides.
settings.register_profile("ci", parent=settings.get_profile("povsky"), derandomize=True,
                          database=None, print_blob=True)
settings.load_profile(os.environ.get("POVSKY_HYPOTHESIS_PROFILE")
                      or ("ci" if os.environ.get("CI", "").lower() in ("1", "true", "yes")
                          else "povsky"))

# One OpenBLAS thread in the tests and the povsky processes they start (set before numpy
# loads): the suite runs two workers per core beside povray processes, where a second BLAS thread
# only spins -- measured on the 2-core machine: numpy's leggauss(256) (an eigvalsh) took 0.37 s
# with two threads and 0.03 s with one.  An explicit setting in the environment wins.
if "numpy" not in sys.modules:
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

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


_SHARED_SCOPES = {"module", "package", "class"}


def _shares_a_fixture(item: pytest.Item) -> bool:
    """Whether the test uses a fixture made once for several tests (module scope or wider
    than a test but narrower than the session, which every worker makes once anyway)."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:  # not a plain test function: keep it with its module
        return True
    for defs in info.name2fixturedefs.values():
        if defs and str(getattr(defs[-1], "scope", "function")) in _SHARED_SCOPES:
            return True
    return False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if not hasattr(config, "workerinput"):  # only xdist's workers schedule
        return
    modules: dict[str, list[pytest.Item]] = {}
    for item in items:
        modules.setdefault(item.nodeid.split("::", 1)[0], []).append(item)
    rank: dict[str, int] = {}
    for name, tests in modules.items():
        shared = any(_shares_a_fixture(t) for t in tests)
        povray = any(t.get_closest_marker("povray") is not None for t in tests)
        if shared:
            for t in tests:
                if t.get_closest_marker("xdist_group") is None:
                    t.add_marker(pytest.mark.xdist_group(name))
        rank[name] = 0 if shared and povray else 1 if povray else 2
    items[:] = [t for name in sorted(modules, key=rank.__getitem__) for t in modules[name]]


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
