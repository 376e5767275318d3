"""The scene's own sun: which light_source is one, its design, and what ``--scene-sun`` does.

POV-Ray daylight scenes carry their own sun.  A light_source is a **sun** when it is

* ``parallel`` (form ``parallel``), or
* a point light farther from the origin than :data:`FAR_FACTOR` (100) times the scene's
  size ``R`` (form ``far point``), ``R`` being the largest distance from the origin of any
  camera's ``location`` or ``look_at`` (a camera without ``look_at``: at least 1 unit; no
  camera: 1, POV-Ray's default camera).

and not a ``spotlight``, ``cylinder``, ``shadowless`` or ``projected_through`` light, not
inside a ``light_group`` and not only ``#declare``d without being used.  Of several suns the
brightest (luminance) is *the scene's sun*; the others stay in the lamps layer, with a
warning.  A light whose body holds conditional directives (``#if (AreaLight=on) area_light
... #end`` inside the block) is read in the branches POV-Ray takes (the probe decides them,
:mod:`povsky.pov.lightdirectives`); one holding other directives, or whose runs take different
branches, is not read, and a bake that would add povsky's sun beside it is refused naming its
line (:meth:`SunSearch.check_unread`): never two suns.

Positions, colours and area_light axes are often computed (``#declare``d vectors,
``vrotate``, sunpos.inc's ``SunPos``, transforms after the location), so unless every light
and camera is a plain literal, POV-Ray evaluates them: the **probe**
(:mod:`povsky.pov.sunprobe`) parses a rewritten copy in which each light_source and camera
prints, with ``#debug`` just before its closing brace, its location, point_at, colour and
area axes after its transforms (:mod:`povsky.pov.lightbody` says which transform applies to
what), and ends with ``#error`` right after the scene: nothing is rendered.  A block inside a
macro or loop prints once per run (it is a sun only if every run is); a light that never runs
is not in the scene.  The probe costs one POV-Ray start-up plus the scene's parse time
(:mod:`povsky.pov.sunprobe`) and is cached in the bake's
``sdl/`` directory by the scene's file hashes; scenes whose lights and cameras are literals
need no probe at all.

``--scene-sun`` (:data:`SCENE_SUN_MODES`, default ``replace``):

* ``replace``: the scene's sun is removed from the lamps layer (the rewrite makes it a black
  light, :func:`povsky.pov.rewrite.plan` ``removed``) and povsky's moving sun takes its
  design (:meth:`SunSearch.style`): its colour tint (rgb / luminance, luminance
  ``0.2126 r + 0.7152 g + 0.0722 b``) multiplies the beam and the disc, so the beam's
  luminance is povsky's photometry unchanged; an ``area_light`` sun stays soft: povsky's
  parallel light at 1e6 units gets an area_light of the same angular size (full axis lengths
  with ``orient``, else their parts across the sun's direction, both as seen from the origin)
  and the same sample counts, ``adaptive``, ``circular`` and ``orient``.  ``jitter`` is
  dropped (it is random: images would not add up or repeat), with a note.
* ``keep``: the scene's sun stays in the lamps layer as written (fixed in the sky); povsky's
  sun is still added unless ``--no-sun`` (two suns).
* ``drop``: the scene's sun is removed and povsky's plain (white, sharp) sun is used.

Every other light stays in the lamps layer in every mode.  Directions are in the scene's
frame (towards the sun): a parallel light's is ``location - point_at``, a far point's
``location`` (seen from the origin).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from povsky.errors import PovskyError
from povsky.pov.analysis import Block, SceneAnalysis, Vec3
from povsky.pov.lightbody import Body, camera_body, light_body
from povsky.pov.lightdirectives import branching, marks, resolve, taken_branches
from povsky.pov.lights import AreaSun, SunStyle
from povsky.pov.rewrite import block_key
from povsky.pov.sunprobe import ProbeItem, run_probe
from povsky.pov.tokenizer import Token, TokenKind, match_braces, tokenize

__all__ = ["FAR_FACTOR", "SCENE_SUN_MODES", "AreaLight", "LightFinding", "SunSearch",
           "check_mode", "find_scene_suns"]

SCENE_SUN_MODES = ("replace", "keep", "drop")
#: A point light farther than this many times the scene's size R is a sun.
FAR_FACTOR = 100.0
#: Rec. 709 luminance of linear rgb.
LUMA = (0.2126, 0.7152, 0.0722)
_NOT_SUN = ("spotlight", "cylinder", "shadowless", "projected_through")


def check_mode(mode: str) -> str:
    """``mode`` if it is one of :data:`SCENE_SUN_MODES`, else a PovskyError."""
    if mode not in SCENE_SUN_MODES:
        raise PovskyError(f"--scene-sun must be one of {', '.join(SCENE_SUN_MODES)}, "
                          f"not {mode!r}")
    return mode


# --- results ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class AreaLight:
    """A sun's ``area_light``: axes after its transforms (scene units) and its options."""

    axes: tuple[Vec3, Vec3]
    samples: tuple[int, int]
    adaptive: int | None
    circular: bool
    orient: bool
    jitter: bool
    size_deg: tuple[float, float]  # full angular size of each axis, seen from the origin

    def text(self) -> str:
        opts = [f"{self.samples[0]}x{self.samples[1]} samples",
                f"{self.size_deg[0]:.3g}° x {self.size_deg[1]:.3g}°"]
        opts += [w for w, on in (("circular", self.circular), ("orient", self.orient),
                                 ("jitter", self.jitter)) if on]
        if self.adaptive is not None:
            opts.append(f"adaptive {self.adaptive}")
        return "area_light " + ", ".join(opts)

    def to_dict(self) -> dict:
        return {"axes": [list(a) for a in self.axes], "samples": list(self.samples),
                "adaptive": self.adaptive, "circular": self.circular, "orient": self.orient,
                "jitter": self.jitter, "size_deg": list(self.size_deg)}


