"""The names callers have imported from here, kept: the basis seam is :mod:`povsky.bake.basis`.

Which basis a request's bake uses and why is :mod:`povsky.bake.basis.choose`
(:func:`choose_basis`, :func:`plan_request`); the key-time plan, its bake and extending a
key-time day (its plan's type included) are :mod:`povsky.bake.basis.keytimes`.
"""

from __future__ import annotations

from povsky.bake.basis.choose import BASES, choose_basis, plan_request
from povsky.bake.basis.keytimes import (
    KeyTimeBakeResult,
    execute_keytime_plan,
    extend_keytime_day,
    extend_keytime_direct,
    make_keytime_plan,
)

__all__ = ["BASES", "KeyTimeBakeResult", "choose_basis", "execute_keytime_plan",
           "extend_keytime_day", "extend_keytime_direct", "make_keytime_plan", "plan_request"]
