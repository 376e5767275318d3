"""EXR and PNG reading and writing through OpenImageIO; every write is atomic.

Atomic: the image goes to a temporary file in the destination directory (same file system),
which is renamed over the destination with :func:`os.replace` only once it is complete, so a
reader never sees a half-written file and a failed write leaves the old file (if any) alone.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenImageIO as oiio  # noqa: N813 - the library's usual alias

from povsky.atomic import atomic_output
from povsky.errors import PovskyError

__all__ = ["atomic_output", "read_exr", "read_exr_header", "write_exr", "write_png", "ExrHeader"]


class ExrHeader(tuple):
    """(width, height, nchannels, channel names, metadata dict) of an image file."""

    __slots__ = ()

    def __new__(cls, width: int, height: int, nchannels: int, channels: tuple, metadata: dict):
        return super().__new__(cls, (width, height, nchannels, channels, metadata))

    width = property(lambda self: self[0])
    height = property(lambda self: self[1])
    nchannels = property(lambda self: self[2])
    channels = property(lambda self: self[3])
    metadata = property(lambda self: self[4])


def _open(path: Path, what: str) -> oiio.ImageInput:
    if not path.exists():
        raise PovskyError(f"{what} {path} does not exist")
    if not path.is_file():
        raise PovskyError(f"{what} {path} is not a file")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        msg = oiio.geterror().strip().splitlines()
        detail = msg[0] if msg else "unknown error"
        raise PovskyError(f"{what} {path} is not a readable image ({detail})")
    return inp


def _metadata(spec: oiio.ImageSpec) -> dict:
    out = {}
    for p in spec.extra_attribs:
        v = p.value
        out[p.name] = v if isinstance(v, str | int | float) else str(v)
    return out


def read_exr_header(path: str | os.PathLike, what: str = "image") -> ExrHeader:
    """Open ``path`` and read only its header; :class:`PovskyError` if it is not an image."""
    p = Path(path)
    inp = _open(p, what)
    try:
        spec = inp.spec()
        return ExrHeader(spec.width, spec.height, spec.nchannels, tuple(spec.channelnames),
                         _metadata(spec))
    finally:
        inp.close()


def _rgb_channels(names: tuple[str, ...], n: int) -> list[int]:
    upper = [c.split(".")[-1].upper() for c in names]
    if all(c in upper for c in "RGB"):
        return [upper.index(c) for c in "RGB"]
    if n >= 3:
        return [0, 1, 2]
    return [0, 0, 0]  # grey (Y) -> RGB


def read_exr(path: str | os.PathLike, what: str = "image") -> np.ndarray:
    """Read an image (any format OpenImageIO reads; EXR here) as linear float32 ``(H, W, 3)``.

    RGB channels by name (R, G, B; alpha and others ignored), a single channel is replicated.
    Missing, unreadable and truncated files raise :class:`PovskyError` naming the file.
    """
    p = Path(path)
    inp = _open(p, what)
    try:
        spec = inp.spec()
        pix = inp.read_image(0, 0, 0, spec.nchannels, "float")
        if pix is None or inp.has_error:
            err = inp.geterror().strip() or oiio.geterror().strip() or "read error"
            raise PovskyError(
                f"{what} {p} is incomplete or corrupt ({err.splitlines()[0]})"
            )
    finally:
        inp.close()
    pix = np.asarray(pix, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    idx = _rgb_channels(tuple(spec.channelnames), spec.nchannels)
    if idx == [0, 1, 2] and spec.nchannels == 3:
        return np.ascontiguousarray(pix)
    return np.ascontiguousarray(pix[:, :, idx])


def _write(path: Path, pixels: np.ndarray, spec: oiio.ImageSpec,
           clean_stale: bool = False) -> None:
    """Write ``pixels`` atomically; every error OpenImageIO reports (some writers, e.g.
    PNG's, report a full disk only as an error message, not as a failed call, or only when the
    file is closed) is a PovskyError naming the file, so no empty or partial file is left."""
    with atomic_output(path, clean_stale=clean_stale) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise PovskyError(f"cannot write {path}: {oiio.geterror().strip()}")
        try:
            ok = out.open(str(tmp), spec) and out.write_image(pixels)
            errors = out.geterror().strip()
        finally:
            closed = out.close()
        errors = "\n".join(e for e in (errors, out.geterror().strip()) if e)
        if not (ok and closed) or errors or tmp.stat().st_size == 0:
            _write_failed(path, errors)


def _write_failed(path: Path, errors: str) -> None:
    """Raise the PovskyError for a failed image write of ``path``: a full disk says so."""
    from povsky.atomic import disk_full, full_disk_error

    first = errors.splitlines()[0].strip() if errors else "the file came out empty"
    if disk_full(path) or "could only write" in errors:
        raise full_disk_error(path, first)
    raise PovskyError(f"cannot write {path}: {first}")


def write_exr(
    path: str | os.PathLike,
    rgb: np.ndarray,
    metadata: dict | None = None,
    *,
    half: bool = True,
    compression: str = "zip",
    clean_stale: bool = False,
) -> None:
    """Write linear ``(H, W, 3)`` RGB as OpenEXR (half or float), atomically.

    ``metadata`` values are stored as string attributes (non-strings are ``json``-ish ``str``);
    keys without a namespace get ``povsky:``.  ``clean_stale``: also remove the temp files
    that killed writers of ``path`` left (:func:`povsky.atomic.remove_stale_temps`).
    """
    import json

    a = np.ascontiguousarray(rgb, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"write_exr expects (H, W, 3), got {a.shape}")
    spec = oiio.ImageSpec(a.shape[1], a.shape[0], 3, "half" if half else "float")
    spec.attribute("compression", compression)
    # no write time (OpenImageIO stamps DateTime unless it is set empty): the same pixels
    # give byte-identical files, so bake directories can be compared and cached as files
    spec.attribute("DateTime", "")
    for k, v in (metadata or {}).items():
        key = k if ":" in k else f"povsky:{k}"
        spec.attribute(key, v if isinstance(v, str) else json.dumps(v, default=str))
    _write(Path(path), a, spec, clean_stale)


def write_png(path: str | os.PathLike, rgb8: np.ndarray, clean_stale: bool = False) -> None:
    """Write ``(H, W, 3)`` uint8 sRGB as PNG, atomically (``clean_stale``: see write_exr)."""
    a = np.ascontiguousarray(rgb8)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"write_png expects (H, W, 3) uint8, got {a.shape} {a.dtype}")
    spec = oiio.ImageSpec(a.shape[1], a.shape[0], 3, "uint8")
    spec.attribute("png:compressionLevel", 3)
    _write(Path(path), a, spec, clean_stale)