@dataclass(frozen=True)
class LightFinding:
    """One light_source block and what povsky made of it."""

    block: Block
    where: str  # file:line, the file relative to the scene directory
    status: str  # "sun", "lamp", "instance", "unread", "not in scene"
    reason: str
    form: str | None = None  # "parallel" | "far point" (suns)
    location: Vec3 | None = None
    direction: Vec3 | None = None  # towards the light, scene frame
    distance: float | None = None
    colour: Vec3 | None = None
    area: AreaLight | None = None
    evaluated: str | None = None  # "literal" | "povray"
    runs: int = 1
    notes: tuple[str, ...] = ()

    @property
    def luminance(self) -> float | None:
        if self.colour is None:
            return None
        return sum(w * c for w, c in zip(LUMA, self.colour, strict=True))

    @property
    def tint(self) -> Vec3 | None:
        """rgb / luminance (None for a grey light or an unknown colour)."""
        lum = self.luminance
        if self.colour is None or lum is None or lum <= 0:
            return None
        tint = tuple(c / lum for c in self.colour)
        if max(abs(t - 1.0) for t in tint) < 1e-6:
            return None
        return tint  # type: ignore[return-value]

    def describe(self) -> str:
        parts = [self.form or self.status]
        if self.colour is not None:
            parts.append("colour <{:.4g}, {:.4g}, {:.4g}>".format(*self.colour)
                         + (", tint <{:.4g}, {:.4g}, {:.4g}>".format(*self.tint)
                            if self.tint else " (white)"))
        if self.area is not None:
            parts.append(self.area.text())
        if self.direction is not None:
            parts.append("direction <{:.4f}, {:.4f}, {:.4f}>".format(*self.direction))
        if self.distance is not None:
            parts.append(f"distance {self.distance:.4g}")
        if self.evaluated == "povray":
            parts.append("evaluated by POV-Ray")
        return ", ".join(parts)

    def to_dict(self) -> dict:
        return {"where": self.where, "line": self.block.line, "status": self.status,
                "reason": self.reason, "form": self.form,
                "location": _list(self.location), "direction": _list(self.direction),
                "distance": self.distance, "colour": _list(self.colour),
                "luminance": self.luminance, "tint": _list(self.tint),
                "area": self.area.to_dict() if self.area else None,
                "evaluated": self.evaluated, "runs": self.runs, "notes": list(self.notes)}


def _list(v) -> list[float] | None:
    return None if v is None else [float(c) for c in v]


