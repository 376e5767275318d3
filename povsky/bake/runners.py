"""Which engine runs a bake's povray jobs: local processes, or a Dask cluster.

``BakeOptions.scheduler`` (``--scheduler``, ``POVSKY_SCHEDULER``) sends every render of the
bake (basis images, the sun pass, pilots, probes, direct renders) to that Dask cluster
(:class:`povsky.pov.farm.DaskRunner`); one connection per scheduler is kept for the process, so
files sent to the workers stay there between the bake's stages.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from povsky.pov.runner import JobRunner, LocalRunner

if TYPE_CHECKING:
    from povsky.bake.context import BakeOptions

_FARMS: dict[tuple[str, bool], JobRunner] = {}


def farm_runner(address: str, shared_fs: bool = False) -> JobRunner:
    """The (cached) :class:`~povsky.pov.farm.DaskRunner` of the scheduler at ``address``."""
    key = (address, bool(shared_fs))
    if key not in _FARMS:
        from povsky.pov.farm import DaskRunner

        _FARMS[key] = DaskRunner(address, shared_fs=shared_fs)
    return _FARMS[key]


def default_runner(options: BakeOptions, jobs: int | None = None) -> JobRunner:
    """The runner for ``options``: the cluster's when it names a scheduler, else ``jobs``
    (default ``options.jobs``, else the CPU count) local povray processes."""
    if options.scheduler:
        return farm_runner(options.scheduler, options.shared_fs)
    return LocalRunner(jobs or options.jobs)


def with_farm(options: BakeOptions) -> BakeOptions:
    """``options`` with ``jobs`` set to the cluster's thread count (the plan's batches and time
    estimate use it) when a scheduler is named and ``--jobs`` was not given; connects to the
    cluster now, so a bad address or a worker without the right POV-Ray stops the bake before
    anything renders."""
    if not options.scheduler:
        return options
    runner = farm_runner(options.scheduler, options.shared_fs)
    return options if options.jobs else replace(options, jobs=runner.jobs)

