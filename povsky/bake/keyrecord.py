"""The key times' record in a bake directory (``keytimes.json``): read side, no renders.

Written by :func:`povsky.bake.keytimes.bake_keytimes`; read by it and by the compositor
(:mod:`povsky.compose.keytimes`), which may not reach POV-Ray (``tests/test_layout.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from povsky.errors import PovskyError

__all__ = ["KEYTIMES_FILE", "KeyTimes", "read_keytimes"]

#: The key times' record in the bake directory.
KEYTIMES_FILE = "keytimes.json"


@dataclass
class KeyTimes:
    """The key times of a request: what to render and how frames mix it."""

    suns: np.ndarray  # (F, 3) the lit frames' suns, path order
    candidate_suns: np.ndarray  # (C, 3)
    key_suns: np.ndarray  # (K, 3) the keys' suns (among the candidates)
    key_weights: np.ndarray  # (C, K, ny, nx) fitted weights at the candidates, per tile
    reach_deg: float
    tolerance: float
    report: dict = field(default_factory=dict)
    #: (F,) bool: frames whose beam lights nothing the camera sees (no direct-sun render)
    dark: np.ndarray | None = None

    def format(self) -> str:
        """What the key times render and why, the error budget's split, and the fallback."""
        r = self.report
        b = r.get("budget", {})
        n_dark = int(np.count_nonzero(self.dark)) if self.dark is not None else 0
        return (f"key times: {len(self.key_suns)} radiosity renders of the clear sky and the "
                f"sun (the pilot's {r.get('candidates')} candidate suns, "
                f"{r.get('candidate_spacing_deg')} deg apart, at {r.get('size')} "
                f"{r.get('quality')}; weights fitted per tile {r.get('tiles')}), "
                + ("+ the overcast image (frames with b < 1), " if r.get("cloudy_frames")
                   else "no overcast image (every frame clear), ")
                + f"+ {len(self.suns) - n_dark} direct-sun frames (radiosity off; {n_dark} "
                f"frames' beam lights nothing seen); error budget "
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
        return int(self.key_weights.shape[3]), int(self.key_weights.shape[2])

    def weights(self, suns) -> np.ndarray:
        """(F, K, ny, nx) each sun's key weights per tile (the candidates' fitted weights
        interpolated along their path)."""
        from povsky.daylight.sunpath import interpolation_weights

        along, _ = interpolation_weights(self.candidate_suns,
                                         np.asarray(suns, dtype=float).reshape(-1, 3))
        return np.einsum("fc,ckyx->fkyx", along, self.key_weights)


def read_keytimes(directory: str | Path) -> tuple[dict, KeyTimes]:
    """The bake directory's ``keytimes.json`` and its :class:`KeyTimes` (PovskyError if
    absent or broken)."""
    path = Path(directory) / KEYTIMES_FILE
    try:
        data = json.loads(path.read_text())
        kt = KeyTimes(np.asarray([e["direction"] for e in data["direct"]]
                                 + list(data.get("dark", [])), dtype=float).reshape(-1, 3),
                      np.asarray(data["candidate_suns"], dtype=float),
                      np.asarray([k["direction"] for k in data["keys"]],
                                 dtype=float).reshape(-1, 3),
                      np.asarray(data["key_weights"], dtype=float).reshape(
                          len(data["candidate_suns"]), len(data["keys"]),
                          int(data["tiles"][1]), int(data["tiles"][0])),
                      float(data["reach_deg"]), float(data["tolerance"]), data.get("pilot", {}))
    except FileNotFoundError:
        raise PovskyError(f"{path}: no key times in this bake directory; bake them first "
                          "(bake_keytimes), or compose with the steerable sky") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise PovskyError(f"{path}: unreadable key-time record ({exc}); bake again") from None
    kt.candidate_suns = kt.candidate_suns.reshape(-1, 3)
    return data, kt
