"""The sun pass: the sun's beam rendered exactly at every frame, and the light it bounces.

A frame's composite is ``sky (the steerable basis) + C_f D_f + C_f sum_j w_fj (T_j - B_j)``
(the "five-phase" split of Radiance practice: a smooth basis for the sky, the sun direct and
exact), each term in the sky's units (kcd/m^2; :mod:`povsky.daylight.photometry`):

* ``D_f``: the **direct sun** of frame f: a radiosity-off render with a unit ``parallel`` light
  from the frame's own sun and its disc in an otherwise black sky (kind ``sun``).  Sharp
  shadows, sun patches through windows, highlights and light through glass come from POV-Ray
  itself.  Radiosity-off renders are mostly POV-Ray start-up (``docs/pov-facts.md``), so many
  frames run in one povray process (animation frames, :func:`povsky.bake.baker.ensure_images`).
* ``T_j - B_j``: the sun's **bounced light** at key sun ``j``: a radiosity render with the unit
  sun and a black sky (``sun-total``) minus the same render without radiosity (``sun-bare``).
  It varies smoothly with the sun, so a few keys serve every frame.  By default the sun pilot
  (:mod:`povsky.bake.sunpilot`, run by :func:`povsky.bake.plan.make_plan`) chooses the keys by
  measured error and fits the weights ``w_fj``: at each of its candidate suns the non-negative
  least-squares mix of *all* keys' pilot images closest to its own (``fit="nnls"``, stored as
  the manifest's ``sun.pilot.key_weights``), a frame taking its candidates' weights interpolated
  along their path (:meth:`povsky.bake.bakedir.Bake.sun_weights`).  With ``--sun-fit linear``
  the pilot still chooses the keys but ``w_fj`` interpolates linearly between the two keys
  either side (:func:`~povsky.daylight.sunpath.interpolation_weights`); with
  ``--sun-key-spacing`` (no pilot, :func:`plan_sun`) the keys are every ``key_spacing`` degrees
  of path (:func:`povsky.daylight.sunpath.path_keys`), weighted the same linear way.  When
  :func:`extend_sun` adds keys for frames off the pilot's path, the fitted weights no longer
  apply and the extended bake weights every frame linearly.
* ``C_f = b_f E_n(el_f) / pi``: the beam's colour, gensky's direct normal illuminance ``E_n``
  (klux) scaled by the cloudiness b.

Left out: frames with the sun at or below the horizon or b = 0 have no beam, so no sun render
at all.  Images are keyed like basis images, so a re-run renders nothing and a new request
reuses every image.  The manifest's ``sun`` section lists what was rendered.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from povsky.bake import manifest as _manifest
from povsky.bake.bakedir import off_sun_path, sun_groups
from povsky.bake.baker import RADIOSITY_FRAMES_PER_PROCESS, add_timings, ensure_images
from povsky.bake.context import (
    BakeContext,
    acquire_lock,
    existing_record,
    options_from_record,
    prepare,
)
from povsky.bake.provenance import rerun_scene
from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import SUN_DIAMETER_DEG, beam_colour
from povsky.daylight.sunpath import find_directions, path_keys
from povsky.errors import PovskyError
from povsky.pov.lights import sun_light
from povsky.pov.runner import JobRunner

if TYPE_CHECKING:
    from povsky.sky.models import CieSky

__all__ = ["DEFAULT_KEY_SPACING", "FRAMES_PER_PROCESS", "SUN_MODEL", "SunPlan", "bake_sun",
           "extend_sun", "plan_sun", "sun_needs"]

SUN_MODEL = "gensky"
#: Degrees of sun path between two fixed-spacing key suns (``docs/results.md``, the sun).
DEFAULT_KEY_SPACING = 15.0
#: Direct-sun frames per povray process.
FRAMES_PER_PROCESS = 24
_RECORD_KEYS = ("key", "file", "sha256", "pixel_sha256", "seconds")


@dataclass
class SunPlan:
    """Which frames get the sun's beam, and the key suns of its bounced light."""

    suns: np.ndarray  # (F, 3) every requested frame's sun, math frame
    b: np.ndarray  # (F,)
    lit: np.ndarray  # (F,) bool: the frame has a beam (sun above the horizon, b > 0)
    key_suns: np.ndarray  # (K, 3)
    key_spacing: float  # how far (deg) a frame may lie from the keys' path
    left_out: list[dict] = field(default_factory=list)
    #: (F,) bool: lit frames whose beam the pilot saw light nothing the camera sees
    dark: np.ndarray | None = None
    #: the sun pilot's report (:func:`povsky.bake.sunpilot.run_sun_pilot`), None: fixed spacing
    pilot: dict | None = None

    @property
    def rendered(self) -> np.ndarray:
        """(F,) bool: the frames that get a direct-sun render (lit and not dark)."""
        return self.lit if self.dark is None else self.lit & ~self.dark

    @property
    def n_direct(self) -> int:
        return int(np.count_nonzero(self.rendered))

    @property
    def bounced_negligible(self) -> bool:
        """True when the pilot found the bounced light within its tolerance without keys."""
        return self.pilot is not None and not len(self.key_suns) and bool(np.any(self.lit))

    def apply_pilot(self, result: dict) -> None:
        """Take the sun pilot's dark frames and keys (:func:`~povsky.bake.sunpilot.run_sun_pilot`
        on the lit frames) and list what they leave out."""
        report = result["report"]
        self.dark = np.zeros_like(self.lit)
        self.dark[np.nonzero(self.lit)[0][result["dark"]]] = True
        self.key_suns = np.asarray(result["keys"], dtype=float).reshape(-1, 3)
        self.key_spacing = float(result["reach_deg"])
        self.pilot = report
        n_dark = int(np.count_nonzero(self.dark))
        tol = report["tolerance"]
        if n_dark:
            dw, dh = report["dark_check"]["size"]
            self.left_out.append({
                "what": "sun renders", "images": n_dark,
                "reason": (f"{n_dark} frames' beam lights nothing the camera sees (a {dw}x{dh} "
                           "pilot render of each, the disc drawn "
                           f"{report['dark_check']['disc_deg']:g} deg wide, is black): their "
                           "direct sun is zero")})
        if self.bounced_negligible:
            self.left_out.append({
                "what": "bounced-light keys", "images": None,
                "reason": (f"the sun's bounced light is at most "
                           f"{report['bounced_share_max']:.3g} of a frame at the pilot's "
                           f"{report['candidates']} suns (--sun-tolerance {tol:g}): no key")})
        elif len(self.key_suns):
            n_fixed = len(path_keys(self.suns[self.lit], DEFAULT_KEY_SPACING))
            self.left_out.append({
                "what": "bounced-light keys", "images": max(0, n_fixed - len(self.key_suns)),
                "reason": (f"{len(self.key_suns)} keys chosen by the pilot's measured error "
                           f"(at most {report['error_max']:.3g} at its {report['candidates']} "
                           f"suns, --sun-tolerance {tol:g}) instead of {n_fixed} every "
                           f"{DEFAULT_KEY_SPACING:g} deg")})

    def lights(self) -> tuple[list, list, list]:
        """(direct lights of the rendered frames, sun-total and sun-bare lights of the keys)."""
        direct = [sun_light(s, kind="sun") for s in self.suns[self.rendered]]
        total = [sun_light(s, kind="sun-total") for s in self.key_suns]
        bare = [sun_light(s, kind="sun-bare") for s in self.key_suns]
        return direct, total, bare


