"""The numbered frames ``animate --frames-dir`` writes (``frame_00001.png`` ...), and the
stale ones an earlier, longer run left in the same folder.

A folder that held a 30-frame run and now gets a 15-frame one would otherwise show frames
16-30 of the old day beside 1-15 of the new one, with no word.  Only files of povsky's own
name pattern, in the format being written and numbered past this run's last frame, are
removed, and the summary says how many; nothing else in the folder is touched.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["frame_name", "remove_stale_frames", "stale_frames"]

_DIGITS = 5


def frame_name(index: int, fmt: str) -> str:
    """``frame_00001.png`` for index 0."""
    return f"frame_{index + 1:0{_DIGITS}d}.{fmt}"


def stale_frames(folder: Path, frames: int, fmt: str) -> list[Path]:
    """Files ``frame_NNNNN.<fmt>`` in ``folder`` numbered above ``frames``, in order."""
    pattern = re.compile(rf"frame_(\d{{{_DIGITS}}})\.{re.escape(fmt)}")
    found = []
    for path in Path(folder).iterdir():
        match = pattern.fullmatch(path.name)
        if match and int(match[1]) > frames and path.is_file() and not path.is_symlink():
            found.append((int(match[1]), path))
    return [path for _, path in sorted(found)]


def remove_stale_frames(folder: Path, frames: int, fmt: str) -> str | None:
    """Remove :func:`stale_frames`; return the note that says so (None if there were none)."""
    stale = stale_frames(folder, frames, fmt)
    if not stale:
        return None
    removed = 0
    for path in stale:
        try:
            path.unlink()
            removed += 1
        except OSError:
            pass
    left = len(stale) - removed
    note = (f"{folder}: removed {removed} frame{'' if removed == 1 else 's'} of an earlier, "
            f"longer run ({stale[0].name} .. {stale[-1].name})")
    if left:
        note += f"; {left} could not be removed: delete them by hand"
    return note
