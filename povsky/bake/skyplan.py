"""The plan adds what the request's per-frame skies need (one bake for all the weather).

A request may give each frame its own sky (:attr:`povsky.bake.request.Request.skies`: another
CIE general type than the bake's, or a weather file's Perez skies with their absolute scale).
Such a frame is composed from the bake's images by the least squares of
:mod:`povsky.sky.anysky` (its illuminance metric), so the plan checks every such frame's fit
error on the basis it has planned (key suns, overcast image) and adds images until each frame
is within the sky tolerance, cheapest first by the error they remove per image:

* **the overcast image** ``(1 + 2 u_z)/3`` (one image), a second gradation;
* **more sky directions**: the bake's order-N direction table's directions (``L2 P(u . d)``,
  the same image kind as a key sun), which the key suns of one day do not span.  The table's
  zenith direction is itself a gradation: ``L2(u_z) P(u_z)`` depends on ``u_z`` alone.

Measured on a 21 June day at 40 deg N (27 frames, 06:00-19:00), 5 key suns of order 2 in
CIE 12, grey: a CIE 3 day's worst error 0.116 -> 0.0014 with one image (the zenith lobe; the
overcast image would give 0.0025), CIE 15 0.059 -> 0.021 with 3 directions (the bake's own
CIE 12 sky has 0.024 on the 5 key suns), CIE 8 0.143 -> 0.019.

No third image kind is added (the gradation ``g(u_z)`` alone or times the lobes): on the same
day and basis the three best gradations of the family
(:func:`povsky.sky.anysky.extra_gradations`) lower CIE 15 from 0.059 to 0.051 for 3 images,
where 3 directions reach 0.021; for CIE 3 the zenith lobe does what they do
(``docs/anysky.md``).

**Tolerance.** A frame passes when its relative RMS illuminance error (anysky's
``illuminance`` measure), of its grey sky and of each colour channel of its coloured sky
(:data:`CHANNELS`: composites are coloured by default), is at most ``max(tolerance, 1.05 x
complete)``: ``tolerance`` is the plan's ``--tolerance`` when given, else
:data:`SKY_FIT_TOLERANCE` (the goal, 0.02), and ``complete`` the error of the same
frame on every candidate (the complete order-N basis with the overcast image): what no image
of this order can improve (the indicatrix's order is the pilot's choice, ``--tolerance``).
Frames of the bake's own sky are not looked at (they keep today's weights), so a request of
the bake's own sky plans exactly what it planned before.

**Cost.** At most :data:`MAX_EVAL_FRAMES` frames (evenly spaced) take part in the greedy
choice; every frame is checked afterwards (in chunks) and the frames still outside join a
second round.  Targets are sampled once; each candidate is one small SVD.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from povsky.bake.context import direction_table
from povsky.bake.estimate import estimate
from povsky.pov.lights import basis_light, overcast_light
from povsky.sky.anysky import FrameSkies, frame_targets
from povsky.sky.colourfit import basis_functions
from povsky.sky.directions import fibonacci_sphere
from povsky.sky.keysuns import KeySunBasis

__all__ = ["MAX_EVAL_FRAMES", "SKY_FIT_TOLERANCE", "SkyChoice", "choose_sky_images",
           "plan_frame_skies"]

#: The frames' fit tolerance without ``--tolerance`` (relative RMS illuminance).
SKY_FIT_TOLERANCE = 0.02
#: Frames that take part in the greedy choice at once.
MAX_EVAL_FRAMES = 384
#: An addition must remove at least this share of the worst excess to be worth an image.
MIN_GAIN = 1e-3
#: A frame the complete order-N basis cannot bring within tolerance passes within this factor
#: of what that basis reaches (the indicatrix's order is the pilot's choice, --tolerance).
FLOOR_SLACK = 1.05


class _Columns:
    """The basis lights' columns in the metric of :class:`povsky.sky.anysky.SkyMetric`
    (illuminance rows over 400 normals and the pointwise share), each computed once."""

    def __init__(self, ctx) -> None:
        from povsky.sky.anysky import _operators

        self.ctx = ctx
        self.u, _, _, _, (self.rows, self.diag) = _operators()
        self._cache: dict = {}

    def column(self, key) -> tuple[np.ndarray, np.ndarray]:
        """(rows @ b, diag * b) of the overcast image (``key`` None) or a sky direction."""
        k = None if key is None else tuple(float(v) for v in key)
        if k not in self._cache:
            spec = SimpleNamespace(sky=self.ctx.sky, polynomial=self.ctx.polynomial,
                                   directions=np.zeros((0, 3)) if k is None
                                   else np.array([k]), overcast_image=k is None)
            b = basis_functions(spec, self.u)[:, -1]
            self._cache[k] = (self.rows @ b, self.diag * b)
        return self._cache[k]

    def targets(self, t: np.ndarray) -> dict:
        """Targets (Q, F) in the metric: rows @ t, diag * t, and a cache of the columns'
        products with them."""
        return {"rt": self.rows @ t, "dt": self.diag[:, None] * t, "dots": {}}

    def _dot(self, a, b) -> float:
        key = (a, b) if str(a) <= str(b) else (b, a)
        if key not in self._cache:
            ca, cb = self.column(a), self.column(b)
            self._cache[key] = float(ca[0] @ cb[0] + ca[1] @ cb[1])
        return self._cache[key]

    def errors(self, directions: np.ndarray, overcast: bool, target: dict) -> np.ndarray:
        """Relative RMS illuminance error (F,) of the fit of ``target`` (:meth:`targets`) on
        the sky images at ``directions`` and the overcast image: the normal equations of
        :class:`povsky.sky.anysky.SkyMetric`'s least squares with its ridge (1e-4 of the
        largest singular value), from cached column products."""
        rt, dt, dots = target["rt"], target["dt"], target["dots"]
        den = np.linalg.norm(rt, axis=0)
        keys = [tuple(float(v) for v in d) for d in np.asarray(directions).reshape(-1, 3)] + (
            [None] if overcast else [])
        if not keys:
            return np.where(den > 0, 1.0, 0.0)
        for k in keys:
            if k not in dots:
                c = self.column(k)
                dots[k] = c[0] @ rt + c[1] @ dt
        gram = np.array([[self._dot(a, b) for b in keys] for a in keys])
        atb = np.stack([dots[k] for k in keys])  # (J, F)
        top = float(np.linalg.eigvalsh(gram)[-1])
        lam2 = (1e-4) ** 2 * max(top, 0.0)
        w = np.linalg.solve(gram + lam2 * np.eye(len(keys)), atb)
        a_r = np.stack([self.column(k)[0] for k in keys], axis=1)
        num = np.linalg.norm(a_r @ w - rt, axis=0)
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


#: Columns per frame in the plan's fit: the grey sky and the coloured sky's three channels
#: (composites are coloured by default, ``--sky-colour preetham``).
CHANNELS = 4


def _targets(skies: FrameSkies, suns, b, u, turbidity: float) -> np.ndarray:
    """(Q, CHANNELS F): each frame's grey sky and its three colour channels, frame-major."""
    grey, _, _ = frame_targets(skies, suns, b, u, turbidity)
    rgb, _, _ = frame_targets(skies, suns, b, u, turbidity, colour=True)
    t = np.concatenate([grey[:, :, None], rgb], axis=2)  # (F, Q, 4)
    return np.ascontiguousarray(np.transpose(t, (1, 0, 2)).reshape(t.shape[1], -1))


