"""Load a bake directory (``docs/design.md``: ``manifest.json`` + ``images/*.exr``) for the
compositor.

:func:`load_bake` checks the manifest and every image it lists (exists, readable, complete, all
the same size) and reads the basis images **once** into one contiguous float32 array
``(K, H*W*3)`` whose rows are in the order of :func:`povsky.sky.weights.image_weights`' columns:
the ``sky`` images in manifest order, then ``overcast``, then ``lamps``.  The compositor then
needs only ``weights @ basis`` (eq. 4 / eq. 12).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.bake import manifest as _manifest
from povsky.bake.keyrecord import KEYTIMES_FILE
from povsky.errors import PovskyError
from povsky.images import read_exr, read_exr_header

#: The escape pass's direction encoding, ``t (mid + half d)`` per channel (the read side's copy
#: of povsky.pov.lights.ESCAPE_MID / ESCAPE_HALF: compose never imports POV-Ray's side).
_ESCAPE_MID = 0.5
_ESCAPE_HALF = 0.45

__all__ = ["Bake", "load_bake", "KIND_ORDER", "holds", "read_checked_image"]

#: Basis image kinds, in the order of the weight columns.
KIND_ORDER = ("sky", "overcast", "lamps")
#: The manifest's ``basis`` of a directory holding key times (:mod:`povsky.bake.keyplan`);
#: what a directory stores is :func:`holds`'s (it may hold both kinds).
KEYTIMES_BASIS = _manifest.KEYTIMES_BASIS
#: What the bake directory stores (:func:`povsky.bake.manifest.holds`; no pixels read).
holds = _manifest.holds
_RERUN = _manifest.RERUN


@dataclass
class Bake:
    """A validated bake directory.

    ``images`` are the manifest's image entries in basis order (sky..., overcast, lamps);
    ``files`` the matching paths.  ``spec`` is the :class:`povsky.sky.weights.BasisSpec` built
    from the manifest's ``sky`` section (built on first use): a planned bake (``"directions":
    "key-suns"``, ``"steering": "least-squares"``) gets least-squares weights at its
    ``tolerance``, and :meth:`weights` refuses frames outside its basis.
    """

    path: Path
    manifest: dict
    images: list[dict]
    files: list[Path]
    width: int
    height: int
    _basis: np.ndarray | None = field(default=None, repr=False)
    _spec: object | None = field(default=None, repr=False)
    _sun_basis: np.ndarray | None = field(default=None, repr=False)
    _escape: tuple | None = field(default=None, repr=False)
    _hashes: dict | None = field(default=None, repr=False)

    # -- shape ---------------------------------------------------------------------------
    @property
    def n_images(self) -> int:
        return len(self.images)

    @property
    def kinds(self) -> list[str]:
        return [im["kind"] for im in self.images]

    @property
    def directions(self) -> np.ndarray:
        """Math-frame directions (n_sky, 3) of the sky images, in basis order."""
        d = [im["direction"] for im in self.images if im["kind"] == "sky"]
        return np.asarray(d, dtype=float).reshape(-1, 3)

    @property
    def has_overcast(self) -> bool:
        return "overcast" in self.kinds

    @property
    def has_lamps(self) -> bool:
        return "lamps" in self.kinds

    @property
    def sky(self) -> dict:
        return self.manifest.get("sky", {})

    # -- pixels --------------------------------------------------------------------------
    def load_basis(self) -> np.ndarray:
        """All basis images as one C-contiguous float32 array (K, H*W*3), read once (cached)."""
        if self._basis is None:
            n = self.width * self.height * 3
            basis = np.empty((self.n_images, n), dtype=np.float32)
            for k, f in enumerate(self.files):
                basis[k] = self._read_image(f, "basis image",
                                            f"basis image ({self.images[k]['kind']})")
            self._basis = basis
        return self._basis

    @property
    def pixel_hashes(self) -> dict[Path, str]:
        """Every image file the manifest lists (basis, sun, escape) -> its recorded
        ``pixel_sha256`` (entries of bakes that recorded none are left out)."""
        if self._hashes is None:
            entries = list(self.images)
            sun = self.sun or {}
            entries += [e for e in sun.get("direct", []) if isinstance(e, dict)]
            for e in sun.get("indirect", []):
                entries += [e[part] for part in ("total", "bare")
                            if isinstance(e, dict) and isinstance(e.get(part), dict)]
            escape = self.escape or {}
            entries += [escape[part] for part in ("direction", "throughput")
                        if isinstance(escape.get(part), dict)]
            if self.constant is not None:
                entries.append(self.constant)
            self._hashes = {self._sun_path(e): str(e["pixel_sha256"]) for e in entries
                            if isinstance(e.get("file"), str) and e.get("pixel_sha256")}
        return self._hashes

    def _read_image(self, path: Path, label: str, what: str) -> np.ndarray:
        """One of the bake's images as (H*W*3,) float32 (:func:`read_checked_image` against
        the manifest's ``pixel_sha256``)."""
        return read_checked_image(path, label=label, what=what,
                                  pixel_sha256=self.pixel_hashes.get(path),
                                  size=(self.width, self.height),
                                  record=self.path / "manifest.json")

    # -- weights -------------------------------------------------------------------------
    @property
    def spec(self):
        """The :class:`povsky.sky.weights.BasisSpec` of this bake."""
        if self._spec is None:
            from povsky.sky.fit import SkyPolynomial
            from povsky.sky.models import parse_sky_model
            from povsky.sky.weights import BasisSpec

            sky = self.sky
            kwargs = {}
            if "turbidity" in sky:
                kwargs["turbidity"] = float(sky["turbidity"])
            steering = str(sky.get("steering", "exact"))
            if steering not in ("exact", "least-squares"):
                raise PovskyError(f"{self.path / 'manifest.json'}: unknown steering "
                                  f"{steering!r} (this povsky knows exact and least-squares)")
            if steering == "least-squares":
                metric = sky.get("metric", "sky")
                if metric != "sky":
                    raise PovskyError(f"{self.path / 'manifest.json'}: unknown key-sun metric "
                                      f"{metric!r} (this povsky knows 'sky')")
                kwargs["steering_mode"] = steering
                kwargs["tolerance"] = float(sky.get("tolerance", 1e-3))
            try:
                self._spec = BasisSpec(
                    sky=parse_sky_model(str(sky.get("model", "cie:12"))),
                    polynomial=SkyPolynomial(
                        legendre=np.asarray(sky["legendre"], dtype=float),
                        weighting=str(sky.get("fit", "angle")),
                    ),
                    directions=self.directions,
                    overcast_image=self.has_overcast,
                    lamps_image=self.has_lamps,
                    **kwargs,
                )
            except KeyError as exc:
                raise PovskyError(
                    f"{self.path / 'manifest.json'}: the 'sky' section lacks {exc}; {_RERUN}"
                ) from None
        return self._spec

    @property
    def planned(self) -> bool:
        """True for a request-aware bake (key suns, least-squares weights; ``povsky plan``)."""
        return self.sky.get("steering", "exact") == "least-squares"

    def coverage(self, suns, b) -> dict:
        """How well this bake represents frames (suns (F, 3), b): per-frame sky residuals.

        ``{"residual": (F,) relative error of the frame's clear sky in the key-sun basis (0 for
        frames without a clear part, b = 0), "overcast_residual": (F,) the same for the
        overcast part when there is no overcast image (else 0), "tolerance", "ok": (F,)}``.
        For a bake of the paper's complete basis every residual is 0 (steering is exact).
        """
        from povsky.sky.scales import sky_scales

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        b = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
        F = suns.shape[0]
        res = np.zeros(F)
        over = np.zeros(F)
        tol = math.inf
        if self.planned:
            spec = self.spec
            tol = float(spec.tolerance)
            clear, overcast = sky_scales(spec, suns, b)
            need = clear > 0
            if np.any(need):
                res[need] = spec.steering.residual(suns[need])
            if not spec.overcast_image:
                over[overcast > 0] = float(spec.overcast_key_residual or 0.0)
        # a relative slack of 1e-6 for rounding: the keys were chosen to meet ``tol`` exactly
        ok = (res <= tol * (1 + 1e-6)) & (over <= tol * (1 + 1e-6))
        return {"residual": res, "overcast_residual": over, "tolerance": tol, "ok": ok}

    def check_coverage(self, suns, b) -> None:
        """PovskyError (with what to do) when a frame is outside a planned bake's basis."""
        cov = self.coverage(suns, b)
        if np.all(cov["ok"]):
            return
        from povsky.daylight.frames import math_to_compass

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        bad = np.nonzero(~cov["ok"])[0]
        worst = int(bad[np.argmax(np.maximum(cov["residual"], cov["overcast_residual"])[bad])])
        az, el = math_to_compass(suns[worst])
        what = ("its overcast part (this bake has no overcast image: the request it was "
                "planned for was clear, b = 1)" if cov["overcast_residual"][worst] > cov[
                    "residual"][worst] else "its clear sky")
        err = max(cov["residual"][worst], cov["overcast_residual"][worst])
        raise PovskyError(
            f"{self.path}: {len(bad)} of {len(suns)} frames are outside this bake's key-sun "
            f"basis (planned for another request): frame {worst + 1} (sun az {az:.1f}, "
            f"el {el:.1f}) has {what} off by {err:.2g} > tolerance {cov['tolerance']:g}. "
            "Plan and bake for this request (`povsky animate SCENE.pov ...` or `povsky bake "
            "SCENE.pov --date ...`: it extends the bake and reuses every image already "
            "rendered), or bake the complete basis with `--full`"
        )

    def weights(self, suns, b, lamps_gain: float = 1.0, *, check: bool = True) -> np.ndarray:
        """Per-frame image weights (F, K) (:func:`povsky.sky.weights.image_weights`).

        For a planned (key-sun) bake with ``check`` every frame must be within the bake's
        tolerance (:meth:`check_coverage`); a bake of the complete basis covers every sun.
        """
        from povsky.sky.weights import image_weights

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        b = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
        if check and self.planned:
            self.check_coverage(suns, b)
        w = np.asarray(image_weights(self.spec, suns, b, lamps_gain=lamps_gain))
        if w.shape != (suns.shape[0], self.n_images):
            raise PovskyError(
                f"{self.path}: the weights have {w.shape[1]} columns for {self.n_images} "
                f"images; {_RERUN}"
            )
        return w

    def colour_weights(self, suns, b, lamps_gain: float = 1.0, *, check: bool = True
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Per-channel image weights (F, 3, K) of the coloured sky (Preetham's chromaticity,
        :func:`povsky.sky.colourfit.colour_image_weights`) and each frame's per-channel
        residual of the clear sky's fit (F, 3).  Coverage is checked as in :meth:`weights`."""
        from povsky.sky.colourfit import colour_image_weights

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        b = np.broadcast_to(np.asarray(b, dtype=float), (suns.shape[0],))
        if check and self.planned:
            self.check_coverage(suns, b)
        w, res = colour_image_weights(self.spec, suns, b, lamps_gain=lamps_gain)
        if w.shape != (suns.shape[0], 3, self.n_images):
            raise PovskyError(
                f"{self.path}: the weights have {w.shape[-1]} columns for {self.n_images} "
                f"images; {_RERUN}"
            )
        return w, res

    def frame_sky_weights(self, suns, b, skies, lamps_gain: float = 1.0, *,
                          colour: bool = False, check: bool = True
                          ) -> tuple[np.ndarray, dict]:
        """Weights (F, K) (or (F, 3, K) with ``colour``) of frames whose sky is each frame's
        own CIE-form sky (:class:`povsky.sky.anysky.FrameSkies`), and the per-frame fit errors
        (:func:`povsky.sky.anysky.fit_errors`).  Frames whose sky is the bake's own model keep
        :meth:`weights` / :meth:`colour_weights` (errors 0); the others are the least-squares
        fit of :func:`povsky.sky.anysky.frame_sky_weights` on the bake's sky and overcast
        images.  Coverage of the suns is checked as in :meth:`weights`."""
        from povsky.sky.anysky import frame_sky_weights
        from povsky.sky.colourfit import basis_functions

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        n = suns.shape[0]
        b = np.broadcast_to(np.asarray(b, dtype=float), (n,))
        own = self.spec.sky
        other = ~skies.is_own(own)
        # the grey weights of every frame (their lamps and other columns are neutral); the
        # bake's own coloured sky only for the frames of the bake's own sky
        w = np.array(self.weights(suns, b, lamps_gain, check=check), dtype=float)
        if colour:
            w = np.repeat(w[:, None, :], 3, axis=1)
            mine = np.nonzero(~other)[0]
            if mine.size:
                w[mine] = self.colour_weights(suns[mine], b[mine], lamps_gain, check=False)[0]
        errs = {k: np.zeros(n) for k in ("illuminance", "window", "luminance", "horizontal")}
        if not np.any(other):
            return w, errs
        rows = np.nonzero(other)[0]
        spec = self.spec
        sub = skies.subset(rows)
        fw, e = frame_sky_weights(lambda u: basis_functions(spec, u), sub, suns[rows],
                                  b[rows], spec.turbidity, colour)
        n_j = fw.shape[-1]
        w[rows, ..., :n_j] = fw
        for k in errs:
            errs[k][rows] = e[k]
        return w, errs

    # -- the escape pass (povsky.bake.escape) ----------------------------------------------
    @property
    def escape(self) -> dict | None:
        """The manifest's ``escape`` section (where rays reach the sky), if any."""
        section = self.manifest.get("escape")
        return section if isinstance(section, dict) else None

    def load_escape(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The escape pass's direction and throughput images, each (H*W, 3) float32, or None
        when the bake has none or its camera sees no sky."""
        section = self.escape
        if section is None or not section.get("sees_sky", True):
            return None
        if self._escape is None:  # read once (each still, day or report case asks again)
            self._escape = tuple(
                self._read_sun_image(self._checked_sun_path(section[part],
                                                            f"escape image ({part})"),
                                     f"escape image ({part})").reshape(-1, 3)
                for part in ("direction", "throughput"))
        return self._escape

    def refine_escape(self, known: np.ndarray, tolerance: float = 0.1) -> int:
        """Replace the escape pass's decoded direction with ``known`` (P, 3, math frame)
        where the two agree within ``tolerance``: a camera that knows its rays (the sensors'
        hemispheres, :mod:`povsky.pov.sensorcam`) escapes along them unless a mirror or a
        refraction turns them.  POV-Ray's function pigment holds the encoded direction to
        about 1/64 (measured: up to 0.033 off), which put rays up to 1.4 deg above the
        horizon below it.  Returns how many pixels were refined (cached for this bake)."""
        escape = self.load_escape()
        if escape is None:
            return 0
        direction, throughput = (np.asarray(a, dtype=np.float64) for a in escape)
        known = np.asarray(known, dtype=np.float64).reshape(-1, 3)
        if known.shape != direction.shape:
            raise PovskyError(f"internal: {known.shape[0]} known rays for "
                              f"{direction.shape[0]} escape pixels")
        t = np.maximum(throughput, 1e-12)
        decoded = (direction / t - _ESCAPE_MID) / _ESCAPE_HALF
        norm = np.linalg.norm(decoded, axis=1, keepdims=True)
        decoded = decoded / np.maximum(norm, 1e-12)
        close = np.linalg.norm(decoded - known, axis=1) < tolerance
        refined = np.where(close[:, None], t * (_ESCAPE_MID + _ESCAPE_HALF * known), direction)
        self._escape = (refined.astype(np.float32), escape[1])
        return int(close.sum())

    # -- the constant layer (povsky.bake.constant) ------------------------------------------
    @property
    def constant(self) -> dict | None:
        """The manifest's ``constant`` section (the fog's and media's glow), if any."""
        section = self.manifest.get("constant")
        return section if isinstance(section, dict) and "file" in section else None

    def load_constant(self) -> np.ndarray | None:
        """The constant layer's image (H*W*3,) float32, added once to every frame, or None."""
        if self.constant is None:
            return None
        return self._read_sun_image(self._checked_sun_path(self.constant,
                                                           "constant-layer image"),
                                    "constant-layer image")

    # -- the sun (povsky.bake.sun) --------------------------------------------------------
    @property
    def sun(self) -> dict | None:
        """The manifest's ``sun`` section (direct frames, keys of the bounced light), if any."""
        section = self.manifest.get("sun")
        return section if isinstance(section, dict) else None

    def _sun_path(self, entry: dict) -> Path:
        where = f"{self.path / 'manifest.json'}: the image of {entry.get('kind', 'an entry')}"
        return self.path / _named_file(entry, where)

    def _checked_sun_path(self, entry: dict, what: str) -> Path:
        """:meth:`_sun_path`, after checking the file's header against ``entry``."""
        path = self._sun_path(entry)
        if path.is_file() and not path.is_symlink():
            _check_header(path, entry, read_exr_header(path, what=what).metadata,
                          f"{self.path / 'manifest.json'}: {what}")
        return path

    def _read_sun_image(self, path: Path, what: str) -> np.ndarray:
        if not path.is_file():
            raise PovskyError(f"{what} {path} is missing; {_RERUN}")
        return self._read_image(path, what, what)

    @property
    def sun_keys(self) -> np.ndarray:
        """Key suns (K, 3) of the bounced light, in path order."""
        entries = (self.sun or {}).get("indirect", [])
        return np.asarray([e["direction"] for e in entries], dtype=float).reshape(-1, 3)

    def load_sun_basis(self) -> np.ndarray:
        """The bounced-light images (2K, H*W*3) float32: K ``sun-total`` then K ``sun-bare``."""
        if self._sun_basis is None:
            entries = (self.sun or {}).get("indirect", [])
            rows = np.empty((2 * len(entries), self.width * self.height * 3), dtype=np.float32)
            for j, e in enumerate(entries):
                for part, offset in (("total", 0), ("bare", len(entries))):
                    what = f"sun key image ({part})"  # its kind and its key sun's direction
                    entry = e[part] | {"direction": e["direction"], "kind": f"sun-{part}"}
                    rows[offset + j] = self._read_sun_image(
                        self._checked_sun_path(entry, what), what)
            self._sun_basis = rows
        return self._sun_basis

    def beam_colours(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """Each frame's beam colour ``b E_n / pi`` (F,) (:mod:`povsky.daylight.photometry`);
        with ``sky_colour="preetham"`` per channel (F, 3), times the sun's colour of luminance
        1 at its zenith angle (:func:`povsky.sky.colour.sun_rgb`, the bake's turbidity).
        ``beam`` (F,): each frame's own direct normal illuminance in klux instead of gensky's
        ``b E_n`` (a weather file's DNI x efficacy, :mod:`povsky.daylight.weathersky`)."""
        from povsky.daylight.frames import math_to_compass
        from povsky.daylight.photometry import beam_colour

        _, el = math_to_compass(np.asarray(suns, dtype=float).reshape(-1, 3))
        el = np.atleast_1d(el)
        if beam is not None:
            colours = np.broadcast_to(np.asarray(beam, dtype=float), el.shape) / np.pi
            colours = np.where(el > 0, colours, 0.0)
        else:
            colours = beam_colour(el, np.broadcast_to(np.asarray(b, dtype=float), el.shape),
                                  self.spec.sky)
        if sky_colour == "none":
            return colours
        from povsky.sky.colour import check_sky_colour, sun_rgb

        check_sky_colour(sky_colour)
        return colours[:, None] * sun_rgb(90.0 - el, self.spec.turbidity)

    def sun_weights(self, suns, b, sky_colour: str = "none", beam=None) -> np.ndarray:
        """Weights (F, 2K) of :meth:`load_sun_basis`: ``C_f w_fj`` on the totals, minus that
        on the bare renders (the interpolated bounced light, scaled by the beam).  ``w``: of
        the key group (:func:`sun_groups`) whose path the sun lies nearest: its sun pilot's
        fitted weights (``pilot.key_weights``, per candidate sun) interpolated along the
        candidates' path when it has them, else linear along its keys.  With
        ``sky_colour="preetham"`` (F, 3, 2K): the beam's colour per channel
        (:meth:`beam_colours`; ``beam`` as there)."""
        colours = self.beam_colours(suns, b, sky_colour, beam)
        keys = self.sun_keys
        if keys.shape[0] == 0:
            return np.zeros((*colours.shape, 0)) if colours.ndim == 2 else np.zeros(
                (colours.shape[0], 0))
        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        w = np.zeros((suns.shape[0], keys.shape[0]))
        best = np.full(suns.shape[0], np.inf)
        for group in sun_groups(self.sun or {}):
            found = group_weights(self.sun or {}, group, suns)
            if found is None:
                continue
            gw, dist = found
            better = dist < best - 1e-12
            best[better] = dist[better]
            w[better] = 0.0
            if group["keys"]:
                w[np.ix_(better, group["keys"])] = gw[better]
        if colours.ndim == 2:  # per channel
            cw = colours[:, :, None] * w[:, None, :]
            return np.concatenate([cw, -cw], axis=-1)
        cw = colours[:, None] * w
        return np.hstack([cw, -cw])

    def direct_sun_files(self, suns, b, beam=None) -> list[Path | None]:
        """Per frame the direct-sun image of its own sun (None: no beam in that frame).

        PovskyError, with what to do, when a lit frame has no direct-sun image in this bake
        or lies farther from the bounced light's keys than their spacing.
        """
        from povsky.daylight.frames import math_to_compass
        from povsky.daylight.sunpath import find_directions

        suns = np.asarray(suns, dtype=float).reshape(-1, 3)
        suns = suns / np.linalg.norm(suns, axis=1, keepdims=True)
        colours = self.beam_colours(suns, b, beam=beam)
        section = self.sun or {}
        entries = section.get("direct", [])
        found = find_directions([e["direction"] for e in entries], suns)
        dark = find_directions(section.get("dark", []), suns) >= 0
        out: list[Path | None] = []
        missing = []
        for i, j in enumerate(found):
            if colours[i] <= 0 or j < 0:
                out.append(None)  # no beam, or a beam the camera does not see (dark)
                if colours[i] > 0 and not dark[i]:
                    missing.append(i)
                continue
            out.append(self._checked_sun_path(entries[j] | {"kind": "sun"}, "direct-sun image"))
        lit = np.nonzero(colours > 0)[0]
        far = []
        if lit.size:
            far = [int(i) for i in lit[off_sun_path(section, suns[lit])]]
        if missing or far:
            worst = (missing or far)[0]
            az, el = math_to_compass(suns[worst])
            why = ("has no direct-sun image in this bake" if missing else
                   "is farther from the sun keys of the bounced light than their spacing")
            raise PovskyError(
                f"{self.path}: {len(set(missing) | set(far))} of {len(suns)} frames need a sun "
                f"render this bake lacks: frame {worst + 1} (sun az {float(az):.1f}, el "
                f"{float(el):.1f}) {why}. Bake the sun for this request (`povsky animate "
                f"SCENE.pov ...` or `povsky bake SCENE.pov --date ...`), or compose without "
                "the sun (--no-sun)")
        return out

    def load_direct_sun(self, path: Path | None) -> np.ndarray | None:
        """One direct-sun image as (H*W*3,) float32 (None for a frame without a beam)."""
        if path is None:
            return None
        return self._read_sun_image(path, "direct-sun image").reshape(-1)


#: The folders and files povsky writes at the top of a bake directory (and nothing else).
BAKE_FOLDERS = ("images", "sdl", "logs")
BAKE_FILES = ("manifest.json", "lock", ".povsky-bake")
#: The file that marks a directory as a povsky bake directory (written when a bake starts).
MARKER = ".povsky-bake"


def read_checked_image(path: Path, *, label: str, what: str, pixel_sha256: str | None,
                       size: tuple[int, int], record: Path, fix: str = _RERUN) -> np.ndarray:
    """An image of a bake (a steerable one's, or a key-time day's) as (H*W*3,) float32:
    ``size`` (W, H), finite pixels, and the pixels the bake recorded (``pixel_sha256``,
    in ``record``; None: a bake that recorded none): a file replaced by another image,
    even a valid one of the right size, is refused naming it and ``fix``."""
    img = read_exr(path, what=what)
    if pixel_sha256 is not None:
        got = hashlib.sha256(np.ascontiguousarray(img, dtype=np.float32).tobytes())
        if got.hexdigest() != pixel_sha256:
            raise PovskyError(f"{label} {path} does not hold the pixels this bake rendered "
                              f"(its pixel hash differs from {record}: the file was "
                              f"replaced or changed); {fix}")
    width, height = size
    if img.shape != (height, width, 3):
        raise PovskyError(f"{label} {path} is {img.shape[1]}x{img.shape[0]}, expected "
                          f"{width}x{height}; {fix}")
    if not np.all(np.isfinite(img)):
        raise PovskyError(f"{label} {path} has NaN or infinite pixels; {fix}")
    return img.reshape(-1)


def refuse_own_file(bake_dir: str | os.PathLike, output: str | os.PathLike,
                    option: str = "-o") -> None:
    """PovskyError naming ``option`` when ``output`` is one of the bake directory's own files
    (anything in ``images/``, ``sdl/``, ``logs/``, or its manifest, lock or marker): an output
    never replaces a basis image or what the bake needs."""
    bake = Path(bake_dir).resolve()
    out = Path(output).resolve()
    own = [bake / name for name in BAKE_FOLDERS]
    if out in [bake / name for name in BAKE_FILES] or out in own or any(
            out.is_relative_to(folder) for folder in own):
        raise PovskyError(f"{option} {output}: that is one of the bake directory {bake}'s own "
                          f"files ({', '.join(f + '/' for f in BAKE_FOLDERS)}, "
                          f"{', '.join(BAKE_FILES)}); write the output elsewhere")


def light_direction(light: dict) -> list[float] | None:
    """The direction a light dict (``Light.to_dict()``, as records and EXR headers keep it) is
    for: a sky light's first term's, a sun's beam's; None for the others."""
    kind = str(light.get("kind", ""))
    if kind == "sky":
        return [float(v) for v in light["terms"][0]["direction"]]
    if kind.startswith("sun"):
        return [float(v) for v in light["sun"]["direction"]]
    return None


_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _named_file(entry: dict, where: str) -> Path:
    """The file of a manifest entry, which must be ``images/<its key>.exr`` and nothing else
    (no other folder, no path out of the bake directory)."""
    key, file = entry.get("key"), entry.get("file")
    if not isinstance(key, str) or not _KEY.fullmatch(key) or file != f"images/{key}.exr":
        own = f"images/{key}.exr" if isinstance(key, str) and _KEY.fullmatch(key) else (
            "images/<its key>.exr")
        raise PovskyError(f"{where}: names {file!r}, but an image of this bake can only be "
                          f"its own {own}: the manifest was changed; {_RERUN}")
    return Path(file)


def _check_header(path: Path, entry: dict, metadata: dict, where: str) -> None:
    """The image's own header (key and light, written when it was rendered) must agree with
    its manifest entry: a swapped file, direction or kind is refused."""
    problem = None
    key = metadata.get("povsky:key")
    if key is not None and key != entry.get("key"):
        problem = f"the file is image {key}'s, not {entry.get('key')}'s"
    text = metadata.get("povsky:light")
    if problem is None and isinstance(text, str):
        try:
            light = json.loads(text)
            direction = light_direction(light)
        except (ValueError, KeyError, TypeError, IndexError, AttributeError):
            light, direction = None, None
        if isinstance(light, dict):
            kind = entry.get("kind")
            if kind is not None and kind != light.get("kind"):
                problem = f"its kind {kind!r} is not the rendered light's {light.get('kind')!r}"
            elif "direction" in entry and not _same_direction(entry["direction"], direction):
                problem = "its direction is not the one its image was rendered for"
    if problem is not None:
        raise PovskyError(f"{where} ({path}): {problem}: the manifest was changed; {_RERUN}")


def _same_direction(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    try:
        return bool(np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                                rtol=0, atol=1e-9))
    except (TypeError, ValueError):
        return False


def _check_entry(entry, i: int, mpath: Path) -> dict:
    where = f"{mpath}: images[{i}]"
    if not isinstance(entry, dict):
        raise PovskyError(f"{where} is not an object; {_RERUN}")
    kind = entry.get("kind")
    if kind not in KIND_ORDER:
        raise PovskyError(f"{where}: unknown kind {kind!r} (expected one of {KIND_ORDER})")
    file = entry.get("file")
    if not isinstance(file, str) or not file:
        raise PovskyError(f"{where}: no 'file'; {_RERUN}")
    if kind == "sky":
        d = entry.get("direction")
        try:
            v = [float(x) for x in d]
        except (TypeError, ValueError):
            v = []
        if len(v) != 3 or not all(math.isfinite(x) for x in v) or math.hypot(*v) < 1e-9:
            raise PovskyError(f"{where}: sky image needs a 3-vector 'direction', got {d!r}")
    return entry


def bake_basis(path: str | os.PathLike) -> str:
    """``"steerable"`` when the bake directory (or its manifest) lists steerable images (it may
    hold key times too: :func:`holds`), else ``"keytimes"`` when it holds key-time days."""
    bdir, manifest = _manifest.read(path)
    if _manifest.has_steerable(manifest):
        return "steerable"
    return KEYTIMES_BASIS if holds(bdir)["keytime_days"] else "steerable"


def load_bake(path: str | os.PathLike, *, verify_pixels: bool = True) -> Bake:
    """Read and check a bake directory (or its ``manifest.json``).

    Every listed image must exist, be readable, all of one size (the manifest's render size if
    given); with ``verify_pixels`` (default) the pixels are read now (into the cached basis),
    which also catches truncated files.  Errors name the file and say to re-run ``povsky bake``.
    """
    bdir, manifest = _manifest.read(path)
    mpath = bdir / _manifest.MANIFEST
    if not _manifest.has_steerable(manifest) and (
            manifest.get("basis") == KEYTIMES_BASIS or isinstance(manifest.get("keytimes"),
                                                                  dict)):
        raise PovskyError(f"{bdir} holds key times only (a day's clear sky and sun, "
                          f"{KEYTIMES_FILE}), not the steerable sky basis this needs: "
                          "bake the scene into it with --basis steerable (povsky bake "
                          "SCENE.pov --basis steerable --date ...; its key times stay), or "
                          "compose the key-time day with povsky animate / still")
    if manifest.get("complete") is False:
        raise PovskyError(f"{mpath}: the bake is incomplete; {_RERUN}")
    entries = manifest.get("images")
    if not isinstance(entries, list) or not entries:
        raise PovskyError(f"{mpath}: lists no images; {_RERUN}")
    checked = [_check_entry(e, i, mpath) for i, e in enumerate(entries)]
    for kind in ("overcast", "lamps"):
        if sum(e["kind"] == kind for e in checked) > 1:
            raise PovskyError(f"{mpath}: more than one '{kind}' image; {_RERUN}")
    ordered = [e for kind in KIND_ORDER for e in checked if e["kind"] == kind]

    render = manifest.get("render") or {}
    want = (render.get("width"), render.get("height"))
    files: list[Path] = []
    size: tuple[int, int] | None = None
    first: Path | None = None
    for e in ordered:
        where = f"{mpath}: images[{next(i for i, x in enumerate(entries) if x is e)}]"
        f = bdir / _named_file(e, where)
        if f.is_symlink():
            raise PovskyError(f"basis image {f} is a symbolic link, not a file this bake "
                              f"rendered; {_RERUN}")
        if not f.exists():
            raise PovskyError(f"basis image {f} ({e['kind']}) is missing; {_RERUN}")
        try:
            hdr = read_exr_header(f, what=f"basis image ({e['kind']})")
        except PovskyError as exc:
            raise PovskyError(f"{exc}; {_RERUN}") from None
        _check_header(f, e, hdr.metadata, where)
        wh = (hdr.width, hdr.height)
        if size is None:
            size, first = wh, f
            if all(isinstance(v, int) for v in want) and wh != want:
                raise PovskyError(
                    f"basis image {f} is {wh[0]}x{wh[1]} but the manifest says "
                    f"{want[0]}x{want[1]}; {_RERUN}"
                )
        elif wh != size:
            raise PovskyError(
                f"basis image {f} is {wh[0]}x{wh[1]} but {first} is {size[0]}x{size[1]}: "
                f"all basis images must have the same size; {_RERUN}"
            )
        files.append(f)
    assert size is not None
    bake = Bake(path=bdir, manifest=manifest, images=ordered, files=files,
                width=size[0], height=size[1])
    if verify_pixels:
        try:
            bake.load_basis()
        except PovskyError as exc:
            msg = str(exc)
            raise PovskyError(msg if "povsky bake" in msg else f"{msg}; {_RERUN}") from None
    return bake


def sun_groups(section: dict) -> list[dict]:
    """The bounced light's key groups of a manifest ``sun`` section: one per request that chose
    keys (a June bake's, then a December bake's into the same directory), each
    ``{"keys": [indices into indirect], "pilot": its sun pilot or None, "key_spacing_deg",
    "bounced_negligible"}``.  A section without ``groups`` (one request) is one group."""
    groups = section.get("groups")
    if groups is None:
        groups = [{"keys": list(range(len(section.get("indirect", [])))),
                   "pilot": section.get("pilot"),
                   "key_spacing_deg": section.get("key_spacing_deg", 15.0),
                   "bounced_negligible": section.get("bounced_negligible", False)}]
    return [{"keys": [int(i) for i in g.get("keys", [])], "pilot": g.get("pilot"),
             "key_spacing_deg": float(g.get("key_spacing_deg",
                                            section.get("key_spacing_deg", 15.0))),
             "bounced_negligible": bool(g.get("bounced_negligible", False))} for g in groups]


def group_reach(section: dict, group: dict) -> tuple[np.ndarray, float, bool]:
    """Where one key group's bounced light holds: the path (directions in path order) lit
    frames must lie near, how near (deg), and whether that path is the sun pilot's candidates
    (keys it chose with fitted weights, or none because the bounced light is negligible)
    rather than the keys themselves."""
    pilot = group["pilot"] or {}
    entries = section.get("indirect", [])
    keys = [entries[i]["direction"] for i in group["keys"]]
    by_pilot = bool((not keys and group["bounced_negligible"])
                    or pilot.get("key_weights") is not None)
    path = pilot.get("candidate_suns", []) if by_pilot else keys
    return (np.asarray(path, dtype=float).reshape(-1, 3), group["key_spacing_deg"], by_pilot)


def group_weights(section: dict, group: dict, suns: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """(weights (F, len(group keys)), distance (F,) deg of each sun from the group's path), or
    None for a group with no path: the pilot's fitted weights at its candidates interpolated
    along their path when it has them, else linear along the group's keys."""
    from povsky.daylight.sunpath import interpolation_weights

    path, _, _ = group_reach(section, group)
    if path.shape[0] == 0:
        return None
    along, dist = interpolation_weights(path, suns)
    pilot = group["pilot"] or {}
    fitted = pilot.get("key_weights")
    n = len(group["keys"])
    if fitted is not None and np.shape(fitted) == (path.shape[0], n):
        return along @ np.asarray(fitted, dtype=float), dist
    if not n:  # the pilot found the bounced light negligible along its path
        return np.zeros((suns.shape[0], 0)), dist
    if fitted is not None:  # weights that do not fit its keys: linear along the keys
        entries = section.get("indirect", [])
        return interpolation_weights([entries[i]["direction"] for i in group["keys"]], suns)
    return along, dist


def off_sun_path(section: dict, suns) -> np.ndarray:
    """(F,) bool: lit ``suns`` (F, 3) farther than its reach from every key group's path."""
    from povsky.daylight.sunpath import interpolation_weights

    suns = np.asarray(suns, dtype=float).reshape(-1, 3)
    off = np.ones(suns.shape[0], dtype=bool)
    if suns.shape[0] == 0:
        return off
    for group in sun_groups(section):
        path, spacing, _ = group_reach(section, group)
        if path.shape[0]:
            off &= interpolation_weights(path, suns)[1] > spacing
    return off
