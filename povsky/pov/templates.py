"""Locate and fill povsky's SDL and ini templates (``templates/`` at the top of the repo)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from string import Template

_CANDIDATES = (
    Path(__file__).resolve().parent.parent / "templates",          # packaged
    Path(__file__).resolve().parent.parent.parent / "templates",   # source tree / editable
)


@cache
def template(name: str) -> Template:
    """The template ``name`` from povsky's templates directory."""
    for folder in _CANDIDATES:
        path = folder / name
        if path.is_file():
            return Template(path.read_text())
    searched = ", ".join(map(str, _CANDIDATES))
    raise FileNotFoundError(f"povsky template {name!r} not found in {searched}")


def fill(name: str, **values: object) -> str:
    """Fill template ``name``; every placeholder must be given (KeyError otherwise)."""
    return template(name).substitute({k: str(v) for k, v in values.items()})