@dataclass
class SunSearch:
    """Every light_source of a scene, which are suns, and the scene's sun (the brightest)."""

    lights: list[LightFinding]
    scale: float  # R
    scale_source: str
    probe: dict | None = None  # seconds, cached, error (None: no probe was needed)
    warnings: list[str] = field(default_factory=list)

    @property
    def suns(self) -> list[LightFinding]:
        return [f for f in self.lights if f.status == "sun"]

    @property
    def sun(self) -> LightFinding | None:
        """The scene's sun: the brightest sun (the first of equals), None if there is none."""
        suns = self.suns
        if not suns:
            return None
        return max(suns, key=lambda f: (f.luminance or 0.0, -suns.index(f)))

    def check_unread(self, mode: str) -> None:
        """PovskyError naming the first light_source whose directives povsky could not resolve
        (:mod:`povsky.pov.lightdirectives`) when povsky adds its own sun beside the scene's
        lights (``replace``/``drop``): that light may be the scene's sun, and two suns would
        cast two shadows."""
        if check_mode(mode) == "keep":
            return
        for f in self.lights:
            if f.status == "unread" and f.reason.startswith(_DIRECTIVES):
                raise PovskyError(
                    f"{f.where}: povsky cannot read this light_source ({f.reason}), so it "
                    "cannot tell whether it is the scene's sun, and its own sun beside it "
                    "could make two suns: write the block without those directives, or give "
                    "--scene-sun keep (it stays as written, beside povsky's sun)")

    def removed(self, mode: str) -> dict[tuple[Path, int], str]:
        """The blocks the rewrite blacks out for ``mode`` (:func:`povsky.pov.rewrite.plan`)."""
        sun = self.sun
        if sun is None or check_mode(mode) == "keep":
            return {}
        what = ("povsky's moving sun takes its design (--scene-sun replace)" if mode == "replace"
                else "povsky's plain sun is used instead (--scene-sun drop)")
        return {block_key(sun.block): f"the scene's sun ({sun.form}); {what}"}

    def style(self, mode: str) -> SunStyle | None:
        """The design povsky's sun takes (``replace`` only; None when it is the plain sun)."""
        sun = self.sun
        if sun is None or check_mode(mode) != "replace":
            return None
        area = None
        if sun.area is not None:
            a = sun.area
            area = AreaSun(size_deg=a.size_deg, samples=a.samples, adaptive=a.adaptive,
                           circular=a.circular, orient=a.orient)
        if sun.tint is None and area is None:
            return None
        return SunStyle(tint=sun.tint, area=area, source=sun.where)

    def references(self) -> list[Block]:
        """light_source blocks that are instances of the scene's sun (``light_source { Sun }``)."""
        sun = self.sun
        if sun is None or not sun.block.declared:
            return []
        return [f.block for f in self.lights
                if f.status == "instance" and f.reason.endswith(f" {sun.block.declared}")]

    def for_bake(self, analysis: SceneAnalysis, mode: str) -> SceneAnalysis:
        """``analysis`` as the bake sees it for ``mode``: without the removed sun's lamp
        reasons (so a scene lit only by its own sun has no lamps layer)."""
        if not self.removed(mode):
            return analysis
        gone = [f"light_source at {analysis.rel(b.file)}:{b.line}"
                for b in (self.sun.block, *self.references())]  # type: ignore[union-attr]
        reasons = list(analysis.lamp_reasons)
        for text in gone:
            if text in reasons:
                reasons.remove(text)
        return replace(analysis, lamp_reasons=reasons, has_lamps=bool(reasons))

    def action(self, mode: str) -> str:
        """What ``--scene-sun mode`` does with the scene's sun (one sentence)."""
        sun = self.sun
        if sun is None:
            return "the scene has no sun of its own; povsky's sun is the only one"
        if check_mode(mode) == "keep":
            return (f"keep: the scene's sun at {sun.where} stays in the lamps layer, fixed; "
                    "povsky's moving sun is added too unless --no-sun (two suns)")
        if mode == "drop":
            return (f"drop: the scene's sun at {sun.where} is removed; povsky's plain sun "
                    "(white, sharp) lights the scene")
        style = self.style(mode)
        design = []
        if style and style.tint:
            design.append("its tint <{:.4g}, {:.4g}, {:.4g}> (luminance unchanged)".format(
                *style.tint))
        if style and style.area:
            design.append("its softness ({:.3g}° x {:.3g}°, {}x{} samples)".format(
                *style.area.size_deg, *style.area.samples))
        taken = " and ".join(design) if design else "nothing (a white, sharp sun)"
        text = (f"replace: the scene's sun at {sun.where} is removed from the lamps layer; "
                f"povsky's moving sun takes {taken}")
        if sun.area is not None and sun.area.jitter:
            text += "; jitter is dropped (random: images would not add up)"
        return text

    def to_dict(self, mode: str) -> dict:
        sun = self.sun
        style = self.style(mode)
        return {"mode": mode, "sun": sun.where if sun else None,
                "action": self.action(mode), "far_factor": FAR_FACTOR,
                "scale": self.scale, "scale_source": self.scale_source,
                "style": style.to_dict() if style else None,
                "lights": [f.to_dict() for f in self.lights], "probe": self.probe,
                "warnings": list(self.warnings)}


