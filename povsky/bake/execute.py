"""Baking a plan: the one bake pipeline, for a request's plan and for the complete basis.

:func:`execute_plan` bakes any plan (:class:`povsky.bake.basis.protocol.BasisPlan`) through
the basis it names (:func:`povsky.bake.basis.choose.basis_named`): the steerable basis's
images, escape pass, constant layer and sun pass
(:func:`povsky.bake.basis.steerable.execute_steerable`), or a key-time day
(:func:`povsky.bake.basis.keytimes.execute_keytime_plan`); either writes the manifest once
everything is there and keeps what the directory stored of the other kind.
:func:`bake` is the paper's complete basis, planned like any other request
(:func:`povsky.bake.plan.make_plan` without a request) and executed the same way.
"""

from __future__ import annotations

from pathlib import Path

from povsky.bake.baker import BakeResult
from povsky.bake.basis.choose import basis_named
from povsky.bake.basis.protocol import BasisPlan
from povsky.bake.context import BakeOptions
from povsky.bake.plan import Plan, make_plan
from povsky.bake.request import Request
from povsky.pov.runner import JobRunner

__all__ = ["bake", "execute_plan", "plan_and_bake"]


def execute_plan(plan: BasisPlan, runner: JobRunner | None = None) -> BakeResult:
    """Render the plan's missing images into its bake directory and write the manifest
    (atomically, when complete, under the bake's lock), as the plan's basis does it
    (:meth:`povsky.bake.basis.protocol.Basis.execute`): what the directory stored before for
    other requests stays, and the request joins the manifest's ``plan`` list."""
    return basis_named(plan.basis).execute(plan, runner)


def plan_and_bake(scene: Path, options: BakeOptions, request: Request | None = None,
                  runner: JobRunner | None = None, **plan_options) -> tuple[Plan, BakeResult]:
    """:func:`make_plan` then :func:`execute_plan` (what ``povsky bake``/``animate`` run)."""
    plan = make_plan(scene, options, request, runner=runner, **plan_options)
    return plan, execute_plan(plan, runner)


def bake(scene: Path, options: BakeOptions, runner: JobRunner | None = None) -> BakeResult:
    """The paper's complete basis (``povsky bake`` without a request): every missing basis
    image, the escape pass and the constant layer, after a tiny sky-visibility probe (a scene
    the sky cannot reach stops before the full-size renders)."""
    return plan_and_bake(scene, options, None, runner)[1]
