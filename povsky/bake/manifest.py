"""The bake directory's ``manifest.json``: the one place that reads, validates and writes it.

A bake directory is a store of layer sets, the contract between the stages (files between
them).  Its manifest may hold two kinds of basis at once, and baking either kind into the
directory keeps the other (:func:`merge`):

* the **steerable** basis (:mod:`povsky.bake.execute`): ``images`` (every basis image: kind,
  direction, key, file, hashes), ``sky`` (the basis's polynomial and steering), ``render`` and
  ``options`` (how it was rendered), ``scene`` (the scene's path and file hashes), ``frame``,
  ``escape`` (the exact seen sky), ``constant`` (fog and media glow), ``sun`` (direct-sun
  frames and bounced-light keys, in key groups per request);
* the **key times** (:mod:`povsky.bake.keyplan`): ``keytimes`` (the pointer: ``{"file":
  "keytimes.json", "keys", "overcast", "direct_frames", "sky_colour", "days"}``) and
  ``"basis": "keytimes"`` (what older povsky wrote and reads); the days themselves are in
  ``keytimes.json`` (:mod:`povsky.bake.keyrecord`: one section per day, each with its own
  size, keys, weights and images).

``plan`` is the list of the requests the directory was baked for, oldest first (a manifest
from before several were kept has one object: :func:`plans` reads it as a list of one).  A
directory with steerable ``images`` that also has key times serves both; which days it
holds is ``keytimes.json``'s, whatever ``basis`` says.  :func:`holds` tells cheaply (no
pixels read) what a directory stores.

The baker builds a bake's sections (:func:`povsky.bake.baker.manifest_data`); this module
reads them (:func:`read`, :func:`read_if_valid`) with the format version and the types of its
sections checked, and writes it atomically (:func:`write`), so a manifest never points at a
missing or partial image.  It imports no POV-Ray code: compositing reads bakes through it
(:mod:`povsky.bake.bakedir`).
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

#: Top-level sections and the JSON type(s) each must have when present.
SECTIONS: dict[str, type | tuple[type, ...]] = {
    "complete": bool, "povsky_version": str, "scene": dict, "frame": dict, "sky": dict,
    "render": dict, "options": dict, "images": list, "plan": (list, dict), "escape": dict,
    "constant": dict, "sun": dict, "basis": str, "keytimes": dict}
#: The sections of the steerable basis (and how it was rendered): a key-time bake into the
#: directory keeps them as they are.
STEERABLE_SECTIONS = ("images", "sky", "render", "options", "scene", "frame", "escape",
                      "constant", "sun")
#: The sections of the key times' pointer: a steerable bake into the directory keeps them.
KEYTIME_SECTIONS = ("basis", "keytimes")
#: The manifest's ``basis`` when the directory holds key times.
KEYTIMES_BASIS = "keytimes"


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
            names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple)
                                                     else (kind,)))
            raise PovskyError(f"{mpath}: '{name}' is not a JSON {names} "
                              f"({type(value).__name__}); {RERUN}")
    for i, entry in enumerate(plans(manifest)):
        if not isinstance(entry, dict):
            raise PovskyError(f"{mpath}: plan[{i}] is not a JSON object "
                              f"({type(entry).__name__}); {RERUN}")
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


# --------------------------------------------------------------------------------------------
# what a directory stores, and a new bake's manifest that keeps it


def plans(manifest: dict) -> list:
    """The requests the directory was baked for, oldest first: the ``plan`` list (an old
    manifest's one ``plan`` object is a list of one; none: empty)."""
    plan = manifest.get("plan")
    if plan is None:
        return []
    return [plan] if isinstance(plan, dict) else list(plan)


def has_steerable(manifest: dict | None) -> bool:
    """Whether the manifest lists steerable basis images."""
    return bool(manifest) and isinstance(manifest.get("images"), list) \
        and len(manifest["images"]) > 0


def _day_date(day: dict) -> str | None:
    """A key-time day's date (``YYYY-MM-DD``, of its request's first frame), if recorded."""
    first = (day.get("request") or {}).get("first") if isinstance(day.get("request"),
                                                                   dict) else None
    return first[:10] if isinstance(first, str) and len(first) >= 10 else None


def holds(bake_dir: str | os.PathLike) -> dict:
    """What the bake directory stores, from its manifest and ``keytimes.json`` only (no image
    is opened):

    ``{"steerable": bool, "images": n steerable images, "planned": bool (least-squares key
    suns; False: the complete basis), "size": [w, h] or None, "quality", "sky", "sun": bool,
    "escape": bool, "keytime_days": [each day's date or None, oldest first],
    "keytime_sizes": [[w, h] per day], "keytimes_problem": None or why ``keytimes.json`` is
    unreadable (its days are then left out), "requests": :func:`plans`}``.

    A directory without a manifest (new, or never finished) holds nothing (every count 0);
    a manifest that is not valid is a PovskyError naming it."""
    from povsky.bake.keyrecord import KEYTIMES_FILE, read_days

    directory = Path(bake_dir)
    out: dict = {"steerable": False, "images": 0, "planned": False, "size": None,
                 "quality": None, "sky": None, "sun": False, "escape": False,
                 "keytime_days": [], "keytime_sizes": [], "keytimes_problem": None,
                 "requests": []}
    if not (directory / MANIFEST).is_file():
        return out
    _, data = read(directory)
    render = data.get("render") or {}
    sky = data.get("sky") or {}
    steerable = has_steerable(data)
    out.update(steerable=steerable, images=len(data["images"]) if steerable else 0,
               planned=steerable and sky.get("steering", "exact") == "least-squares",
               size=[render.get("width"), render.get("height")] if steerable else None,
               quality=render.get("quality") if steerable else None,
               sky=sky.get("model") if steerable else None,
               sun=steerable and isinstance(data.get("sun"), dict),
               escape=steerable and isinstance(data.get("escape"), dict),
               requests=plans(data))
    if (directory / KEYTIMES_FILE).is_file():
        try:
            days = read_days(directory)
        except PovskyError as exc:
            out["keytimes_problem"] = str(exc)
        else:
            out["keytime_days"] = [_day_date(d) for d in days]
            out["keytime_sizes"] = [list(d["size"]) for d in days]
    return out


def _same_request(a: dict, b: dict) -> bool:
    return a.get("basis", "steerable") == b.get("basis", "steerable") \
        and a.get("request") == b.get("request")


def merge(previous: dict | None, data: dict, kind: str, *, keep_steerable: bool = True
          ) -> dict:
    """The manifest a new bake writes into a directory whose manifest was ``previous``
    (None: none, or not valid): ``data``, the new bake's own (its ``plan`` one request's
    object), keeping what the directory held of the other kind.

    ``kind`` ``"keytimes"``: a key-time day was added; the steerable sections
    (:data:`STEERABLE_SECTIONS`) of ``previous`` stay as they were when it lists images.
    ``kind`` ``"steerable"``: a steerable bake; the key-time pointer (:data:`KEYTIME_SECTIONS`)
    stays (``data``'s images are already the union, :mod:`povsky.bake.execute`);
    ``keep_steerable`` False: the earlier steerable basis was replaced (other options), so
    its requests are no longer listed.  ``plan`` becomes the list of every request served,
    this one last (the same request baked again moves last)."""
    if kind not in ("keytimes", "steerable"):
        raise ValueError(f"unknown basis kind {kind!r}")
    out = dict(data)
    earlier = plans(previous) if previous else []
    if previous:
        if kind == "keytimes" and has_steerable(previous):
            out.update({k: previous[k] for k in STEERABLE_SECTIONS if k in previous})
        if kind == "steerable" and isinstance(previous.get("keytimes"), dict):
            out.update({k: previous[k] for k in KEYTIME_SECTIONS if k in previous})
        if kind == "steerable" and not keep_steerable:
            earlier = [p for p in earlier if p.get("basis") == KEYTIMES_BASIS]
    mine = [p | ({} if "basis" in p else {"basis": kind}) for p in plans(data)]
    kept = [p for p in earlier if not any(_same_request(p, m) for m in mine)]
    out["plan"] = kept + mine
    return out
