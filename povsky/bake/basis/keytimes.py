"""Key times as a basis (:class:`KeyTimeBasis`): the plan, the bake and extending a day.

A day with the sun is baked by default as **key times** (:mod:`povsky.bake.keytimes`: one
radiosity render per key time with the clear sky and that time's sun, weights fitted by a
pilot, the beam exact per frame, the seen sky exact): 5-9 radiosity renders a day instead of
the steerable sky images and the sun's bounced-light keys (~16; ``docs/keytimes.md``).
:meth:`KeyTimeBasis.why_not` says why key times do not serve a request (everything they do
not serve stays the steerable basis, :mod:`povsky.bake.basis.steerable`):

* ``--full`` (the paper's complete basis), ``--tolerance`` or ``--sun-key-spacing`` (settings
  of the steerable basis and its sun keys), no sun (``--no-sun``, or no request);
* frames on more than one day (the key times interpolate along one day's sun path);
* frames with their own skies (a weather file's Perez skies, per-frame CIE types);
* a bake sky that is not clear or intermediate (CIE types 1-5 have no clear part to key);
* no frame with the sun up, or every frame overcast (b = 0: no sun to key);
* a scene with a constant layer (fog or media glowing on their own: key times would scale
  the glow with their weights; :func:`povsky.bake.keytimes.plan_keytimes` refuses it).

The key-time bake's directory says what it holds: its ``manifest.json`` has ``"basis":
"keytimes"`` and points at ``keytimes.json`` (:func:`execute_keytime_plan`).  A bake
directory is a store of both kinds (:mod:`povsky.bake.manifest`): key times baked into a
directory with a steerable basis keep it (and a steerable bake keeps the key times), so the
steerable loader (:func:`povsky.bake.bakedir.load_bake`) refuses, with a line naming the fix,
only a directory that holds key times alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from povsky.bake import manifest
from povsky.bake.bakedir import KEYTIMES_BASIS, holds
from povsky.bake.baker import BakeResult, manifest_data
from povsky.bake.basis.protocol import BasisPlan
from povsky.bake.context import BakeContext, BakeOptions, acquire_lock, prepare
from povsky.bake.estimate import estimate, sun_estimate
from povsky.bake.keyrecord import KEYTIMES_FILE, KeyTimes, read_days
from povsky.bake.keytimes import DEFAULT_KEY_TOLERANCE, bake_keytimes, plan_keytimes
from povsky.bake.request import Request
from povsky.errors import PovskyError
from povsky.pov.runner import JobRunner
from povsky.sky.models import CIE_SKIES, parse_sky_model

__all__ = ["KEYTIMES", "KeyTimeBakeResult", "KeyTimeBasis", "KeyTimePlan",
           "execute_keytime_plan", "extend_keytime_day", "extend_keytime_direct",
           "make_keytime_plan"]

#: CIE general sky types with a clear part the key times can key (intermediate and clear).
_CLEAR_TYPES = range(6, 16)


def _days(request: Request) -> int:
    if request.times is None:
        return 1
    return len({t.date() for t in request.times})


def _sky_type(model: str) -> int | None:
    sky = parse_sky_model(model)
    return next((k for k, v in CIE_SKIES.items() if v == sky), None)


def not_keytimes(request, options, *, sun, full, tolerance, sun_key_spacing, has_constant
                  ) -> str | None:
    """Why key times do not serve the request (None: they do)."""
    if full:
        return "--full bakes the paper's complete steerable basis"
    if request is None:
        return "no request (no day): the complete steerable basis serves any sun"
    if not sun:
        return "no sun (--no-sun): the sky alone is the steerable basis's job"
    if tolerance is not None:
        return "--tolerance picks the steerable basis's order"
    if sun_key_spacing is not None:
        return "--sun-key-spacing spaces the steerable basis's sun keys"
    if _days(request) > 1:
        return (f"the frames span {_days(request)} days; key times follow one day's sun path "
                "(the steerable basis serves any day)")
    if request.skies is not None:
        return ("the frames have their own skies (a weather file's, or per-frame CIE types); "
                "the steerable basis composes any sky")
    kind = _sky_type(options.sky)
    if kind is not None and kind not in _CLEAR_TYPES:
        return (f"the bake's sky {options.sky} is an overcast CIE type (no clear sky and sun "
                "to key; key times need types 6-15)")
    if not np.any(request.suns[:, 2] > 0):
        return "no frame has the sun above the horizon"
    if not np.any(request.b > 0):
        return "every frame is overcast (b = 0): no sun to key"
    if has_constant:
        return ("the scene's fog or media glows on its own (a constant layer), which key "
                "times would scale with their weights")
    return None



@dataclass
class KeyTimePlan:
    """What a key-time bake of ``scene`` for ``request`` renders (``format()`` for people,
    ``to_json()``), as :class:`povsky.bake.plan.Plan` for the steerable basis."""

    scene: Path
    ctx: BakeContext
    request: Request
    keytimes: KeyTimes
    why: str
    lit: np.ndarray  # (F,) bool: frames with the sun up (the key times' frames)
    sky_colour: str = "none"
    visibility: dict | None = None
    estimate: dict = field(default_factory=dict)
    seconds: float = 0.0
    mode: str = "keytimes"
    basis: str = "keytimes"
    sun = None  # no steerable sun pass

    @property
    def n_keys(self) -> int:
        return int(len(self.keytimes.key_suns))

    @property
    def overcast(self) -> bool:
        return bool(np.any(self.request.b < 1.0))

    def format(self) -> str:
        kt = self.keytimes
        lines = [f"povsky plan: {self.scene}",
                 f"  bake directory: {self.ctx.directory}",
                 f"  request: {self.request.description} ({len(self.request)} frames, "
                 f"{int(np.count_nonzero(self.lit))} with the sun up)",
                 f"  size {self.ctx.options.size[0]}x{self.ctx.options.size[1]}, quality "
                 f"{self.ctx.options.quality.name}",
                 f"  basis: key times, because {self.why}",
                 f"  {kt.format()}",
                 "  keys (the pilot's choice):"]
        from povsky.daylight.frames import math_to_compass

        for i, s in enumerate(kt.key_suns):
            az, el = math_to_compass(s)
            j = int(np.argmax(self.request.suns @ s))
            when = (f"{self.request.times[j]:%H:%M}, " if self.request.times is not None
                    else "")
            lines.append(f"    key {i + 1}: {when}sun az {float(az):.1f} el {float(el):.1f}")
        est = self.estimate
        lines.append(f"  estimate: {est.get('radiosity_renders')} radiosity renders + "
                     f"{est.get('direct_frames')} direct-sun frames, about "
                     f"{est.get('wall_seconds', 0):.0f} s wall on {est.get('jobs')} jobs")
        lines.append("  the steerable sky basis and sun keys (--basis steerable) cover any sun "
                     "and day; `povsky view` uses them")
        return "\n".join(lines)

    def summary(self) -> str:
        n_dark = int(np.count_nonzero(self.keytimes.dark)) if self.keytimes.dark is not None \
            else 0
        return (f"plan (key times): {self.n_keys} radiosity renders of the clear sky and sun"
                + (" + the overcast image" if self.overcast else "")
                + f" + {int(np.count_nonzero(self.lit)) - n_dark} direct-sun frames "
                f"(pilot error {self.keytimes.report.get('error_max', 0):.3g} <= "
                f"{self.keytimes.tolerance:g}); why: {self.why}")

    def to_json(self) -> dict:
        kt = self.keytimes
        return {"scene": str(self.scene), "bake_dir": str(self.ctx.directory),
                "size": list(self.ctx.options.size), "quality": self.ctx.options.quality.name,
                "mode": self.mode, "basis": {"chosen": "keytimes", "why": self.why},
                "request": self.request.summary(),
                "keytimes": {"keys": [[float(v) for v in s] for s in kt.key_suns],
                             "candidates": int(len(kt.candidate_suns)),
                             "reach_deg": kt.reach_deg, "tolerance": kt.tolerance,
                             "text": kt.format(), "pilot": kt.report},
                "sky_colour": self.sky_colour, "estimate": self.estimate,
                "visibility": self.visibility, "plan_seconds": round(self.seconds, 3)}

    def images_to_render(self) -> list[str]:
        """The key times, the overcast image (b < 1) and the direct-sun frames, in words."""
        est = self.estimate or {}
        return ([f"{self.n_keys} key times"] + (["the overcast image"] if self.overcast else [])
                + [f"{est.get('direct_frames', 0)} direct-sun frames"])

    def needs_rendering(self) -> bool:
        """Always: a key-time plan is made for a day the directory does not hold yet."""
        return True

    def estimated_seconds(self) -> float:
        return float((self.estimate or {}).get("wall_seconds", 0))

    def counts(self) -> dict:
        """The day row's numbers: no sky images and no order (key times have none)."""
        est = self.estimate
        return {"mode": "keytimes", "basis": "keytimes", "order": None, "fit": None,
                "images": int(est["radiosity_renders"]), "sky_images": 0,
                "overcast_images": int(self.overcast),
                "lamps_images": int(est["radiosity_renders"]) - self.n_keys
                - int(self.overcast), "sun_keys": self.n_keys,
                "sun_direct_frames": int(est["direct_frames"]), "key_choice": "key-time pilot",
                "radiosity_renders": int(est["radiosity_renders"]),
                "summary": self.summary()}

    def sun_pass_timings(self, timings: dict) -> dict:
        """The direct-sun frames are timed on their own (:func:`bake_keytimes`)."""
        wall = float(timings["wall_seconds"])
        return {"direct": [float(s) for s in timings.get("direct_seconds", [])], "wall": wall,
                "share": (float(timings.get("direct_wall_seconds", 0.0)) / wall
                          if wall > 0 else 0.0)}

    def manifest_section(self) -> dict:
        return {"mode": self.mode, "basis": "keytimes", "why": self.why,
                "request": self.request.summary(), "sky_colour": self.sky_colour,
                "error_max": self.keytimes.report.get("error_max"),
                "budget": self.keytimes.report.get("budget")}