def _per_frame(values: np.ndarray) -> np.ndarray:
    """The worst of each frame's :data:`CHANNELS` columns."""
    return values.reshape(-1, CHANNELS).max(axis=1)


def _candidate_directions(ctx) -> np.ndarray:
    n = int(ctx.options.order)
    table = direction_table(ctx.options.direction_set, n)
    if table is None:
        table = fibonacci_sphere((n + 1) ** 2)
    return np.asarray(table, dtype=float).reshape(-1, 3)


def _frames(request) -> tuple[np.ndarray, FrameSkies] | None:
    skies = getattr(request, "skies", None)
    if skies is None:
        return None
    return np.arange(len(skies)), skies


def plan_frame_skies(plan, request, tolerance: float | None, planned) -> None:
    """Add to ``plan`` (in place) the images its request's per-frame skies need (module
    docstring; ``planned(ctx, light, reason)`` makes a plan's image entry), with reasons,
    notes and ``plan.frame_skies`` (the fit errors before and after, the tolerance, what
    was added).  Nothing happens without per-frame skies, for
    frames of the bake's own sky, or for the complete basis (``--full``)."""
    got = _frames(request)
    if got is None or plan.mode == "full":
        return
    _, skies = got
    ctx = plan.ctx
    tol = float(tolerance) if tolerance is not None else SKY_FIT_TOLERANCE
    dirs = np.array([im.light.direction for im in plan.images if im.kind == "sky"],
                    dtype=float).reshape(-1, 3)
    overcast = any(im.kind == "overcast" for im in plan.images)
    choice = choose_sky_images(ctx, dirs, overcast, request.suns, request.b, skies, tol)
    if choice is None:
        return
    _apply(plan, ctx, choice.added, choice.other, choice.before, choice.after,
           choice.outside, tol, planned)