# --- reading the blocks ------------------------------------------------------------------------


class _Files:
    def __init__(self, analysis: SceneAnalysis) -> None:
        self.analysis = analysis
        self.tokens: dict[Path, list[Token]] = {}
        self.pairs: dict[Path, dict[int, int]] = {}
        self._used: frozenset[str] | None = None
        self._groups: dict[Path, list[tuple[int, int]]] = {}

    def of(self, path: Path) -> tuple[list[Token], dict[int, int]]:
        key = path.resolve()
        if key not in self.tokens:
            self.tokens[key] = tokenize(self.analysis.sources[key], path)
            self.pairs[key] = match_braces(self.tokens[key])[0]
        return self.tokens[key], self.pairs[key]

    def used_names(self) -> frozenset[str]:
        """Every identifier that appears anywhere but right after ``#declare``/``#local``
        (one pass over the scene; asked once per declared light)."""
        if self._used is None:
            used = set()
            for path in self.analysis.files:
                tokens, _ = self.of(path)
                used.update(tok.text for i, tok in enumerate(tokens)
                            if tok.kind is TokenKind.IDENT
                            and not (i and tokens[i - 1].is_directive("declare", "local")))
            self._used = frozenset(used)
        return self._used

    def light_groups(self, path: Path) -> list[tuple[int, int]]:
        """The (open, close) brace indexes of the ``light_group { }`` blocks in ``path``."""
        key = path.resolve()
        if key not in self._groups:
            tokens, pairs = self.of(path)
            self._groups[key] = [(o, c) for o, c in pairs.items()
                                 if o > 0 and tokens[o - 1].is_ident("light_group")]
        return self._groups[key]


def _index_at(tokens: Sequence[Token], offset: int) -> int:
    lo, hi = 0, len(tokens)
    while lo < hi:
        mid = (lo + hi) // 2
        if tokens[mid].start < offset:
            lo = mid + 1
        else:
            hi = mid
    return lo


def _in_light_group(files: _Files, path: Path, k: int) -> bool:
    return any(o < k < c for o, c in files.light_groups(path))


def _declared_names(files: _Files, kind: str) -> frozenset[str]:
    names = set()
    for path in files.analysis.files:
        tokens, _ = files.of(path)
        for i in range(len(tokens) - 3):
            if (tokens[i].is_directive("declare", "local") and tokens[i + 2].is_punct("=")
                    and tokens[i + 3].is_ident(kind)):
                names.add(tokens[i + 1].text)
    return frozenset(names)


def _used(files: _Files, name: str) -> bool:
    """Whether ``name`` appears anywhere but in its own ``#declare name =``."""
    return name in files.used_names()


def _cameras(files: _Files) -> list[ProbeItem]:
    declared = _declared_names(files, "camera")
    items = []
    for path in files.analysis.files:
        tokens, pairs = files.of(path)
        for i, tok in enumerate(tokens):
            if tok.is_ident("camera") and i + 1 < len(tokens) and tokens[i + 1].is_punct("{"):
                close = pairs.get(i + 1)
                if close is None:
                    continue
                body = camera_body(tokens, files.analysis.sources[path.resolve()], i + 1, close,
                                   declared)
                items.append(ProbeItem(f"C{len(items)}", None, tok.file, tok.line, tokens, i + 1,
                                   close, body))
    return items


