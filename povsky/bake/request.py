"""What a bake is for: each frame's sun and cloudiness (the input of :mod:`povsky.bake.plan`)."""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

import numpy as np

from povsky.daylight.frames import math_to_compass
from povsky.errors import PovskyError

__all__ = ["Request"]


@dataclass(frozen=True, eq=False)
class Request:
    """What a bake is for: each frame's sun (F, 3, math frame) and cloudiness b (F,).

    ``times`` (optional, one per frame) and ``description`` only label the plan.  ``skies``
    (optional, a :class:`povsky.sky.anysky.FrameSkies`): each frame's own sky when it is not
    the bake's (another CIE type, a weather file's Perez skies); the plan then adds what they
    need (:mod:`povsky.bake.skyplan`).  None: every frame's sky is the bake's own.
    """

    suns: np.ndarray
    b: np.ndarray
    times: tuple[dt.datetime, ...] | None = None
    description: str = ""
    skies: object | None = None

    def __post_init__(self) -> None:
        s = np.asarray(self.suns, dtype=float)
        if s.ndim == 1:
            s = s[None, :]
        if s.ndim != 2 or s.shape[1] != 3 or s.shape[0] == 0:
            raise PovskyError(f"a request needs suns of shape (F, 3), F >= 1; got {s.shape}")
        norms = np.linalg.norm(s, axis=1)
        if not np.all(np.isfinite(norms)) or np.any(norms == 0):
            raise PovskyError("a request's sun vectors must be finite and non-zero")
        s = s / norms[:, None]
        b = np.broadcast_to(np.asarray(self.b, dtype=float), (s.shape[0],)).copy()
        if np.any(~np.isfinite(b)) or np.any(b < 0) or np.any(b > 1):
            raise PovskyError("cloudiness b must be in [0, 1] (1 = clear, 0 = overcast)")
        if self.times is not None and len(self.times) != s.shape[0]:
            raise PovskyError(f"{len(self.times)} times for {s.shape[0]} frames")
        if self.skies is not None and len(self.skies) != s.shape[0]:
            raise PovskyError(f"{len(self.skies)} frame skies for {s.shape[0]} frames")
        for a in (s, b):
            a.setflags(write=False)
        object.__setattr__(self, "suns", s)
        object.__setattr__(self, "b", b)
        if self.times is not None:
            object.__setattr__(self, "times", tuple(self.times))

    @classmethod
    def from_timeline(cls, timeline) -> Request:
        """The frames of a :class:`povsky.daylight.timeline.Timeline` (days at one place)."""
        text = timeline.describe()
        skies = getattr(timeline, "skies", None)  # a weather file's Perez skies
        if skies is not None:
            text += f", skies of {getattr(timeline, 'source', 'a weather file')}"
        return cls(timeline.suns, timeline.b, tuple(timeline.times), text, skies)

    def __len__(self) -> int:
        return int(self.suns.shape[0])

    def frame_label(self, i: int) -> str:
        """``HH:MM`` (or ``frame i``) with the sun's azimuth and elevation."""
        az, el = math_to_compass(self.suns[i])
        when = (f"{self.times[i]:%Y-%m-%d %H:%M}" if self.times is not None
                else f"frame {i + 1}")
        return f"{when}, sun az {float(az):.1f} el {float(el):.1f}"

    def summary(self) -> dict:
        b = self.b
        out = {"frames": len(self), "description": self.description,
               "b_min": float(b.min()), "b_max": float(b.max()),
               "clear_frames": int(np.count_nonzero(b > 0)),
               "cloudy_frames": int(np.count_nonzero(b < 1))}
        if self.times is not None:
            out["first"] = self.times[0].isoformat(timespec="minutes")
            out["last"] = self.times[-1].isoformat(timespec="minutes")
        return out
