"""The tested set is pinned: every dependency pyproject.toml names has one exact version in
``requirements/constraints.txt``, which ``make setup`` (and so CI) installs with ``pip -c``."""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path

from hypothesis import settings

REPO = Path(__file__).resolve().parents[1]


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def _pins() -> dict[str, str]:
    pins = {}
    for line in (REPO / "requirements" / "constraints.txt").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name, sep, version = line.partition("==")
            assert sep and version, f"constraints.txt: {line!r} is not NAME==VERSION"
            pins[name.lower().replace("_", "-")] = version
    return pins


def test_every_dependency_is_pinned():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    wanted = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        wanted += extra
    pins = _pins()
    missing = sorted({_name(r) for r in wanted} - set(pins))
    assert not missing, f"not pinned in requirements/constraints.txt: {missing} (make lock)"


def test_make_setup_installs_from_the_pins():
    makefile = (REPO / "Makefile").read_text()
    assert re.search(r"pip install -q -c \$\(CONSTRAINTS\) -e '\.\[dev\]'", makefile)


def test_ci_draws_the_same_examples_every_run():
    if os.environ.get("CI", "").lower() in ("1", "true", "yes") and not os.environ.get(
            "POVSKY_HYPOTHESIS_PROFILE"):
        assert settings.default.derandomize
        assert settings.default.database is None
    assert settings.get_profile("ci").derandomize
