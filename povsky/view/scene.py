"""What the page composes, from a bake directory, with the same code as ``povsky still``.

A frame on the page is ``sum_k w_k L_k + C D + E``, then exposure, tone curve and sRGB
(:mod:`povsky.compose.tonemap`), exactly the terms of :func:`povsky.compose.outputs.still`:

* ``L_k``, the **layers**: the basis images (:meth:`~povsky.bake.bakedir.Bake.load_basis`),
  the constant layer (weight 1, :func:`povsky.compose.constant.join_constant`) and the sun's
  bounced light at each key, ``T_j - B_j`` (:meth:`~povsky.bake.bakedir.Bake.load_sun_basis`:
  the still weighs ``T_j`` by ``C w_j`` and ``B_j`` by ``-C w_j``; one layer reads half as
  much), in the order the still joins them; ``w`` from
  :meth:`~povsky.bake.bakedir.Bake.weights` and :meth:`~povsky.bake.bakedir.Bake.sun_weights`
  (0 with the sun off).
* ``C D``: the frame's own direct-sun image times its beam colour.  A time the bake has no
  direct-sun image for gets the nearest one meanwhile (``direct_exact`` false) until the
  server has rendered it (:mod:`povsky.view.renders`).
* ``E``: the exact seen sky (:mod:`povsky.compose.exactsky`), evaluated per pixel by the page:
  ``tl2(p) * clear * (L3(d_p . s) - P(d_p . s))``; this module hands it ``d_p`` (the decoded
  escape direction) and ``tl2 = t(p) L2(d_p)`` (throughput times gradation, frame-independent),
  the indicatrix's ``c, d, e`` and the polynomial's monomial coefficients.
* The automatic exposure (``"auto"``: per frame, as the still; ``"auto-day"``: one for the
  day's table, as the video) from :func:`povsky.compose.compositor.frame_statistic` over the
  same luminance samples as the still.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from povsky.bake.bakedir import Bake, load_bake
from povsky.compose.compositor import LUMA, exposure_scales, frame_statistic, luminance_samples
from povsky.compose.exactsky import ExactSkyLayer, decode_escape
from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_normal_illuminance
from povsky.daylight.sunpath import find_directions
from povsky.errors import PovskyError
from povsky.sky.illuminance import horizontal_illuminance
from povsky.sky.models import gradation

__all__ = ["DirectImage", "ViewScene"]

#: Minutes between the rows of the day's table the page interpolates while the slider moves.
TABLE_STEP = 5.0
#: The exposure statistic (the still's default) and its target.
STAT = "logavg"


@dataclass(frozen=True)
class DirectImage:
    """A direct-sun image of the bake: its id (the manifest key), direction and file."""

    id: str
    direction: tuple[float, float, float]
    path: Path


class ViewScene:
    """A bake directory as the page sees it; :meth:`reload` after the bake changed.

    ``timeline(**day)`` builds a :class:`~povsky.daylight.timeline.Timeline` from the
    request's day settings (the job passes :func:`povsky.api.settings.day_timeline` with the
    view's place), so a time on the page is the same frame as ``povsky still --time``.
    """

    def __init__(self, bake_dir: str | Path, timeline: Callable[..., object]) -> None:
        self.path = Path(bake_dir).absolute()
        self.timeline = timeline
        self.lock = threading.RLock()
        self.version = 0
        self.bake: Bake
        self.reload()

    # -- loading ---------------------------------------------------------------------------
    def reload(self) -> None:
        """(Re-)read the bake: every image checked as ``povsky still`` checks it."""
        bake = load_bake(self.path)
        basis = bake.load_basis()
        rows = [basis]
        names = [f"{im['kind']}:{im.get('key', k)}" for k, im in enumerate(bake.images)]
        constant = bake.load_constant()
        if constant is not None:
            rows.append(constant[None, :])
            names.append("constant")
        sun_basis = bake.load_sun_basis() if bake.sun is not None else np.zeros((0, basis.shape[1]),
                                                                               np.float32)
        n_keys = sun_basis.shape[0] // 2
        # the still weighs key j's total by C w_j and its bare render by -C w_j: one layer
        # T_j - B_j (the bounced light) does the same with half the texture reads
        rows.append(sun_basis[:n_keys] - sun_basis[n_keys:])
        names += [f"sun-bounced:{j}" for j in range(n_keys)]
        layers = np.ascontiguousarray(np.vstack(rows), dtype=np.float32)
        direction = tl2 = None
        escape = bake.load_escape()
        if escape is not None:
            index, d, t = decode_escape(*escape)
            if index.size:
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
            self.direct = direct
            self.direct_by_id = {im.id: im for im in direct}
            self.dark = np.asarray(section.get("dark", []), dtype=float).reshape(-1, 3)
            self.samples = luminance_samples(layers)
            self._direct_samples: dict[str, np.ndarray] = {}
            self._days: dict[tuple, dict] = {}  # the day tables asked for, newest last
            self.version += old is not None and old != names  # the page reloads its layers

    # -- what the page uploads once ----------------------------------------------------------
    def info(self) -> dict:
        """The page's description of the bake (sizes, layers, sky constants, direct images)."""
        with self.lock:
            bake = self.bake
            spec = bake.spec
            sky = spec.sky
            return {
                "bake": self.path.name, "width": bake.width, "height": bake.height,
                "version": self.version,
                "layers": [{"index": i, "name": n} for i, n in enumerate(self.layer_names)],
                "n_basis": self.n_basis, "n_sun_keys": self.n_sun_keys,
                "has_sun": bake.sun is not None,
                "exact_sky": self.escape_tl2 is not None,
                "sky": {"c": float(sky.c), "d": float(sky.d), "e": float(sky.e),
                        "monomial": [float(v) for v in np.asarray(spec.polynomial.monomial)]},
                "direct": [{"id": im.id, "direction": list(im.direction)} for im in self.direct],
                "planned": bool(bake.planned),
            }

    def direct_image(self, image_id: str) -> np.ndarray:
        """A direct-sun image (H, W, 3) float32 by id (KeyError for an unknown id)."""
        with self.lock:
            im = self.direct_by_id[image_id]
            bake = self.bake
        return bake.load_direct_sun(im.path).reshape(bake.height, bake.width, 3)

    def _direct_luminance(self, image_id: str) -> np.ndarray:
        got = self._direct_samples.get(image_id)
        if got is None:
            img = self.direct_image(image_id).reshape(-1)
            n_pix = self.bake.width * self.bake.height
            from povsky.compose.compositor import sample_pixels

            pix = sample_pixels(n_pix)
            got = img.reshape(n_pix, 3)[pix] @ LUMA
            self._direct_samples[image_id] = got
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
               exact_sky: bool = True, illuminance: bool = True) -> dict:
        """Every frame of ``timeline`` as the page composes it (see the module docstring),
        and the day's automatic exposure (``"day_exposure"``)."""
        with self.lock:
            bake = self.bake
            suns = np.asarray(timeline.suns, dtype=float).reshape(-1, 3)
            b = np.asarray(timeline.b, dtype=float)
            n = suns.shape[0]
            w = bake.weights(suns, b, lamps_gain=lamps_gain, check=False)
            coverage = bake.coverage(suns, b) if bake.planned else None
            if self.has_constant:
                w = np.hstack([w, np.ones((n, 1))])
            sun_on = with_sun and bake.sun is not None
            colours = bake.beam_colours(suns, b) if sun_on else np.zeros(n)
            if self.n_sun_keys:
                sw = bake.sun_weights(suns, b) if sun_on else np.zeros((n, 2 * self.n_sun_keys))
                w = np.hstack([w, sw[:, :self.n_sun_keys]])  # C w_j on T_j - B_j
            direct = self.direct_for(suns) if sun_on else [(None, True)] * n
            extra = np.zeros((n, self.samples.shape[1]), np.float32)
            for i, (image_id, _) in enumerate(direct):
                if image_id is not None and colours[i] > 0:
                    extra[i] = self._direct_luminance(image_id) * np.float32(colours[i])
            sky_layer = ExactSkyLayer.make(bake, suns, b, exact_sky)
            clear = np.zeros(n) if sky_layer is None else np.asarray(sky_layer.clear, float)
            if sky_layer is not None:
                extra = extra + sky_layer.samples()
            stat = frame_statistic(w, self.samples, STAT, extra)
            auto = np.where((stat > 0) & np.isfinite(stat), 0.18 / np.where(stat > 0, stat, 1),
                            1.0)
            day = float(exposure_scales(w, self.samples, "day", "aces", 0.0, STAT, extra)[0])
            version = self.version
        az, el = math_to_compass(suns)
        az, el = np.atleast_1d(az), np.atleast_1d(el)
        e_n = beam_normal_illuminance(el, b)
        e_sky = (horizontal_illuminance(bake.spec.sky, suns, b, bake.spec.turbidity, rtol=1e-3)
                 if illuminance else np.full(n, np.nan))
        frames = []
        for i, t in enumerate(timeline.times):
            image_id, exact = direct[i]
            lit = bool(colours[i] > 0)
            frames.append({
                "time": t.isoformat(timespec="seconds"), "clock": t.strftime("%H:%M"),
                "minute": t.hour * 60 + t.minute + t.second / 60.0,
                "azimuth": round(float(az[i]), 4), "elevation": round(float(el[i]), 4),
                "sun": [float(v) for v in suns[i]], "b": float(b[i]),
                "weights": [float(v) for v in w[i]],
                "colour": float(colours[i]), "clear": float(clear[i]),
                "direct": image_id if lit else None, "direct_exact": bool(exact or not lit),
                "exposure": float(auto[i]),
                "covered": True if coverage is None else bool(coverage["ok"][i]),
                "sun_normal_klux": round(float(e_n[i]), 3),
                "sun_horizontal_klux": round(float(e_n[i] * max(np.sin(np.radians(el[i])), 0)),
                                             3),
                "sky_horizontal_klux": (None if not np.isfinite(e_sky[i])
                                        else round(float(e_sky[i]), 3)),
            })
        return {"frames": frames, "day_exposure": day, "version": version}

    def day(self, *, date: str | None, cloudiness: float, lamps_gain: float = 1.0,
            with_sun: bool = True, exact_sky: bool = True, step: float = TABLE_STEP) -> dict:
        """The day's table: a frame every ``step`` minutes from sunrise to sunset."""
        key = (date, float(cloudiness), float(lamps_gain), bool(with_sun), bool(exact_sky),
               float(step))
        with self.lock:
            cached = self._days.get(key)
        if cached is not None:  # a second browser, or the page reloaded
            return cached
        timeline = self.timeline(date=date, cloudiness=cloudiness, step=step)
        st = timeline.sun_times
        out = self.frames(timeline, lamps_gain=lamps_gain, with_sun=with_sun,
                          exact_sky=exact_sky, illuminance=True)
        rise = st.sunrise or timeline.times[0]
        sset = st.sunset or timeline.times[-1]
        table = out | {"date": timeline.date.isoformat(), "place": timeline.place,
                       "latitude": timeline.latitude, "longitude": timeline.longitude,
                       "tz": timeline.tz_name, "step": step,
                       "sunrise": rise.isoformat(timespec="minutes"),
                       "sunset": sset.isoformat(timespec="minutes"),
                       "sunrise_minute": rise.hour * 60 + rise.minute,
                       "sunset_minute": sset.hour * 60 + sset.minute}
        with self.lock:
            self._days[key] = table
            while len(self._days) > 8:
                self._days.pop(next(iter(self._days)))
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
              with_sun: bool = True, exact_sky: bool = True, illuminance: bool = True) -> dict:
        """One frame at local time ``HH:MM``: the one ``povsky still --time`` composes."""
        timeline = self.timeline(date=date, cloudiness=cloudiness, start=time, end=time,
                                 keep_night=True, start_option="--time", end_option="--time")
        if len(timeline) != 1:
            raise PovskyError(f"time {time!r}: expected one frame")
        out = self.frames(timeline, lamps_gain=lamps_gain, with_sun=with_sun,
                          exact_sky=exact_sky, illuminance=illuminance)
        return out["frames"][0] | {"version": out["version"]}