def plan_sun(suns, b, key_spacing: float = DEFAULT_KEY_SPACING,
             sky: CieSky | None = None) -> SunPlan:
    """The sun pass for frames ``suns`` (F, 3) with cloudiness ``b`` under the bake's
    ``sky`` (None: the clear sky): what it renders and what it leaves out (frames without a
    beam; every frame under an overcast CIE type, whose beam is 0 whatever b)."""
    s = np.asarray(suns, dtype=float).reshape(-1, 3)
    s = s / np.linalg.norm(s, axis=1, keepdims=True)
    bb = np.broadcast_to(np.asarray(b, dtype=float), (s.shape[0],)).copy()
    _, el = math_to_compass(s)
    lit = beam_colour(el, bb, sky) > 0
    left: list[dict] = []
    night = int(np.count_nonzero(s[:, 2] <= 0))
    cloudy = int(np.count_nonzero((s[:, 2] > 0) & (bb <= 0)))
    if sky is not None and sky.overcast and np.any((s[:, 2] > 0) & (bb > 0)):
        n = int(np.count_nonzero((s[:, 2] > 0) & (bb > 0)))
        left.append({"what": "sun renders", "images": n,
                     "reason": f"{n} frames are under {sky.name}, an overcast CIE type: no "
                               "beam"})
    if night:
        left.append({"what": "sun renders", "images": night,
                     "reason": f"{night} frames have the sun at or below the horizon: no beam"})
    if cloudy:
        left.append({"what": "sun renders", "images": cloudy,
                     "reason": f"{cloudy} frames are overcast (b = 0): no beam"})
    keys = s[lit][path_keys(s[lit], key_spacing)] if np.any(lit) else np.zeros((0, 3))
    return SunPlan(s, bb, lit, keys, float(key_spacing), left)