def _pilot_runner(options: BakeOptions) -> JobRunner:
    from povsky.bake.plan import pilot_runner

    return pilot_runner(options)


def make_keytime_plan(scene: Path, options: BakeOptions, request: Request, why: str, *,
                      runner: JobRunner | None = None, sky_colour: str = "none",
                      tolerance: float = DEFAULT_KEY_TOLERANCE, ahead: bool = False
                      ) -> KeyTimePlan:
    """The key times' pilot for ``request``'s lit frames (after the sky-visibility probe),
    into the bake directory (locked meanwhile); nothing full size, unless ``ahead`` (the plan
    is baked next): then the bake's renders that do not depend on the pilot render in its
    pass (:func:`povsky.bake.keytimes.plan_keytimes`)."""
    start = time.perf_counter()
    ctx = prepare(scene, options)
    lit = np.asarray(request.suns[:, 2] > 0)
    if runner is None:
        runner = _pilot_runner(options)
    lock = acquire_lock(ctx.directory)
    try:
        # the sky-visibility probe renders in the pilot's pass and is judged before its fit
        kt = plan_keytimes(ctx, request.suns[lit], runner, tolerance=tolerance,
                           b=request.b[lit], sky_colour=sky_colour, probe=True,
                           ahead=ahead)
        visibility = kt.report.pop("visibility")
    finally:
        lock.release()
    plan = KeyTimePlan(Path(scene), ctx, request, kt, why, lit, sky_colour, visibility)
    n_dark = int(np.count_nonzero(kt.dark)) if kt.dark is not None else 0
    n_rad = plan.n_keys + int(plan.overcast) + int(
        ctx.options.lights == "keep" and ctx.analysis.has_lamps)
    n_direct = int(np.count_nonzero(lit)) - n_dark
    rad = estimate(ctx, n_rad, n_rad)
    sun = sun_estimate(ctx, 0, n_direct)
    plan.estimate = {"radiosity_renders": n_rad, "direct_frames": n_direct,
                     "jobs": rad["jobs"], "seconds_per_image": rad["seconds_per_image"],
                     "wall_seconds": round(rad["wall_seconds"]
                                           + float(sun.get("wall_seconds", 0.0)), 2),
                     "source": rad["source"]}
    plan.seconds = time.perf_counter() - start
    return plan