@dataclass(frozen=True)
class SkyChoice:
    """What :func:`choose_sky_images` adds for the frames of another sky than the bake's:
    ``other`` those frames' indices, ``before``/``after`` their worst fit errors on the given
    images and with the additions, ``outside`` which stay outside their limit, ``added``
    ``(kind, direction or None, worst error after)`` per image added ("overcast" or
    "direction"), cheapest first."""

    other: np.ndarray
    before: np.ndarray
    after: np.ndarray
    outside: np.ndarray
    added: list


def choose_sky_images(ctx, directions, overcast: bool, suns, b, skies: FrameSkies,
                      tolerance: float) -> SkyChoice | None:
    """The images (the overcast one, sky directions of the order's table) the frames
    ``suns``/``b`` of their own ``skies`` need beyond the sky images at ``directions`` and
    the overcast image (``overcast``) to fit within ``tolerance`` (module docstring: the
    greedy choice, the limit ``max(tolerance, 1.05 x complete)``); ``ctx``: the bake's
    sky, polynomial and options.  None when no frame has another sky than the bake's.
    The plan adds them; an empty ``added`` says the images given serve these skies as well
    as this order can."""
    other = np.nonzero(~skies.is_own(ctx.sky))[0]
    if other.size == 0:
        return None
    tol = float(tolerance)
    turb = 2.45
    cols = _Columns(ctx)
    u = cols.u
    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    b = np.broadcast_to(np.asarray(b, dtype=float), suns.shape[:1])
    dirs = np.asarray(directions, dtype=float).reshape(-1, 3)
    start_dirs = dirs.copy()

    pool = _candidate_directions(ctx)
    complete = np.vstack([start_dirs, pool])

    def evaluate(rows: np.ndarray) -> tuple[tuple, np.ndarray]:
        """(targets in the metric, limits (r,)) of frames ``rows``."""
        t = cols.targets(_targets(skies.subset(rows), suns[rows], b[rows], u, turb))
        # what the complete basis of this order (every candidate) reaches: the order's limit
        floor = cols.errors(complete, True, t)
        return t, np.maximum(tol, floor * FLOOR_SLACK)

    def check_all(d: np.ndarray, ov: bool) -> tuple[np.ndarray, np.ndarray]:
        """(each frame's worst error over its channels, whether it is outside its limit)."""
        errs = np.zeros(other.size)
        out = np.zeros(other.size, dtype=bool)
        for i in range(0, other.size, MAX_EVAL_FRAMES):
            rows = other[i:i + MAX_EVAL_FRAMES]
            t, lim = evaluate(rows)
            e = cols.errors(d, ov, t)
            errs[i:i + rows.size] = _per_frame(e)
            out[i:i + rows.size] = _per_frame(e - lim) > 0
        return errs, out

    before, outside_mask = check_all(dirs, overcast)
    after = before
    added: list[tuple[str, np.ndarray | None, float]] = []
    eval_rows = other[np.unique(np.linspace(0, other.size - 1,
                                            min(other.size, MAX_EVAL_FRAMES)).astype(int))]
    for _round in range(2):
        t, lim = evaluate(eval_rows)
        err = cols.errors(dirs, overcast, t)
        while np.any(err > lim):
            excess = float(np.sum(np.maximum(0.0, err - lim)))
            best = None
            cands: list[tuple[str, np.ndarray | None]] = []
            if not overcast:
                cands.append(("overcast", None))
            for d in pool:
                if not len(dirs) or np.max(dirs @ d) < 1.0 - 1e-9:
                    cands.append(("direction", d))
            for what, d in cands:
                nd = dirs if d is None else np.vstack([dirs, d[None, :]])
                e = cols.errors(nd, overcast or what == "overcast", t)
                gain = excess - float(np.sum(np.maximum(0.0, e - lim)))
                # the most excess removed; of equals (all within), the lowest worst error
                score = (round(gain / excess, 9), -float(e.max()))
                if best is None or score > best[0]:
                    best = (score, what, d, e)
            if best is None or best[0][0] <= MIN_GAIN:
                break
            _, what, d, err = best
            if what == "overcast":
                overcast = True
            else:
                dirs = np.vstack([dirs, d[None, :]])
            added.append((what, d, float(err.max())))
        after, outside_mask = check_all(dirs, overcast)
        outside = other[outside_mask]
        if outside.size == 0 or _round == 1:
            break
        eval_rows = np.union1d(eval_rows, outside[:MAX_EVAL_FRAMES])
    return SkyChoice(other, before, after, outside_mask, added)