def _entry(record: dict) -> dict:
    return {"direction": record["direction"], **{k: record[k] for k in _RECORD_KEYS}}


def _intact(ctx: BakeContext, entries: list[dict]) -> list[dict]:
    """The entries of an earlier sun section whose images are still there, unchanged."""
    out = []
    for e in entries:  # the entry as its record has it: never a file the record does not name
        record = existing_record(ctx, e["key"])
        if record is not None and e.get("file") == record["file"] \
                and e.get("sha256") == record["sha256"]:
            out.append(e)
    return out


def bake_sun(ctx: BakeContext, plan: SunPlan, previous: dict | None = None,
             runner: JobRunner | None = None) -> tuple[dict, dict]:
    """Render the plan's missing sun images; return the manifest's ``sun`` section and
    timings.  ``previous`` (an earlier ``sun`` section) keeps its intact direct frames, so
    one bake directory serves several requests; the bounced light's keys are this plan's."""
    direct, total, bare = plan.lights()
    if total and len(total) != len(bare):
        raise PovskyError("internal: sun-total and sun-bare keys differ")
    d_rec, d_t = ensure_images(ctx, direct, runner, what="direct sun frames",
                               frames_per_process=FRAMES_PER_PROCESS)
    b_rec, b_t = ensure_images(ctx, bare, runner, what="sun keys without radiosity",
                               frames_per_process=FRAMES_PER_PROCESS)
    t_rec, t_t = ensure_images(ctx, total, runner, what="sun keys with radiosity",
                               frames_per_process=RADIOSITY_FRAMES_PER_PROCESS)
    current = {r["key"]: _entry(r) for r in d_rec}  # ensure_images checked these already
    older = [e for e in (previous or {}).get("direct", []) if e["key"] not in current]
    entries = {e["key"]: e for e in _intact(ctx, older)} | current
    dark = [[float(v) for v in s] for s in plan.suns[plan.dark]] if plan.dark is not None else []
    known = [e["direction"] for e in entries.values()]
    old_dark = [d for d in (previous or {}).get("dark", [])
                if find_directions(known + dark, [d])[0] < 0]
    indirect, groups = _merged_keys(ctx, plan, previous, [
        {"direction": t["direction"], "total": _entry(t), "bare": _entry(b)}
        for t, b in zip(t_rec, b_rec, strict=True)])
    mine = groups[-1] if groups and groups[-1].get("current") else None
    section = {
        "model": SUN_MODEL, "disc_deg": SUN_DIAMETER_DEG, "key_spacing_deg": plan.key_spacing,
        "direct": list(entries.values()),
        "dark": old_dark + dark,
        "indirect": indirect,
        "bounced_negligible": plan.bounced_negligible if mine else bool(
            (previous or {}).get("bounced_negligible", False)),
        "left_out": plan.left_out,
        "groups": [{k: v for k, v in g.items() if k != "current"} for g in groups],
    }
    pilot = plan.pilot if mine else (previous or {}).get("pilot")
    if pilot is not None:
        section["pilot"] = pilot
    timings = add_timings(d_t, b_t, t_t) | {"direct_seconds": d_t["render_seconds"]}
    return section, timings