# --- evaluation ---------------------------------------------------------------------------------


def _vec(value) -> Vec3 | None:
    if isinstance(value, int | float):
        return (float(value),) * 3  # type: ignore[return-value]
    if isinstance(value, tuple) and len(value) >= 3:
        return (float(value[0]), float(value[1]), float(value[2]))
    return None


def _norm(v: Sequence[float]) -> float:
    return math.sqrt(sum(c * c for c in v))


def _literal_light(body: Body) -> dict | None:
    """The values of a literal light (no transforms), as the probe would print them."""
    if body.transforms or body.location is None or not body.colour_literal and body.colour:
        return None
    loc = _vec(body.location.value)
    if loc is None:
        return None
    out: dict = {"loc": loc, "col": _vec(body.colour_value) if body.colour else (1.0,) * 3}
    if out["col"] is None:
        return None
    out["point_at"] = (0.0, 0.0, 1.0)  # POV-Ray's default (measured)
    for word in ("point_at", "adaptive"):
        if word in body.items:
            value = body.items[word][1][0].value
            if value is None or (word == "adaptive" and isinstance(value, tuple)):
                return None
            out[word] = _vec(value) if word == "point_at" else [float(value)]  # type: ignore[arg-type]
    if "area_light" in body.items:
        exprs = body.items["area_light"][1]
        values = [e.value for e in exprs]
        if any(v is None for v in values):
            return None
        out["ax1"], out["ax2"] = _vec(values[0]), _vec(values[1])
        if isinstance(values[2], tuple) or isinstance(values[3], tuple):
            return None
        out["n"] = [float(values[2]), float(values[3])]  # type: ignore[arg-type]
    return out


def _literal_camera(body: Body) -> dict | None:
    if body.transforms or body.reference or body.problem:
        return None
    out = {}
    for word in ("location", "look_at"):
        if word in body.items:
            value = _vec(body.items[word][1][0].value)
            if value is None:
                return None
            out[word] = value
    return out


# --- the search ---------------------------------------------------------------------------------


def _scale(cameras: list[ProbeItem], values: dict[str, list[dict]]) -> tuple[float, str]:
    best, where = 0.0, ""
    if not cameras:
        return 1.0, "no camera: POV-Ray's default camera (R = 1)"
    for cam in cameras:
        for run in values.get(cam.id, []):
            loc = run.get("location", (0.0, 0.0, 0.0))
            r = max(_norm(loc), _norm(run["look_at"]) if "look_at" in run else 1.0)
            if r > best:
                best, where = r, f"camera at {cam.file.name}:{cam.line}"
    if best <= 0:
        return 1.0, "cameras not evaluated (R = 1)"
    return best, f"{where} (the larger of |location| and |look_at|)"


def _area(run: dict, body: Body, direction: Vec3, distance: float) -> AreaLight:
    a1, a2 = tuple(run["ax1"]), tuple(run["ax2"])
    orient = "orient" in body.flags

    def angular(axis) -> float:
        if not orient:  # the part across the sun's direction
            dot = sum(a * d for a, d in zip(axis, direction, strict=True))
            axis = tuple(a - dot * d for a, d in zip(axis, direction, strict=True))
        return math.degrees(2.0 * math.atan(_norm(axis) / (2.0 * distance)))

    n = [max(1, int(round(v))) for v in run.get("n", [1.0, 1.0])[:2]]
    adaptive = run.get("adaptive")
    return AreaLight(axes=(a1, a2), samples=(n[0], n[1]),  # type: ignore[arg-type]
                     adaptive=int(adaptive[0]) if adaptive else None,
                     circular="circular" in body.flags, orient=orient,
                     jitter="jitter" in body.flags, size_deg=(angular(a1), angular(a2)))


