"""The basis seam: the steerable basis and key times as two implementations of one protocol.

* :mod:`~povsky.bake.basis.protocol` - :class:`Basis` (why it cannot serve a request, plan,
  execute, holds, extend) and :class:`BasisPlan`, the one plan interface both plans implement.
* :mod:`~povsky.bake.basis.steerable` - the steerable sky basis and sun keys (its plan is
  :class:`povsky.bake.plan.Plan`; baking it is :func:`execute_steerable`).
* :mod:`~povsky.bake.basis.keytimes` - key times (:class:`KeyTimePlan`, their bake, extending
  a day).
* :mod:`~povsky.bake.basis.choose` - the registered bases: which one serves a request and why
  (:func:`choose_basis`), planning in it (:func:`plan_request`), the basis a plan names
  (:func:`basis_named`).

:func:`povsky.bake.execute.execute_plan` bakes any plan through its basis.  Outside this
package nothing names a plan's type or compares a basis's name (``tests/test_layout.py``).
"""

from povsky.bake.basis.choose import (
    BASES,
    REGISTERED,
    basis_named,
    choose_basis,
    plan_request,
    require_basis,
)
from povsky.bake.basis.keytimes import KEYTIMES, KeyTimePlan
from povsky.bake.basis.protocol import Basis, BasisPlan
from povsky.bake.basis.steerable import STEERABLE

__all__ = ["BASES", "KEYTIMES", "REGISTERED", "STEERABLE", "Basis", "BasisPlan", "KeyTimePlan",
           "basis_named", "choose_basis", "plan_request",
           "require_basis"]