def _merged_keys(ctx: BakeContext, plan: SunPlan, previous: dict | None,
                 mine: list[dict]) -> tuple[list[dict], list[dict]]:
    """The bounced light's keys and key groups after this plan (:func:`sun_groups`): an earlier
    request's group whose images are intact is kept (a December bake into a June bake keeps
    June's keys and pilot), unless this plan's keys include all of its own; this plan's keys
    (``mine``, with its pilot) are one group more, when it has keys or a pilot."""
    indirect: list[dict] = []
    index: dict[str, int] = {}

    def add(entry: dict) -> int:
        key = entry["total"]["key"]
        if key not in index:
            index[key] = len(indirect)
            indirect.append(entry)
        return index[key]

    old_entries = (previous or {}).get("indirect", [])
    kept = []
    mine_keys = {e["total"]["key"] for e in mine}
    for group in sun_groups(previous) if previous else []:
        members = [old_entries[i] for i in group["keys"] if i < len(old_entries)]
        if len(members) != len(group["keys"]):
            continue
        own = {e["total"]["key"] for e in members}
        if (mine or plan.pilot is not None) and own <= mine_keys and (own or not mine):
            continue  # this plan's keys cover the group's: its group replaces it
        if any(len(_intact(ctx, [e["total"], e["bare"]])) != 2 for e in members):
            continue  # an image of it is gone or changed: the group cannot be composed
        kept.append((group, members))
    groups = [{"keys": [add(e) for e in members], "pilot": group["pilot"],
               "key_spacing_deg": group["key_spacing_deg"],
               "bounced_negligible": group["bounced_negligible"]} for group, members in kept]
    if mine or plan.pilot is not None or not groups:
        groups.append({"keys": [add(e) for e in mine], "pilot": plan.pilot,
                       "key_spacing_deg": plan.key_spacing,
                       "bounced_negligible": plan.bounced_negligible, "current": True})
    return indirect, groups


def _bake_sky(manifest: dict) -> CieSky | None:
    """The bake's sky model from its manifest's options (None when not recorded)."""
    from povsky.sky.models import parse_sky_model

    model = (manifest.get("options") or {}).get("sky")
    try:
        return parse_sky_model(model) if model else None
    except PovskyError:
        return None


def sun_needs(bake_dir: Path, suns, b, key_spacing: float | None
              ) -> tuple[dict, SunPlan, np.ndarray] | None:
    """(manifest, plan, new keys) of what ``suns``/``b`` need of the sun that the bake at
    ``bake_dir`` lacks, or None when it has all of it."""
    _, manifest = _manifest.read(bake_dir)
    previous = manifest.get("sun")
    spacing = float(key_spacing or (previous or {}).get("key_spacing_deg", DEFAULT_KEY_SPACING))
    plan = plan_sun(suns, b, spacing, _bake_sky(manifest))
    known = [e["direction"] for e in (previous or {}).get("direct", [])]
    dark = list((previous or {}).get("dark", []))
    plan.dark = plan.lit & (find_directions(dark, plan.suns) >= 0) if dark else None
    need_direct = np.count_nonzero(find_directions(known + dark, plan.suns[plan.lit]) < 0)
    if previous is None:
        return manifest, plan, plan.key_suns
    # keys only where no key group of the bake reaches, as a group of their own: the bake's
    # groups (their pilots' fitted weights) stay as they are
    lit = plan.suns[plan.lit]
    far = lit[off_sun_path(previous, lit)]
    keys = far[path_keys(far, plan.key_spacing)] if len(far) else np.zeros((0, 3))
    if need_direct == 0 and not len(keys):
        return None
    return manifest, plan, keys


def extend_sun(bake_dir: Path, suns, b, runner: JobRunner | None = None,
               key_spacing: float | None = None, quiet: bool = False) -> dict | None:
    """Render what frames ``suns`` / ``b`` need of the sun into an existing bake directory
    (their direct-sun images, and bounced-light keys where the bake's keys do not reach
    them) and update its manifest.  Returns the timings, or None when nothing was missing.

    The bake's scene is prepared again from the manifest's ``options``, so the new images are
    keyed and rendered exactly like the bake's own; a scene changed since the bake is refused.
    When another povsky holds the bake's lock (another still rendering its sun), this waits
    for it, saying so unless ``quiet``, and then looks again at what is missing.
    """
    bake_dir = Path(bake_dir).resolve()  # once, at the boundary ('../BAKE' from a subfolder)
    if sun_needs(bake_dir, suns, b, key_spacing) is None:
        return None
    lock = acquire_lock(bake_dir, wait=True, quiet=quiet)
    try:
        needs = sun_needs(bake_dir, suns, b, key_spacing)  # what the other one left to do
        if needs is None:
            return None
        manifest, plan, keys = needs
        scene = rerun_scene(manifest, bake_dir, "the bake's images")
        options = options_from_record(manifest.get("options") or {}, bake_dir, quiet=quiet)
        ctx = prepare(scene, options)
        plan.key_suns = keys
        section, timings = bake_sun(ctx, plan, manifest.get("sun"), runner)
        manifest["sun"] = section
        _manifest.write(bake_dir, manifest)
    finally:
        lock.release()
    return timings
