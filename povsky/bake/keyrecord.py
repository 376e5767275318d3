"""The key times' record in a bake directory (``keytimes.json``): read side, no renders.

Written by :func:`povsky.bake.keytimes.bake_keytimes`; read by it and by the compositor
(:mod:`povsky.compose.keytimes`), which may not reach POV-Ray (``tests/test_layout.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.daylight.frames import math_to_compass
from povsky.daylight.photometry import beam_colour
from povsky.errors import PovskyError
from povsky.sky.colour import check_sky_colour, sun_rgb
from povsky.sky.scales import DEFAULT_TURBIDITY

__all__ = ["KEYTIMES_FILE", "KeyTimes", "beam_colours", "read_keytimes", "times_beam"]

#: The key times' record in the bake directory.
KEYTIMES_FILE = "keytimes.json"


def beam_colours(suns, b=1.0, sky_colour: str = "none") -> np.ndarray:
    """The beam's colour ``C`` of each sun (F,) grey, or (F, 3) per channel in colour: the
    gensky beam ``b E_n / pi`` times the sun's own colour of luminance 1 at its zenith angle
    (:func:`povsky.sky.colour.sun_rgb` at the turbidity of the coloured direct renders,
    :func:`povsky.bake.direct.direct_sky_light`)."""
    _, el = math_to_compass(np.asarray(suns, dtype=float).reshape(-1, 3))
    el = np.atleast_1d(el)
    c = np.atleast_1d(beam_colour(el, np.broadcast_to(np.asarray(b, dtype=float), el.shape)))
    if check_sky_colour(sky_colour) == "none":
        return c
    return c[:, None] * sun_rgb(90.0 - el, DEFAULT_TURBIDITY)


def times_beam(direct: np.ndarray, beams: np.ndarray) -> np.ndarray:
    """``C D``: direct-sun images (N, P*3) times their beams (N,) grey or (N, 3) per
    channel."""
    if beams.ndim == 1:
        return beams[:, None] * direct
    n = direct.shape[0]
    return (direct.reshape(n, -1, 3) * beams[:, None, :]).reshape(n, -1)


@dataclass
class KeyTimes:
    """The key times of a request: what to render and how frames mix it."""

    suns: np.ndarray  # (F, 3) the lit frames' suns, path order
    candidate_suns: np.ndarray  # (C, 3)
    key_suns: np.ndarray  # (K, 3) the keys' suns (among the candidates)
    #: fitted weights at the candidates per tile: (C, K, ny, nx) grey, (C, 3, K, ny, nx) per
    #: channel (R, G, B) for a coloured sky
    key_weights: np.ndarray
    reach_deg: float
    tolerance: float
    report: dict = field(default_factory=dict)
    #: (F,) bool: frames whose beam lights nothing the camera sees (no direct-sun render)
    dark: np.ndarray | None = None
    #: the colour model the keys and the pilot were rendered in (``"none"``: grey;
    #: ``"preetham"``: Preetham's sky and the sun's own colour, :mod:`povsky.sky.colour`)
    sky_colour: str = "none"
    #: (F,) each lit frame's direct-sun window ``(x0, y0, x1, y1)`` or None (the whole
    #: image): where its beam can land (:mod:`povsky.bake.beamwindow`); None: every frame whole
    windows: list | None = None

    def format(self) -> str:
        """What the key times render and why, the error budget's split, and the fallback."""
        r = self.report
        b = r.get("budget", {})
        n_dark = int(np.count_nonzero(self.dark)) if self.dark is not None else 0
        return (f"key times: {len(self.key_suns)} radiosity renders of the clear sky and the "
                f"sun{' in colour (Preetham sky, the sun its own colour)' if self.coloured else ''}"
                f" (the pilot's {r.get('candidates')} candidate suns, "
                f"{r.get('candidate_spacing_deg')} deg apart, at {r.get('size')} "
                f"{r.get('quality')}; weights fitted per tile {r.get('tiles')}"
                + (", per channel" if self.coloured else "") + "), "
                + ("+ the overcast image (frames with b < 1), " if r.get("cloudy_frames")
                   else "no overcast image (every frame clear), ")
                + f"+ {len(self.suns) - n_dark} direct-sun frames (radiosity off; {n_dark} "
                f"frames' beam lights nothing seen"
                + (f"; drawn where the beam can land: {r['beam_window_share']:.0%} of the "
                   "image on average" if r.get("beam_window_share", 1.0) < 1.0 else "")
                + "); error budget "
                f"{b.get('total')} per frame: sky {b.get('sky')} (exact in the keys, the seen "
                f"sky exact per frame), key interpolation {b.get('interpolation')} (measured: "
                f"at most {r.get('error_max', 0):.3g} at the candidates), the rest "
                f"{b.get('rest')}; suns farther than {self.reach_deg:.3g} deg from the day's "
                "path fall back to the steerable sky basis and sun keys (povsky plan)")

    def covers(self, suns) -> np.ndarray:
        """(F,) bool: suns within the keys' reach of the candidates' path."""
        from povsky.daylight.sunpath import interpolation_weights

        s = np.asarray(suns, dtype=float).reshape(-1, 3)
        return interpolation_weights(self.candidate_suns, s)[1] <= self.reach_deg + 1e-9

    @property
    def tiles(self) -> tuple[int, int]:
        return int(self.key_weights.shape[-1]), int(self.key_weights.shape[-2])

    @property
    def coloured(self) -> bool:
        """Whether the weights are per channel (a coloured sky)."""
        return self.key_weights.ndim == 5

    def weights(self, suns) -> np.ndarray:
        """Each sun's key weights per tile, (F, K, ny, nx) grey or (F, 3, K, ny, nx) per
        channel (the candidates' fitted weights interpolated along their path)."""
        from povsky.daylight.sunpath import interpolation_weights

        along, _ = interpolation_weights(self.candidate_suns,
                                         np.asarray(suns, dtype=float).reshape(-1, 3))
        return np.einsum("fc,c...->f...", along, self.key_weights)


def read_keytimes(directory: str | Path) -> tuple[dict, KeyTimes]:
    """The bake directory's ``keytimes.json`` and its :class:`KeyTimes` (PovskyError if
    absent or broken)."""
    path = Path(directory) / KEYTIMES_FILE
    try:
        data = json.loads(path.read_text())
        colour = str(data.get("sky_colour", "none"))
        channels = (3,) if colour != "none" else ()
        kt = KeyTimes(np.asarray([e["direction"] for e in data["direct"]]
                                 + list(data.get("dark", [])), dtype=float).reshape(-1, 3),
                      np.asarray(data["candidate_suns"], dtype=float),
                      np.asarray([k["direction"] for k in data["keys"]],
                                 dtype=float).reshape(-1, 3),
                      np.asarray(data["key_weights"], dtype=float).reshape(
                          len(data["candidate_suns"]), *channels, len(data["keys"]),
                          int(data["tiles"][1]), int(data["tiles"][0])),
                      float(data["reach_deg"]), float(data["tolerance"]), data.get("pilot", {}),
                      sky_colour=colour)
    except FileNotFoundError:
        raise PovskyError(f"{path}: no key times in this bake directory; bake them first "
                          "(bake_keytimes), or compose with the steerable sky") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise PovskyError(f"{path}: unreadable key-time record ({exc}); bake again") from None
    kt.candidate_suns = kt.candidate_suns.reshape(-1, 3)
    return data, kt
