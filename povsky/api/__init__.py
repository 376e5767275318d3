"""povsky's library: one call per job.

>>> from povsky import api
>>> job = api.animate("scene.pov", date="2026-06-21", lat=39.95, lon=-75.19,
...                   tz="America/New_York", size="160x120", output="day.mp4")  # doctest: +SKIP

Each job (:mod:`povsky.api.jobs`) takes a scene (``.pov``) or a bake directory and keyword
arguments: the request's day (:data:`~povsky.api.settings.DAY`: date, lat, lon, tz, start,
end, step, cloudiness, keep_night, place), the bake's settings
(:data:`~povsky.api.settings.BAKE`: size, quality, order, ...) and the plan's
(:data:`~povsky.api.settings.PLAN`: tolerance, full, sun, ...); it plans, bakes, renders what
the sun needs and composes by itself, returns its results, and reports progress to
``progress=callback`` (:class:`povsky.progress.Event`) instead of printing.  Bad parameters
raise :class:`povsky.errors.ParameterError` naming the parameter; every other failure is a
:class:`povsky.errors.PovskyError` with a message that says what to do.
"""

from povsky.api.daylight import DaylightResult, daylight
from povsky.api.jobs import (
    BakeJob,
    Inspection,
    RenderResult,
    animate,
    bake,
    basis,
    inspect,
    plan,
    render,
    report,
    stability,
    still,
    view,
    weights,
    weights_csv,
)
from povsky.api.settings import BAKE, DAY, DEFAULT_PLACE, MAX_ORDER, PLAN
from povsky.errors import ParameterError, PovskyError
from povsky.progress import Event

__all__ = ["BAKE", "DAY", "DEFAULT_PLACE", "MAX_ORDER", "PLAN", "BakeJob", "DaylightResult",
           "Event", "Inspection", "ParameterError", "PovskyError", "RenderResult", "animate",
           "bake", "basis", "daylight", "inspect", "plan", "render", "report", "stability",
           "still", "view", "weights", "weights_csv"]
