"""What a basis is: the :class:`Basis` protocol and the :class:`BasisPlan` both plans implement.

A bake directory stores images of one or both of two bases (:mod:`povsky.bake.manifest`):

* the **steerable** sky basis and the sun's keys (:mod:`povsky.bake.basis.steerable`, the
  plan :class:`povsky.bake.plan.Plan`), which composes any sun, day and sky;
* **key times** (:mod:`povsky.bake.basis.keytimes`, the plan
  :class:`~povsky.bake.basis.keytimes.KeyTimePlan`): one radiosity render per key time of one
  clear day.

Each is a :class:`Basis`: it says why it cannot serve a request (:meth:`Basis.why_not`, in one
place for both, :func:`povsky.bake.basis.choose.choose_basis` asks them in turn), plans a
request (:meth:`Basis.plan`), bakes its plan (:meth:`Basis.execute`), says whether a directory
holds it (:meth:`Basis.holds`) and renders what a request lacks in a bake that holds it
(:meth:`Basis.extend`).  Callers use the plan through :class:`BasisPlan` only (its
``basis`` names the basis, :func:`povsky.bake.basis.choose.basis_named` finds it): no type
fork outside this package.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from povsky.bake.baker import BakeResult
from povsky.bake.context import BakeContext, BakeOptions
from povsky.bake.request import Request
from povsky.pov.runner import JobRunner

__all__ = ["Basis", "BasisPlan"]


@runtime_checkable
class BasisPlan(Protocol):
    """What a bake of ``scene`` for ``request`` renders in one basis, for every caller."""

    scene: Path
    ctx: BakeContext
    request: Request | None
    mode: str
    estimate: dict
    seconds: float
    #: the basis's name (:attr:`Basis.name`): ``povsky.bake.basis.choose.basis_named(basis)``
    basis: str

    def images_to_render(self) -> list[str]:
        """What baking the plan renders, in words (``["3 sky images", "6 sun keys"]``)."""
        ...

    def needs_rendering(self) -> bool:
        """Whether baking the plan renders anything (False: the directory serves it)."""
        ...

    def estimated_seconds(self) -> float:
        """The estimated wall seconds of baking the plan."""
        ...

    def counts(self) -> dict:
        """What the plan renders as numbers (``povsky report``'s day row): ``mode``,
        ``basis``, ``order`` (None: the basis has none), ``fit``, ``images``,
        ``sky_images``, ``overcast_images``, ``lamps_images``, ``sun_keys``,
        ``sun_direct_frames``, ``key_choice``, ``radiosity_renders``, ``summary``."""
        ...

    def sun_pass_timings(self, timings: dict) -> dict:
        """Of a bake's ``timings`` (:attr:`BakeResult.timings`): ``direct`` (the direct-sun
        frames' render seconds), ``wall`` (the sun pass's wall seconds) and ``share`` (the
        direct-sun frames' share of it)."""
        ...

    def summary(self) -> str:
        """One line: what the plan renders and why."""
        ...

    def format(self) -> str:
        """The plan for people (``povsky plan``)."""
        ...

    def to_json(self) -> dict:
        """The plan as JSON-ready data (``povsky plan --json``)."""
        ...

    def manifest_section(self) -> dict:
        """The manifest's ``plan`` entry of this request."""
        ...


@runtime_checkable
class Basis(Protocol):
    """One kind of basis a bake directory stores (see the module's docstring)."""

    #: ``"steerable"`` or ``"keytimes"`` (the ``--basis`` value, the manifest's ``basis``)
    name: str

    def why_not(self, request: Request | None, options: BakeOptions, *, sun: bool,
                full: bool, tolerance: float | None, sun_key_spacing: float | None,
                has_constant: bool | None = None) -> str | None:
        """Why this basis does not serve ``request`` (None: it does)."""
        ...

    def plan(self, scene: Path, options: BakeOptions, request: Request | None, *, why: str,
             runner: JobRunner | None = None, sky_colour: str = "none", ahead: bool = False,
             **plan_options: Any) -> BasisPlan:
        """Plan ``scene`` for ``request`` (``why``: why this basis was chosen)."""
        ...

    def execute(self, plan: BasisPlan, runner: JobRunner | None = None) -> BakeResult:
        """Render the plan's missing images into its bake directory, write the manifest."""
        ...

    def holds(self, bake_dir: str | Path) -> bool:
        """Whether ``bake_dir`` stores this basis (records only, no pixels read)."""
        ...

    def extend(self, bake_dir: str | Path, suns, b, runner: JobRunner | None = None,
               quiet: bool = False) -> dict | None:
        """Render what frames ``suns``/``b`` lack of their own sun in a bake that holds this
        basis; the timings, or None when nothing was missing."""
        ...

    def extension_missing(self, source: Any, bake_dir: Path, suns, b, what: str
                          ) -> str | None:
        """What :meth:`extend` would render for the frames (``what`` names them), in one
        line (None: nothing); ``source`` is the directory's frame source of this basis."""
        ...

    def extended(self, what: str, timings: dict) -> str:
        """The line said after :meth:`extend` rendered for ``what``."""
        ...