class KeyTimeBakeResult(BakeResult):
    """A finished key-time bake (its manifest points at ``keytimes.json``)."""

    def summary(self) -> str:
        t = self.timings
        kt = self.manifest.get("keytimes") or {}
        return (f"baked key times into {self.directory}: {kt.get('keys')} radiosity renders "
                "of the clear sky and sun"
                + (" + the overcast image" if kt.get("overcast") else "")
                + f" + {kt.get('direct_frames')} direct-sun frames ({t['rendered']} rendered, "
                f"{t['reused']} reused) in {t['wall_seconds']:.1f} s")


def execute_keytime_plan(plan: KeyTimePlan, runner: JobRunner | None = None
                         ) -> KeyTimeBakeResult:
    """Render the key times (:func:`povsky.bake.keytimes.bake_keytimes`: the day is added to
    ``keytimes.json``, the days baked before stay) and write the manifest that says the
    directory holds them (atomically, after ``keytimes.json``, all under the bake's lock):
    a steerable basis the directory holds stays as it was (:func:`povsky.bake.manifest.merge`)
    and this day's request is added to the manifest's ``plan`` list."""
    ctx = plan.ctx
    lock = acquire_lock(ctx.directory)
    try:
        timings = bake_keytimes(ctx, plan.keytimes, runner, overcast=plan.overcast,
                                sky_colour=plan.sky_colour, request=plan.request.summary())
        data = manifest_data(ctx, [], extra={"plan": plan.manifest_section()})
        lit = int(np.count_nonzero(plan.lit))
        n_dark = int(np.count_nonzero(plan.keytimes.dark)) \
            if plan.keytimes.dark is not None else 0
        data["basis"] = KEYTIMES_BASIS
        data["keytimes"] = {"file": KEYTIMES_FILE, "keys": plan.n_keys,
                            "overcast": plan.overcast, "direct_frames": lit - n_dark,
                            "sky_colour": plan.sky_colour,
                            "days": len(read_days(ctx.directory))}
        data = manifest.merge(manifest.read_if_valid(ctx.directory), data, "keytimes")
        manifest.write(ctx.directory, data)
    finally:
        lock.release()
    return KeyTimeBakeResult(ctx.directory, data, timings)


