"""The image records a bake directory holds: finished ones only.

``images/*.json`` also matches the hidden temp file of a record being written
(``.KEY.xxxxxxxx.tmp.json``, :mod:`povsky.atomic`); a test that waits for, counts or reads the
records must not take that for a finished one (a kill right then leaves only the temp file).
"""

from __future__ import annotations

from pathlib import Path


def finished_records(bake_dir: Path) -> list[Path]:
    """The finished image records (``images/<key>.json``) of ``bake_dir``."""
    return sorted(p for p in Path(bake_dir).glob("images/*.json") if not p.name.startswith("."))
