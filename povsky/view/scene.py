"""What the page composes, from a bake directory, with the same code as ``povsky still``.

A frame on the page is ``sum_k w_k L_k + C D + E``, then exposure, tone curve and sRGB
(:mod:`povsky.compose.tonemap`), exactly the terms of :func:`povsky.compose.outputs.still`;
with ``sky_colour="preetham"`` (the still's default) every weight and ``C`` are per channel
(:func:`povsky.compose.outputs.frame_weights`, :meth:`~povsky.bake.bakedir.Bake.beam_colours`),
with ``"none"`` one number each (the grey sky):

* ``L_k``, the **layers**: the basis images (:meth:`~povsky.bake.bakedir.Bake.load_basis`),
  the constant layer (weight 1, :func:`povsky.compose.constant.join_constant`) and the sun's
  bounced light at each key, ``T_j - B_j`` (:meth:`~povsky.bake.bakedir.Bake.load_sun_basis`:
  the still weighs ``T_j`` by ``C w_j`` and ``B_j`` by ``-C w_j``; one layer reads half as
  much), in the order the still joins them; ``w`` from
  :meth:`~povsky.bake.bakedir.Bake.weights` (or ``colour_weights``) and
  :meth:`~povsky.bake.bakedir.Bake.sun_weights` (0 with the sun off).
* ``C D``: the frame's own direct-sun image times its beam colour.  A time the bake has no
  direct-sun image for gets the nearest one meanwhile (``direct_exact`` false) until the
  server has rendered it (:mod:`povsky.view.renders`).
* ``E``: the exact seen sky (:mod:`povsky.compose.exactsky`), evaluated per pixel by the page.
  Grey: ``tl2(p) * clear * (L3(d_p . s) - P(d_p . s))``.  In colour
  (:meth:`~povsky.compose.exactsky.ExactSkyLayer._colour_delta`), per channel c::

      tl2_c (clear L3(d.s) g_c(d, s) - sum_j W_cj P(d.s_j)) + t_c ovc(d) (overcast - W_c,ovc)

  with ``g_c`` Preetham's chromaticity as linear sRGB (:func:`povsky.sky.colour.sky_rgb`: the
  Perez coefficients of x and y, this frame's zenith chromaticity over ``F(0, theta_s)``,
  :data:`~povsky.sky.colour.XYZ_TO_RGB`, into the gamut), ``W`` the frame's weights of the sky
  images ``s_j`` and of the overcast image, ``ovc(d) = (1 + 2 d_z) / 3`` and ``t = tl2 / L2``.
  This module hands the page ``d_p`` (the decoded escape direction) and ``tl2 = t(p) L2(d_p)``
  (throughput times gradation, frame-independent), the sky's constants and, per frame, the
  scales and chromaticity factors.
* The automatic exposure (``"auto"``: per frame, as the still; ``"auto-day"``: one for the
  day's table, as the video) from :func:`povsky.compose.compositor.frame_statistic` over the
  same samples as the still (per channel in colour).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from povsky.bake.bakedir import Bake, load_bake
from povsky.compose.compositor import (
    LUMA,
    channel_samples,
    exposure_scales,
    frame_statistic,
    luminance_samples,
    sample_pixels,
)
from povsky.compose.exactsky import ExactSkyLayer, decode_escape
from povsky.compose.frame import frame_beam, frame_source, layer_roles, layer_weights
from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_normal_illuminance
from povsky.daylight.sunpath import find_directions
from povsky.errors import ParameterError, PovskyError
from povsky.sky.colour import (
    XYZ_TO_RGB,
    check_sky_colour,
    perez,
    perez_coefficients,
    zenith_chromaticity,
)
from povsky.sky.illuminance import horizontal_illuminance
from povsky.sky.models import gradation
from povsky.sky.scales import sky_scales

__all__ = ["DirectImage", "ViewScene", "sampled_escape"]

#: Minutes between the rows of the day's table the page interpolates while the slider moves.
TABLE_STEP = 5.0
#: Minutes between the frames a day is served by (:func:`serve_timeline`): the bake serves
#: the day when its basis composes these within the plan's tolerance (the table's rows
#: between them, a sunrise's or sunset's five minutes, may lie a little outside).
SERVE_STEP = 60.0
#: The exposure statistic (the still's default) and its target.
STAT = "logavg"


@dataclass(frozen=True)
class DirectImage:
    """A direct-sun image of the bake: its id (the manifest key), direction and file."""

    id: str
    direction: tuple[float, float, float]
    path: Path


def sampled_escape(direction: np.ndarray, throughput: np.ndarray,
                   n_samples: int = 16384) -> tuple[np.ndarray, np.ndarray]:
    """The escape pass (P, 3) images with every pixel but :func:`sample_pixels`' masked out
    (throughput 0: :func:`~povsky.compose.exactsky.decode_escape` drops it), so that an
    :class:`~povsky.compose.exactsky.ExactSkyLayer` on them holds the sampled sky pixels
    only, with the same directions and throughputs as on the whole pass."""
    direction = np.asarray(direction).reshape(-1, 3)
    throughput = np.asarray(throughput).reshape(-1, 3)
    pix = sample_pixels(direction.shape[0], n_samples)
    masked = np.zeros_like(throughput)
    masked[pix] = throughput[pix]
    return direction, masked


def _file_stamp(path: Path) -> tuple[int, int]:
    """A file's modification time (ns) and size, (0, 0) if it cannot be read (its loading
    then says what is wrong)."""
    try:
        st = path.stat()
    except OSError:
        return 0, 0
    return st.st_mtime_ns, st.st_size


def _served(coverage: dict | None) -> dict:
    """Whether the bake's sky basis serves every frame (``served``) and, when not, the
    estimated error of the composite: the largest coverage residual of a frame outside it
    (:meth:`~povsky.bake.bakedir.Bake.coverage`, the relative error of its sky in the
    bake's key-sun basis; ``error_estimate``, None when served)."""
    if coverage is None or bool(np.all(coverage["ok"])):
        return {"served": True, "error_estimate": None}
    bad = ~np.asarray(coverage["ok"], bool)
    err = np.maximum(coverage["residual"], coverage["overcast_residual"])[bad]
    return {"served": False, "error_estimate": round(float(err.max()), 4)}


def serve_timeline(timeline: Callable[..., object], date: str | None, cloudiness: float):
    """The frames a day is served by: every :data:`SERVE_STEP` minutes, sunrise to sunset
    (a day's video of the bake); what :func:`povsky.api.viewdays.serve_day` renders for."""
    from povsky import progress

    with progress.reporting(lambda event: None):  # its notes (the hour grid) are not the view's
        return timeline(date=date, cloudiness=cloudiness, step=SERVE_STEP)


class ViewScene:
    """A bake directory as the page sees it; :meth:`reload` after the bake changed.

    ``timeline(**day)`` builds a :class:`~povsky.daylight.timeline.Timeline` from the
    request's day settings (the job passes :func:`povsky.api.settings.day_timeline` with the
    view's place), so a time on the page is the same frame as ``povsky still --time``.
    """

    def __init__(self, bake_dir: str | Path, timeline: Callable[..., object], *,
                 sky_served: Callable[..., dict] | None = None) -> None:
        """``sky_served(path, frames, sky_model) -> {"served", "error_estimate", "missing"}``:
        whether the stored images fit a day's frames in their own sky (the job passes
        :func:`povsky.api.viewdays.sky_served`; None: a frame's own sky is taken as served)."""
        self.path = Path(bake_dir).absolute()
        self.timeline = timeline
        self.sky_served = sky_served
        self.lock = threading.RLock()
        self.version = 0
        self.generation = 0  # reloads (the day tables' cache key, :mod:`povsky.view.daytables`)
        self.bake: Bake
        self.reload()

    # -- loading ---------------------------------------------------------------------------
    def reload(self) -> None:
        """(Re-)read the bake: every image checked as ``povsky still`` checks it."""
        bake = load_bake(self.path)
        roles = layer_roles(bake)  # the still's order: KIND:KEY..., constant, sun-total/bare
        basis = bake.load_basis()
        rows = [basis]
        constant = bake.load_constant()
        if constant is not None:
            rows.append(constant[None, :])
        n_keys = sum(r.startswith("sun-total:") for r in roles)
        names = [r for r in roles if not r.startswith("sun-")]
        if n_keys:
            sun_basis = bake.load_sun_basis()
            # the still weighs key j's total by C w_j and its bare render by -C w_j: one
            # layer T_j - B_j (the bounced light) does the same with half the texture reads
            rows.append(sun_basis[:n_keys] - sun_basis[n_keys:])
            names += [f"sun-bounced:{r.split(':', 1)[1]}" for r in roles
                      if r.startswith("sun-total:")]
        layers = np.ascontiguousarray(np.vstack(rows), dtype=np.float32)
        direction = tl2 = sample_escape = None
        escape = bake.load_escape()
        if escape is not None:
            index, d, t = decode_escape(*escape)
            if index.size:
                sample_escape = sampled_escape(*escape)
                n_pix = bake.width * bake.height
                direction = np.zeros((n_pix, 3), np.float32)
                tl2 = np.zeros((n_pix, 3), np.float32)
                direction[index] = d
                tl2[index] = t * gradation(bake.spec.sky, d[:, 2])[:, None]
        section = bake.sun or {}
        direct = []
        for e in section.get("direct", []):
            direct.append(DirectImage(str(e["key"]), tuple(float(v) for v in e["direction"]),
                                      bake._sun_path(e)))
        with self.lock:
            old = getattr(self, "layer_names", None)
            self.bake = bake
            self.layers = layers
            self.layer_names = names
            self.n_basis = basis.shape[0] + (constant is not None)
            self.has_constant = constant is not None
            self.n_sun_keys = n_keys
            self.escape_direction = direction
            self.escape_tl2 = tl2
            self.sample_escape = sample_escape  # the escape pass at the exposure's samples
            self.direct = direct
            self.direct_by_id = {im.id: im for im in direct}
            self.dark = np.asarray(section.get("dark", []), dtype=float).reshape(-1, 3)
            self._samples: dict[bool, np.ndarray] = {}  # per channel or not
            # a direct-sun image's samples outlive a reload (a render's) while its file stands
            self._direct_samples = {key: v for key, v in getattr(self, "_direct_samples",
                                                                   {}).items()
                                    if key[0] in {im.path for im in direct}}
            self.generation += 1  # the server's cached day tables are of the old bake
            self.version += old is not None and old != names  # the page reloads its layers

    # -- what the page uploads once ----------------------------------------------------------
    def info(self) -> dict:
        """The page's description of the bake (sizes, layers, sky constants, direct images)."""
        with self.lock:
            bake = self.bake
            return {
                "bake": self.path.name, "width": bake.width, "height": bake.height,
                "version": self.version,
                "layers": [{"index": i, "name": n} for i, n in enumerate(self.layer_names)],
                "n_basis": self.n_basis, "n_sun_keys": self.n_sun_keys,
                "has_sun": bake.sun is not None,
                "exact_sky": self.escape_tl2 is not None,
                "sky": self._sky_constants(),
                "direct": [{"id": im.id, "direction": list(im.direction)} for im in self.direct],
                "planned": bool(bake.planned),
            }

    def _sky_constants(self) -> dict:
        """The exact sky's frame-independent constants (see the module docstring)."""
        spec = self.bake.spec
        sky = spec.sky
        out = {"a": float(sky.a), "b": float(sky.b), "c": float(sky.c), "d": float(sky.d),
               "e": float(sky.e),
               "monomial": [float(v) for v in np.asarray(spec.polynomial.monomial)],
               "directions": np.asarray(spec.directions, float).reshape(-1, 3).tolist(),
               "overcast_image": bool(spec.overcast_image),
               "xyz_to_rgb": XYZ_TO_RGB.tolist()}  # rows: R, G, B
        try:
            cx, cy = perez_coefficients(spec.turbidity)
        except PovskyError:  # a turbidity Preetham's fit does not cover: grey only
            return out
        out["perez_x"] = [float(v) for v in cx]
        out["perez_y"] = [float(v) for v in cy]
        return out

    def direct_image(self, image_id: str) -> np.ndarray:
        """A direct-sun image (H, W, 3) float32 by id (KeyError for an unknown id)."""
        with self.lock:
            im = self.direct_by_id[image_id]
            bake = self.bake
        return bake.load_direct_sun(im.path).reshape(bake.height, bake.width, 3)

    def _direct_rgb(self, image_id: str) -> np.ndarray:
        """A direct-sun image at the exposure's sample pixels, (S, 3) float32, read once
        (kept across reloads while its file is unchanged: a render adds images, and the next
        table reads only the new ones)."""
        path = self.direct_by_id[image_id].path
        n_pix = self.bake.width * self.bake.height
        key = (path, *_file_stamp(path), n_pix)
        got = self._direct_samples.get(key)
        if got is None:
            img = self.direct_image(image_id).reshape(-1)
            got = img.reshape(n_pix, 3)[sample_pixels(n_pix)]
            self._direct_samples[key] = got
        return got

    def _sky_samples(self, suns: np.ndarray, b: np.ndarray, exact_sky: bool,
                     colour_weights: np.ndarray | None, skies=None,
                     weights: np.ndarray | None = None) -> np.ndarray | None:
        """The exact seen sky's correction at the exposure's sample pixels, (F, S), as
        :meth:`~povsky.compose.exactsky.ExactSkyLayer.samples` (what ``povsky still``'s
        exposure adds), or None without it (off, no escape pass, no pixel seeing sky).

        The same layer, built on the escape pass with every pixel but the samples masked
        out (:func:`sampled_escape`): each frame's correction is evaluated at the sampled
        sky pixels only (at 640x480 about 1 in 19 of them), to the same values."""
        if not exact_sky or self.sample_escape is None:
            return None
        layer = ExactSkyLayer(self.bake, suns, b, self.sample_escape, colour_weights, skies,
                              weights)
        if not layer.index.size:  # sky seen, but at none of the samples
            return np.zeros((suns.shape[0], sample_pixels(layer.n_pixels).size), np.float32)
        return layer.samples()

    def _layer_samples(self, rgb: bool) -> np.ndarray:
        """The layers at the sample pixels: luminance (K, S) or per channel (3, K, S)."""
        got = self._samples.get(rgb)
        if got is None:
            got = channel_samples(self.layers) if rgb else luminance_samples(self.layers)
            self._samples[rgb] = got
        return got

    # -- frames ----------------------------------------------------------------------------
    def direct_for(self, suns: np.ndarray) -> list[tuple[str | None, bool]]:
        """Per sun: (the id of its direct-sun image, or of the nearest one; exact or not);
        (None, True) for a sun the bake knows lights nothing the camera sees."""
        with self.lock:
            known = np.asarray([im.direction for im in self.direct], float).reshape(-1, 3)
            ids = [im.id for im in self.direct]
            dark = self.dark
        found = find_directions(known, suns)
        in_dark = find_directions(dark, suns) >= 0
        out: list[tuple[str | None, bool]] = []
        for i, j in enumerate(found):
            if j >= 0:
                out.append((ids[j], True))
            elif in_dark[i]:
                out.append((None, True))
            elif known.shape[0]:
                out.append((ids[int(np.argmax(known @ suns[i]))], False))
            else:
                out.append((None, False))
        return out

    def frames(self, timeline, *, lamps_gain: float = 1.0, with_sun: bool = True,
               exact_sky: bool = True, illuminance: bool = True,
               sky_colour: str = "preetham", sky_model: str | None = None) -> dict:
        """Every frame of ``timeline`` as the page composes it (see the module docstring),
        and the day's automatic exposure (``"day_exposure"``).  ``sky_colour``: ``"preetham"``
        (weights and beam colour per channel, as ``povsky still``'s default) or ``"none"``.
        ``sky_model`` ``"cie:N"``: each frame's sky is that CIE general sky, as ``povsky still
        --sky-model`` composes it (its weights fitted to the bake's images; its exact seen sky
        is not the shader's, ``own_sky`` false: :meth:`sky_image` gives it)."""
        rgb = check_sky_colour(sky_colour) != "none"
        with self.lock:
            bake = self.bake
            suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
            b = np.asarray(timeline.b, dtype=float)
            n = suns.shape[0]
            skies = frame_skies(bake, sky_model, n)
            sun_on = with_sun and bake.sun is not None
            w, image_w = layer_weights(bake, suns, b, lamps_gain=lamps_gain,
                                       sky_colour=sky_colour, with_sun=sun_on, check=False,
                                       skies=skies)
            # the total's weight is the folded layer's (T_j - B_j); the bare ones' dropped
            w = w[..., :self.n_basis + self.n_sun_keys]
            coverage = bake.coverage(suns, b) if bake.planned else None
            lead = w.shape[:-1]  # (F,) or (F, 3)
            colours = (frame_source(bake).beam_colours(suns, b, sky_colour,
                                                       frame_beam(suns, b, skies, None))
                       if sun_on else np.zeros(lead))
            lit = colours.max(axis=-1) > 0 if rgb else colours > 0
            direct = self.direct_for(suns) if sun_on else [(None, True)] * n
            samples = self._layer_samples(rgb)
            extra = np.zeros((n, samples.shape[-1]), np.float32)
            for i, (image_id, _) in enumerate(direct):
                if image_id is not None and lit[i]:
                    extra[i] = self._direct_rgb(image_id) @ (
                        np.asarray(colours[i], np.float32) * LUMA).astype(np.float32)
            sky = self._sky_samples(suns, b, exact_sky, image_w if rgb else None, skies,
                                    image_w)
            clear, overcast = sky_scales(bake.spec, suns, b)
            if sky is None or skies is not None:  # a frame's own sky: not the shader's
                fix = np.zeros(n, bool)
            elif rgb:
                fix = (clear != 0) | ((not bake.spec.overcast_image) & (overcast != 0))
            else:
                fix = clear != 0
            if sky is not None:
                extra = extra + sky
            chroma = self._chroma(suns) if rgb and fix.any() else np.zeros((n, 2))
            stat = frame_statistic(w, samples, STAT, extra)
            auto = np.where((stat > 0) & np.isfinite(stat), 0.18 / np.where(stat > 0, stat, 1),
                            1.0)
            day = float(exposure_scales(w, samples, "day", "aces", 0.0, STAT, extra)[0])
            version = self.version
        az, el = math_to_compass(suns)
        az, el = np.atleast_1d(az), np.atleast_1d(el)
        seen = bake.spec.sky if skies is None else skies.sky(0)  # the frames' sky
        e_n = beam_normal_illuminance(el, b, seen)
        e_sky = (horizontal_illuminance(seen, suns, b, bake.spec.turbidity, rtol=1e-3)
                 if illuminance else np.full(n, np.nan))
        frames = []
        for i, t in enumerate(timeline.times):
            image_id, exact = direct[i]
            on = bool(lit[i])
            frames.append({
                "time": t.isoformat(timespec="seconds"), "clock": t.strftime("%H:%M"),
                "minute": t.hour * 60 + t.minute + t.second / 60.0,
                "azimuth": round(float(az[i]), 4), "elevation": round(float(el[i]), 4),
                "sun": [float(v) for v in suns[i]], "b": float(b[i]),
                "weights": np.asarray(w[i], float).tolist(),
                "colour": np.asarray(colours[i], float).tolist(),
                "clear": float(clear[i]) if fix[i] else 0.0,
                "overcast": float(overcast[i]) if fix[i] else 0.0,
                "sky_fix": bool(fix[i]), "chroma": [float(v) for v in chroma[i]],
                "direct": image_id if on else None, "direct_exact": bool(exact or not on),
                "exposure": float(auto[i]),
                "covered": True if coverage is None else bool(coverage["ok"][i]),
                "sun_normal_klux": round(float(e_n[i]), 3),
                "sun_horizontal_klux": round(float(e_n[i] * max(np.sin(np.radians(el[i])), 0)),
                                             3),
                "sky_horizontal_klux": (None if not np.isfinite(e_sky[i])
                                        else round(float(e_sky[i]), 3)),
            })
        return {"frames": frames, "day_exposure": day, "version": version,
                "sky_colour": "preetham" if rgb else "none",
                "sky_model": None if skies is None else seen.name,
                "own_sky": skies is None}

    def _chroma(self, suns: np.ndarray) -> np.ndarray:
        """Per sun (F, 2): Preetham's zenith chromaticity over ``F(0, theta_s)``, of x and of
        y (:func:`povsky.sky.colour.sky_chromaticity`'s frame-dependent factors)."""
        turbidity = self.bake.spec.turbidity
        cx, cy = perez_coefficients(turbidity)
        zenith = np.arccos(np.clip(suns[:, 2], -1.0, 1.0))
        xz, yz = zenith_chromaticity(turbidity, zenith)
        return np.stack([xz / perez(1.0, zenith, cx), yz / perez(1.0, zenith, cy)], axis=-1)

    def day(self, *, date: str | None, cloudiness: float, lamps_gain: float = 1.0,
            with_sun: bool = True, exact_sky: bool = True, step: float = TABLE_STEP,
            sky_colour: str = "preetham", sky_model: str | None = None) -> dict:
        """The day's table: a frame every ``step`` minutes from sunrise to sunset (computed
        each call; the server caches them, :mod:`povsky.view.daytables`)."""
        sky_colour = check_sky_colour(sky_colour)
        timeline = self.timeline(date=date, cloudiness=cloudiness, step=step)
        st = timeline.sun_times
        out = self.frames(timeline, lamps_gain=lamps_gain, with_sun=with_sun,
                          exact_sky=exact_sky, illuminance=True, sky_colour=sky_colour,
                          sky_model=sky_model)
        with self.lock:
            bake = self.bake
        served = serve_timeline(self.timeline, date, cloudiness)
        out |= _served(bake.coverage(served.suns, served.b) if bake.planned else None)
        if out["served"] and not out["own_sky"] and self.sky_served is not None:
            out |= self.sky_served(self.path, served, sky_model)  # a frame's own sky: fits?
        rise = st.sunrise or timeline.times[0]
        sset = st.sunset or timeline.times[-1]
        table = out | {"date": timeline.date.isoformat(), "place": timeline.place,
                       "latitude": timeline.latitude, "longitude": timeline.longitude,
                       "tz": timeline.tz_name, "step": step,
                       "sunrise": rise.isoformat(timespec="minutes"),
                       "sunset": sset.isoformat(timespec="minutes"),
                       "sunrise_minute": rise.hour * 60 + rise.minute,
                       "sunset_minute": sset.hour * 60 + sset.minute}
        return table

    def sun_at(self, *, date: str | None, time: str) -> tuple[list[float], bool]:
        """The sun (math frame) at local time ``HH:MM`` and whether the bake has its direct
        image (or knows it is dark, or the sun is down): nothing to render."""
        timeline = self.timeline(date=date, start=time, end=time, keep_night=True,
                                 start_option="--time", end_option="--time")
        sun = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
        if sun[0, 2] <= 0:
            return [float(v) for v in sun[0]], True
        (_, exact), = self.direct_for(sun)
        return [float(v) for v in sun[0]], exact

    def frame(self, *, date: str | None, time: str, cloudiness: float, lamps_gain: float = 1.0,
              with_sun: bool = True, exact_sky: bool = True, illuminance: bool = True,
              sky_colour: str = "preetham", sky_model: str | None = None) -> dict:
        """One frame at local time ``HH:MM``: the one ``povsky still --time`` composes
        (``--sky-model`` ``sky_model``)."""
        timeline = self._one(date, time, cloudiness)
        out = self.frames(timeline, lamps_gain=lamps_gain, with_sun=with_sun,
                          exact_sky=exact_sky, illuminance=illuminance, sky_colour=sky_colour,
                          sky_model=sky_model)
        return out["frames"][0] | {k: out[k] for k in ("version", "sky_colour", "sky_model",
                                                       "own_sky")}

    def _one(self, date: str | None, time: str, cloudiness: float):
        """The timeline of the one frame at local time ``HH:MM``."""
        timeline = self.timeline(date=date, cloudiness=cloudiness, start=time, end=time,
                                 keep_night=True, start_option="--time", end_option="--time")
        if len(timeline) != 1:
            raise PovskyError(f"time {time!r}: expected one frame")
        return timeline

    def sky_image(self, *, date: str | None, time: str, cloudiness: float,
                  lamps_gain: float = 1.0, exact_sky: bool = True,
                  sky_colour: str = "preetham", sky_model: str | None = None
                  ) -> np.ndarray | None:
        """The exact seen sky's correction of one frame whose sky is ``sky_model``, not the
        bake's (H, W, 3) float32, as ``povsky still --sky-model`` adds it
        (:class:`~povsky.compose.exactsky.ExactSkyLayer` with the frame's own sky; the
        page's shader computes the bake's own sky only); None when there is none."""
        timeline = self._one(date, time, cloudiness)
        with self.lock:
            bake = self.bake
            suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
            b = np.asarray(timeline.b, dtype=float)
            skies = frame_skies(bake, sky_model, 1)
            if skies is None or not exact_sky:
                return None
            _, image_w = layer_weights(bake, suns, b, lamps_gain=lamps_gain,
                                       sky_colour=sky_colour, with_sun=False, check=False,
                                       skies=skies)
            rgb = check_sky_colour(sky_colour) != "none"
            layer = ExactSkyLayer.make(bake, suns, b, True, image_w if rgb else None, skies,
                                       image_w)
            img = None if layer is None else layer.image(0)
        return None if img is None else img.reshape(bake.height, bake.width, 3)


def frame_skies(bake: Bake, sky_model: str | None, n: int):
    """Each of ``n`` frames' own sky ``sky_model`` (``"cie:N"``,
    :func:`povsky.sky.anysky.parse_frame_skies`), or None for the bake's own sky (None, or
    the model the bake was rendered in: the same composite).  A bad model is a
    :class:`~povsky.errors.ParameterError` of ``sky_model``."""
    if sky_model is None:
        return None
    from povsky.sky.anysky import parse_frame_skies

    try:
        skies = parse_frame_skies(sky_model, n)
    except PovskyError as exc:
        raise ParameterError("sky_model", str(exc)) from None
    return None if bool(np.all(skies.is_own(bake.spec.sky))) else skies