def extend_keytime_direct(bake_dir: str | Path, suns, runner: JobRunner | None = None,
                          quiet: bool = False) -> dict | None:
    """:func:`extend_keytime_day` at b = 1: only the missing direct-sun frames."""
    return extend_keytime_day(bake_dir, suns, 1.0, runner, quiet)


def extend_keytime_day(bake_dir: str | Path, suns, b=1.0, runner: JobRunner | None = None,
                       quiet: bool = False) -> dict | None:
    """Render what the key-time day serving ``suns`` (F, 3) at cloudiness ``b`` (a number or
    (F,)) lacks, and add it to that day's section of ``keytimes.json`` (the other days as
    they are): the direct sun (radiosity off, cheap) of suns the keys cover but the day has
    not rendered (a still between the day's frames), and the overcast image when a frame
    with the sun up has b < 1 and the day was baked clear (one radiosity render, as a
    steerable bake's).  Returns the timings, or None when nothing was missing.  Suns off the
    key times' path are not rendered (the compositor refuses them with the fix)."""
    from povsky.bake.baker import ensure_images
    from povsky.bake.context import options_from_record
    from povsky.bake.keyrecord import key_times, pick_day, read_days, replace_day
    from povsky.bake.provenance import rerun_scene
    from povsky.daylight.frames import math_to_compass
    from povsky.daylight.photometry import beam_colour
    from povsky.daylight.sunpath import find_directions
    from povsky.pov.lights import overcast_light, sun_light

    bake_dir = Path(bake_dir).resolve()
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])

    def missing() -> tuple[int, dict, list[np.ndarray], bool]:
        days = read_days(bake_dir)
        i = pick_day(days, s)
        data, kt = days[i], key_times(days[i])
        _, el = math_to_compass(s)
        want = (s[:, 2] > 0) & (np.atleast_1d(beam_colour(el, 1.0)) > 0) & kt.covers(s)
        known = [e["direction"] for e in data["direct"]] + list(data.get("dark", []))
        todo = [x for x in s[want] if find_directions(known, x[None, :])[0] < 0]
        cloudy = bool(np.any((s[:, 2] > 0) & (bb < 1.0)) and data.get("overcast") is None)
        return i, data, todo, cloudy

    if not any(missing()[2:]):
        return None
    lock = acquire_lock(bake_dir, wait=True, quiet=quiet)
    try:
        i, data, todo, cloudy = missing()
        if not todo and not cloudy:
            return None
        _, record = manifest.read(bake_dir)
        scene = rerun_scene(record, bake_dir, "the key times")
        options = options_from_record(record.get("options") or {}, bake_dir, quiet=quiet)
        if tuple(options.size) != tuple(int(v) for v in data["size"]):
            options = replace(options, size=tuple(int(v) for v in data["size"]))
        ctx = prepare(scene, options)
        lights = ([overcast_light()] if cloudy else []) + [sun_light(x, kind="sun")
                                                            for x in todo]
        records, timings = ensure_images(ctx, lights, runner,
                                         what=("overcast image and " if cloudy else "")
                                         + "direct sun", frames_per_process=24)
        keep = ("key", "file", "sha256", "pixel_sha256", "seconds")
        if cloudy:
            data = {**data, "overcast": {k: records[0][k] for k in keep if k in records[0]}}
            records = records[1:]
        data = {**data, "direct": list(data["direct"]) + [
            {"direction": [float(v) for v in x], **{k: r[k] for k in keep if k in r}}
            for x, r in zip(todo, records, strict=True)]}
        replace_day(bake_dir, i, data)
    finally:
        lock.release()
    return timings


