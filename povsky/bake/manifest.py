"""The bake directory's ``manifest.json``: the one place that reads, validates and writes it.

A bake directory is the contract between the stages (files between them): the manifest lists
every image (kind, direction, key, file, hashes) and the sections the stages add: ``sky``
(the steerable basis and its polynomial), ``render`` and ``options`` (how it was rendered),
``scene`` (the scene's path and file hashes), ``plan`` (what it was planned for), ``escape``
(the exact seen sky), ``constant`` (fog and media glow), ``sun`` (direct-sun frames and
bounced-light keys).  The baker builds its content (:func:`povsky.bake.baker.manifest_data`);
this module reads it (:func:`read`, :func:`read_if_valid`) with the format version and the
types of its sections checked, and writes it atomically (:func:`write`), so a manifest never
points at a missing or partial image.  It imports no POV-Ray code: compositing reads bakes
through it (:mod:`povsky.bake.bakedir`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from povsky import atomic
from povsky.errors import PovskyError

MANIFEST = "manifest.json"
#: The format this povsky writes and reads.
FORMAT = 1
RERUN = "re-run `povsky bake` to render it again"

#: Top-level sections and the JSON type each must have when present.
SECTIONS: dict[str, type] = {"complete": bool, "povsky_version": str, "scene": dict,
                             "frame": dict, "sky": dict, "render": dict, "options": dict,
                             "images": list, "plan": dict, "escape": dict, "constant": dict,
                             "sun": dict}


def manifest_path(path: str | os.PathLike) -> tuple[Path, Path]:
    """(bake directory, its manifest) for a bake directory or its ``manifest.json``;
    PovskyError saying what to do when it is neither."""
    path = Path(path)
    if path.is_file() and path.name == MANIFEST:
        return path.parent, path
    if not path.exists():
        raise PovskyError(f"bake directory {path} does not exist; run `povsky bake SCENE` first")
    if not path.is_dir():
        raise PovskyError(f"{path} is not a bake directory (expected SCENE.povsky/)")
    mpath = path / MANIFEST
    if not mpath.is_file():
        raise PovskyError(f"{path} has no {MANIFEST}: not a (finished) bake; run "
                          "`povsky bake SCENE`")
    return path, mpath


def validate(manifest: object, mpath: Path) -> dict:
    """``manifest`` if it is a format-:data:`FORMAT` object whose sections have their types;
    PovskyError naming the file otherwise."""
    if not isinstance(manifest, dict):
        raise PovskyError(f"{mpath}: expected a JSON object; {RERUN}")
    fmt = manifest.get("format")
    if fmt != FORMAT:
        raise PovskyError(f"{mpath}: unsupported manifest format {fmt!r} (this povsky reads "
                          f"{FORMAT})")
    for name, kind in SECTIONS.items():
        value = manifest.get(name)
        if value is not None and not isinstance(value, kind):
            raise PovskyError(f"{mpath}: '{name}' is not a JSON {kind.__name__} "
                              f"({type(value).__name__}); {RERUN}")
    return manifest


def read(path: str | os.PathLike) -> tuple[Path, dict]:
    """(bake directory, manifest) of a bake directory or its manifest file, validated."""
    bdir, mpath = manifest_path(path)
    raw = atomic.read_limited(mpath, "the bake's manifest")  # never a /dev/zero read whole
    try:
        data = json.loads(raw.decode("utf-8"))
    except json.JSONDecodeError as exc:
        raise PovskyError(f"{mpath}:{exc.lineno}: invalid JSON ({exc.msg}); {RERUN}") from None
    except UnicodeDecodeError as exc:
        raise PovskyError(f"{mpath}: not UTF-8 text (byte {exc.start}); {RERUN}") from None
    return bdir, validate(data, mpath)


def read_if_valid(directory: str | os.PathLike) -> dict | None:
    """The directory's manifest when there is a valid one, else None (an earlier bake that a
    new one may extend: anything unreadable is simply not reused)."""
    try:
        return read(Path(directory) / MANIFEST)[1]
    except PovskyError:
        return None


def section(directory: str | os.PathLike, name: str) -> dict | None:
    """One section of the directory's valid manifest (None when absent or invalid)."""
    manifest = read_if_valid(directory)
    return None if manifest is None else manifest.get(name)


def write(directory: str | os.PathLike, manifest: dict) -> Path:
    """Write ``manifest`` into ``directory`` atomically (temp file + rename), validated first."""
    path = Path(directory) / MANIFEST
    atomic.write_json(path, validate(manifest, path))
    return path