def _classify(item: ProbeItem, runs: list[dict], scale: float, evaluated: str,
              where: str) -> LightFinding:
    b = item.body
    block = item.block
    assert block is not None
    if not runs:
        return LightFinding(block, where, "not in scene",
                            "never ran when POV-Ray parsed the scene")
    run = runs[0]
    loc = tuple(run["loc"])
    colour = tuple(run["col"])
    notes = []
    if len(runs) > 1:
        notes.append(f"runs {len(runs)} times; the first run is described")
    parallel = "parallel" in b.flags
    if parallel:
        pa = tuple(run["point_at"])
        d = tuple(p - q for p, q in zip(loc, pa, strict=True))
    else:
        d = loc
    dist = _norm(loc)
    common = {"location": loc, "colour": colour, "distance": dist, "evaluated": evaluated,  # type: ignore[dict-item]
              "runs": len(runs)}
    far = all(_norm(r["loc"]) > FAR_FACTOR * scale for r in runs)
    if not parallel and not far:
        return LightFinding(block, where, "lamp",
                            f"a point light {dist:.4g} from the origin (a sun is farther than "
                            f"{FAR_FACTOR:g} R = {FAR_FACTOR * scale:.4g})", **common)
    if _norm(d) == 0:
        return LightFinding(block, where, "lamp", "a parallel light pointing at itself",
                            **common)
    direction = tuple(c / _norm(d) for c in d)
    area = None
    if "area_light" in b.items and "ax1" in run:
        area = _area(run, b, direction, max(dist, 1e-12))  # type: ignore[arg-type]
        if area.jitter:
            notes.append("jitter is dropped in povsky's renders (random)")
    form = "parallel" if parallel else "far point"
    reason = ("a parallel light" if parallel else
              f"a point light {dist:.4g} from the origin, > {FAR_FACTOR:g} R = "
              f"{FAR_FACTOR * scale:.4g}")
    return LightFinding(block, where, "sun", reason, form=form, direction=direction,  # type: ignore[arg-type]
                        area=area, notes=tuple(notes), **common)


_DIRECTIVES = "directives inside the light_source block"


def _resolve_directives(analysis: SceneAnalysis, raw: list, declared: frozenset[str],
                        probe: bool, cache_dir: Path | None) -> list:
    """``raw`` (block, tokens, pairs, open, close, body) with the bodies of blocks that hold
    conditional directives read again without them, in the branches POV-Ray takes (one probe
    run, :mod:`povsky.pov.lightdirectives`); a block that cannot be resolved keeps a problem
    naming why and where."""
    todo = []
    out = list(raw)
    for k, (block, tokens, _pairs, open_, close, body) in enumerate(raw):
        if body.problem != _DIRECTIVES:
            continue
        br = branching(tokens, open_, close)
        if br.problem:
            body.problem = f"{_DIRECTIVES}: {br.problem}"
            continue
        item = ProbeItem(f"D{k}", block, block.file, block.line, list(tokens), open_, close,
                         body, marks=tuple(marks(f"D{k}", tokens, open_, br)), marks_only=True)
        todo.append((k, item, br))
    if not todo:
        return out
    if not probe:
        for _, item, _ in todo:
            item.body.problem = f"{_DIRECTIVES}: POV-Ray must decide its branches (probe off)"
        return out
    runs, info = run_probe(analysis, [item for _, item, _ in todo], cache_dir,
                           cache_name="scene_sun_branches.json")
    for k, item, br in todo:
        block, tokens, pairs, open_, close, body = raw[k]
        if info.get("error"):
            body.problem = f"{_DIRECTIVES}: the probe of its branches failed ({info['error']})"
            continue
        taken = taken_branches(runs.get(item.id, []), br)
        if taken is None:
            body.problem = (f"{_DIRECTIVES}: " + ("its runs take different branches"
                                                  if runs.get(item.id) else "it never runs"))
            continue
        plain = resolve(tokens, open_, close, br, taken)
        new = light_body(plain, analysis.sources[block.file.resolve()], 0, len(plain) - 1,
                         declared)
        out[k] = (block, tokens, pairs, open_, close, new)
    return out