class KeyTimeBasis:
    """Key times as a :class:`povsky.bake.basis.protocol.Basis`."""

    name = KEYTIMES_BASIS

    def why_not(self, request: Request | None, options: BakeOptions, *, sun: bool,
                full: bool, tolerance: float | None, sun_key_spacing: float | None,
                has_constant: bool | None = None) -> str | None:
        """:func:`not_keytimes`."""
        return not_keytimes(request, options, sun=sun, full=full, tolerance=tolerance,
                            sun_key_spacing=sun_key_spacing, has_constant=has_constant)

    def plan(self, scene: Path, options: BakeOptions, request: Request | None, *, why: str,
             runner: JobRunner | None = None, sky_colour: str = "none", ahead: bool = False,
             **plan_options: Any) -> BasisPlan:
        """:func:`make_keytime_plan` (``plan_options``, the steerable plan's, unused)."""
        assert request is not None  # why_not: key times serve no plan without a request
        return make_keytime_plan(scene, options, request, why, runner=runner,
                                 sky_colour=sky_colour, ahead=ahead)

    def execute(self, plan: BasisPlan, runner: JobRunner | None = None) -> BakeResult:
        """:func:`execute_keytime_plan`."""
        if not isinstance(plan, KeyTimePlan):
            raise PovskyError(f"{plan.ctx.directory}: a {plan.basis} plan is not a key-time "
                              "plan")
        return execute_keytime_plan(plan, runner)

    def holds(self, bake_dir: str | Path) -> bool:
        """Whether ``bake_dir`` holds key-time days (:func:`povsky.bake.bakedir.holds`)."""
        return bool(holds(Path(bake_dir))["keytime_days"])

    def extend(self, bake_dir: str | Path, suns, b, runner: JobRunner | None = None,
               quiet: bool = False) -> dict | None:
        """:func:`extend_keytime_day`."""
        return extend_keytime_day(bake_dir, suns, b, runner, quiet)

    def extension_missing(self, source: Any, bake_dir: Path, suns, b, what: str
                          ) -> str | None:
        """The first direct sun of the frames the key-time day ``source`` has not rendered,
        or its missing overcast image (a frame with the sun up at b < 1)."""
        from povsky.bake.keyrecord import beam_colours
        from povsky.daylight.frames import math_to_compass

        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        bb = np.broadcast_to(np.asarray(b, dtype=float), s.shape[:1])
        up = s[:, 2] > 0
        lit = up & (beam_colours(s, 1.0) > 0)
        for x in s[lit]:
            try:
                source.composer.direct(x)
            except PovskyError:
                az, el = math_to_compass(x)
                return (f"{source.path}: the direct sun at az {float(az):.1f}, el "
                        f"{float(el):.1f} is not rendered yet")
        if np.any(up & (bb < 1.0)) and source.composer.data.get("overcast") is None:
            return f"{source.path}: its key-time day has no overcast image (for b < 1)"
        return None

    def extended(self, what: str, timings: dict) -> str:
        return (f"rendered the key times' missing images for {what} (direct sun, overcast): "
                f"{timings['rendered']} ({timings['reused']} reused) in "
                f"{timings['wall_seconds']:.1f} s")


#: The key-time basis (:func:`povsky.bake.basis.choose.basis_named`).
KEYTIMES = KeyTimeBasis()