def _apply(plan, ctx, added, other, before, after, outside, tol, _planned) -> None:
    types = sorted({plan.request.skies.sky(int(i)).name for i in other})
    shown = ", ".join(types[:4]) + (f" and {len(types) - 4} more" if len(types) > 4 else "")
    n_dir = sum(1 for a in added if a[0] == "direction")
    sky_images = [im for im in plan.images if im.kind == "sky"]
    rest = [im for im in plan.images if im.kind != "sky"]
    for what, d, worst in added:
        if what == "overcast":
            why = (f"{other.size} frames have another sky than the bake's ({shown}): their "
                   "gradation needs the overcast sky (1 + 2 u_z)/3 as a second gradation "
                   f"image; with it their worst fit error is {worst:.3g}")
            rest.insert(0, _planned(ctx, overcast_light(), why))
            plan.left_out = [x for x in plan.left_out if x.get("what") != "overcast"]
        else:
            why = (f"a direction of the complete order-{ctx.options.order} basis for the "
                   f"frames of another sky ({shown}): their indicatrix is not the bake's and "
                   f"the key suns do not span it; with it their worst fit error is {worst:.3g}")
            sky_images.append(_planned(ctx, basis_light(ctx.sky, ctx.polynomial, d), why))
    plan.images = sky_images + rest
    if plan.sky is not None and added:
        if any(a[0] == "overcast" for a in added):
            plan.sky["overcast"] = "image"
        if n_dir and plan.key_basis is not None:
            plan.key_basis = KeySunBasis.from_directions(
                ctx.polynomial, [im.light.direction for im in sky_images], sky=ctx.sky,
                tolerance=plan.key_tolerance)
    bad = int(np.count_nonzero(outside))
    plan.frame_skies = {
        "frames": int(other.size), "skies": types[:20], "tolerance": tol,
        "metric": "relative RMS illuminance over 400 normals (povsky.sky.anysky)",
        "error_before": {"max": float(before.max()), "mean": float(before.mean())},
        "error_after": {"max": float(after.max()), "mean": float(after.mean())},
        "added": [{"kind": "overcast" if a[0] == "overcast" else "sky",
                   "direction": None if a[1] is None else [float(v) for v in a[1]],
                   "worst_after": round(a[2], 6)} for a in added],
        "frames_outside": bad}
    what = (f"{len(added)} images added ({', '.join(a[0] for a in added)})" if added
            else "no image added")
    plan.notes.append(
        f"{other.size} frames have another sky than the bake's {ctx.sky.name} ({shown}): their "
        f"fit error on the planned basis is {before.max():.3g} at worst (tolerance "
        f"{tol:g}, or the bake's own sky's error where larger); {what}; now {after.max():.3g}"
        + (f"; {bad} frames stay outside (use --full)" if bad else ""))
    plan.left_out.append({"what": "gradation images", "images": None,
                          "reason": f"the {other.size} frames of another sky fit the bake's "
                                    "gradation and the overcast one"
                                    + (" with the images added" if added else "")
                                    + f" to {after.max():.3g}: images of a third gradation "
                                    "would lower the error less than a sky direction does "
                                    "(docs/anysky.md)"})
    plan.estimate = estimate(ctx, len(plan.to_render), len(plan.images)) | {
        k: v for k, v in plan.estimate.items() if k in ("memory", "sun")}