def find_scene_suns(analysis: SceneAnalysis, *, probe: bool = True,
                    cache_dir: Path | None = None) -> SunSearch:
    """Find the scene's suns (see the module docstring for the rule and the probe).

    ``probe=False`` never runs POV-Ray: lights that are not literal are then reported as
    ``unread``.  ``cache_dir`` keeps the probe's result (keyed by the scene's file hashes).
    """
    files = _Files(analysis)
    declared = _declared_names(files, "light_source")
    items: list[ProbeItem] = []
    findings: dict[str, LightFinding] = {}
    raw = []
    for block in analysis.blocks_of("light_source"):
        tokens, pairs = files.of(block.file)
        open_ = _index_at(tokens, block.open)
        close = pairs.get(open_)
        if close is None:
            continue
        body = light_body(tokens, analysis.sources[block.file.resolve()], open_, close,
                          declared)
        raw.append((block, tokens, pairs, open_, close, body))
    raw = _resolve_directives(analysis, raw, declared, probe, cache_dir)
    for block, tokens, _pairs, open_, close, body in raw:
        where = f"{analysis.rel(block.file)}:{block.line}"
        item = ProbeItem(f"L{len(items)}", block, block.file, block.line, tokens, open_, close,
                     body, bool(block.macro or block.conditional))
        not_sun = [w for w in _NOT_SUN if w in body.flags]
        if body.reference:
            findings[item.id] = LightFinding(block, where, "instance",
                                             f"an instance of the declared light {body.reference}")
        elif body.problem:
            findings[item.id] = LightFinding(block, where, "unread", body.problem)
        elif not_sun:
            findings[item.id] = LightFinding(block, where, "lamp", f"a {not_sun[0]} light")
        elif _in_light_group(files, block.file, open_ - 1):
            findings[item.id] = LightFinding(block, where, "lamp", "inside a light_group")
        elif block.declared and not _used(files, block.declared):
            findings[item.id] = LightFinding(block, where, "not in scene",
                                             f"declared as {block.declared} but never used")
        items.append(item)
    candidates = [i for i in items if i.id not in findings]
    cameras = _cameras(files)
    values: dict[str, list[dict]] = {}
    evaluated: dict[str, str] = {}
    pending = []
    for item in candidates:
        lit = None if item.conditional else _literal_light(item.body)
        if lit is None:
            pending.append(item)
        else:
            values[item.id], evaluated[item.id] = [lit], "literal"
    cams_pending = []
    for cam in cameras:
        lit = _literal_camera(cam.body)
        if lit is None:
            cams_pending.append(cam)
        else:
            values[cam.id] = [lit]
    point_lights = [i for i in candidates if "parallel" not in i.body.flags]
    need = pending or (cams_pending and point_lights)
    info = None
    warnings: list[str] = []
    if need and probe:
        probed = pending + [c for c in cams_pending if not c.body.reference and not c.body.problem]
        runs, info = run_probe(analysis, probed, cache_dir)
        skipped = set(info.get("skipped_ids", ()))
        for item in pending:
            if item.id in runs or (info.get("error") is None and item.id not in skipped):
                values[item.id], evaluated[item.id] = runs.get(item.id, []), "povray"
        for cam in cams_pending:
            if cam.id in runs:
                values[cam.id] = runs[cam.id]
        if info.get("error"):
            warnings.append(f"the scene-sun probe failed ({info['error']}): lights it could "
                            "not evaluate stay in the lamps layer")
        for where in info.get("skipped", ()):
            warnings.append(f"{where}: POV-Ray could not evaluate what povsky read of this "
                            "block; it is not treated as a sun")
    scale, scale_source = _scale(cameras, values)
    if cameras and point_lights and not any(c.id in values for c in cameras):
        warnings.append("no camera could be evaluated: the scene's size R is taken as 1, so "
                        "a point light farther than 100 units counts as a sun")
    out = []
    for item in items:
        where = f"{analysis.rel(item.file)}:{item.line}"
        if item.id in findings:
            out.append(findings[item.id])
        elif item.id not in values:
            out.append(LightFinding(item.block, where, "unread",  # type: ignore[arg-type]
                                    "not literal, and POV-Ray did not evaluate it"))
        else:
            out.append(_classify(item, values[item.id], scale, evaluated[item.id], where))
    search = SunSearch(out, scale, scale_source, info, warnings)
    sun = search.sun
    for other in search.suns:
        if other is not sun:
            search.warnings.append(
                f"{other.where}: another sun-like light ({other.form}); only the brightest, "
                f"{sun.where}, is the scene's sun: this one stays in the lamps layer")  # type: ignore[union-attr]
    return search

