"""Fill povsky's SDL and ini templates (``templates/``, found by :mod:`povsky.resources`)."""

from __future__ import annotations

from functools import cache
from string import Template

from povsky.resources import template_path


@cache
def template(name: str) -> Template:
    """The template ``name`` from povsky's templates folder."""
    return Template(template_path(name).read_text())


def fill(name: str, **values: object) -> str:
    """Fill template ``name``; every placeholder must be given (KeyError otherwise)."""
    return template(name).substitute({k: str(v) for k, v in values.items()})
