"""Which basis a request's bake uses: the registered bases, asked in one place.

:data:`REGISTERED` lists the bases in the order ``basis="auto"`` tries them: key times first
(fewer radiosity renders for one clear day), the steerable basis last (it serves any request).
:func:`choose_basis` asks each :meth:`~povsky.bake.basis.protocol.Basis.why_not` and says why
the one chosen serves; :func:`plan_request` plans (and bakes) in it;
:func:`basis_named` is the basis a plan or a manifest names.
"""

from __future__ import annotations

from pathlib import Path

from povsky.bake.baker import BakeResult
from povsky.bake.basis.keytimes import KEYTIMES
from povsky.bake.basis.protocol import Basis, BasisPlan
from povsky.bake.basis.steerable import STEERABLE
from povsky.bake.context import BakeOptions, prepare
from povsky.bake.request import Request
from povsky.errors import ParameterError
from povsky.pov.runner import JobRunner

__all__ = ["BASES", "REGISTERED", "basis_named", "choose_basis", "plan_request",
           "require_basis"]

#: The bases, in the order ``basis="auto"`` tries them (the last serves any request).
REGISTERED: tuple[Basis, ...] = (KEYTIMES, STEERABLE)
#: ``basis`` values: ``auto`` (the first registered basis that serves the request), or one.
BASES = ("auto", *(b.name for b in REGISTERED))
#: Why each basis is chosen when it serves (``auto``).
_WHY = {KEYTIMES.name: ("one day with the sun in a clear-sky model: key times (one radiosity "
                        "render per key time of the clear sky and its sun) cost fewer "
                        "radiosity renders than the steerable sky images and sun keys")}


def basis_named(name: str) -> Basis:
    """The registered basis called ``name`` (a plan's ``basis``, the ``--basis`` value)."""
    for b in REGISTERED:
        if b.name == name:
            return b
    raise ParameterError("basis", f"expected {', '.join(BASES)}, got {name!r}")


def require_basis(given: str | None, name: str, why: str) -> None:
    """Refuse a ``basis`` ``given`` other than ``name`` (a ParameterError naming ``basis``):
    ``why`` says what needs ``name`` (the view: the steerable basis serves any day)."""
    if given != name:
        raise ParameterError("basis", f"{why}: leave {{basis}} out", refs=("basis",))


def _refuse(name: str, why: str) -> ParameterError:
    return ParameterError("basis", f"key times cannot serve this request: {why}; leave "
                          "{basis} out (auto) or give steerable", refs=("basis",)) \
        if name == KEYTIMES.name else ParameterError("basis", f"{why}; leave {{basis}} out",
                                                      refs=("basis",))


def choose_basis(basis: str, request: Request | None, options: BakeOptions, *, sun: bool,
                 full: bool, tolerance, sun_key_spacing, has_constant: bool | None = None
                 ) -> tuple[str, str]:
    """``(name, why)`` of the basis for ``basis`` (auto, keytimes or steerable).

    A basis given that cannot serve the request is a ParameterError naming ``basis`` and why;
    ``has_constant`` (None: not known yet) is the scene's constant layer."""
    if basis not in BASES:
        raise ParameterError("basis", f"expected auto, keytimes or steerable, got {basis!r}")
    if basis == STEERABLE.name:
        return STEERABLE.name, "asked for (--basis steerable)"
    reasons: list[str] = []  # why each basis tried before does not serve
    for b in REGISTERED:
        if basis != "auto" and b.name != basis:
            continue
        why = b.why_not(request, options, sun=sun, full=full, tolerance=tolerance,
                        sun_key_spacing=sun_key_spacing, has_constant=has_constant)
        if why is None:
            if reasons:  # the one that serves any request: why the others did not
                return b.name, reasons[-1]
            return b.name, (_WHY.get(b.name, "it serves the request")
                            + (f" (asked for: --basis {basis})" if basis != "auto" else ""))
        if basis != "auto":
            raise _refuse(b.name, why)
        reasons.append(why)
    raise AssertionError("unreachable: the steerable basis serves any request")  # pragma: no cover


def plan_request(scene: Path, options: BakeOptions, request: Request | None, *,
                 basis: str = "auto", sky_colour: str = "none", bake_it: bool = False,
                 runner: JobRunner | None = None, ahead: bool | None = None, **plan_options
                 ) -> tuple[BasisPlan, BakeResult | None]:
    """Plan (and with ``bake_it`` bake) ``scene`` for ``request`` in the basis
    :func:`choose_basis` picks: ``(plan, result)`` (``result`` None without ``bake_it``).
    ``ahead`` (None: ``bake_it``): the plan will be baked, so a key-time pilot renders what
    the bake needs whatever it finds (:func:`povsky.bake.basis.keytimes.make_keytime_plan`).
    ``plan_options`` as for :func:`povsky.bake.plan.make_plan`."""
    facts = {"sun": bool(plan_options.get("sun")), "full": bool(plan_options.get("full")),
             "tolerance": plan_options.get("tolerance"),
             "sun_key_spacing": plan_options.get("sun_key_spacing")}
    chosen, why = choose_basis(basis, request, options, **facts)
    if chosen != STEERABLE.name and prepare(scene, options).has_constant:
        why = basis_named(chosen).why_not(request, options, **facts, has_constant=True)
        if why is not None:
            if basis != "auto":
                raise _refuse(chosen, why)
            chosen = STEERABLE.name
    b = basis_named(chosen)
    plan = b.plan(scene, options, request, why=why, runner=runner, sky_colour=sky_colour,
                  ahead=bake_it if ahead is None else bool(ahead), **plan_options)
    return plan, (b.execute(plan, runner) if bake_it else None)
