"""EXR/PNG I/O: round trips, metadata, truncated and missing files, atomic writes."""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio  # noqa: N813
import pytest

from povsky.errors import PovskyError
from povsky.images import atomic_output, read_exr, read_exr_header, write_exr, write_png


def _rgb(h=24, w=32, seed=0):
    return np.random.default_rng(seed).uniform(0, 4, size=(h, w, 3)).astype(np.float32)


def test_exr_round_trip_half_and_float_with_metadata(tmp_path):
    a = _rgb()
    write_exr(tmp_path / "h.exr", a, {"time": "2026-06-21T12:00:00-04:00", "b": 0.5,
                                      "weights": [1.0, -0.25]})
    write_exr(tmp_path / "f.exr", a, half=False)
    h = read_exr(tmp_path / "h.exr")
    f = read_exr(tmp_path / "f.exr")
    assert h.dtype == np.float32 and h.shape == (24, 32, 3) and h.flags.c_contiguous
    assert np.allclose(h, a, rtol=1e-3, atol=1e-3) and not np.array_equal(h, a)
    assert np.array_equal(f, a)
    hdr = read_exr_header(tmp_path / "h.exr")
    assert (hdr.width, hdr.height, hdr.nchannels) == (32, 24, 3)
    assert hdr.metadata["povsky:time"] == "2026-06-21T12:00:00-04:00"
    assert hdr.metadata["povsky:b"] == "0.5"
    assert hdr.metadata["povsky:weights"] == "[1.0, -0.25]"


def test_png_round_trip(tmp_path):
    a = (np.random.default_rng(1).uniform(0, 255, (10, 14, 3))).astype(np.uint8)
    write_png(tmp_path / "a.png", a)
    back = read_exr(tmp_path / "a.png")  # OpenImageIO reads any format; uint8 -> [0, 1]
    assert np.array_equal(np.round(back * 255).astype(np.uint8), a)
    with pytest.raises(ValueError):
        write_png(tmp_path / "b.png", a.astype(np.float32))


def test_rgba_and_grey_exr(tmp_path):
    rgba = np.random.default_rng(2).uniform(size=(6, 5, 4)).astype(np.float32)
    spec = oiio.ImageSpec(5, 6, 4, "float")
    out = oiio.ImageOutput.create(str(tmp_path / "a.exr"))
    out.open(str(tmp_path / "a.exr"), spec)
    out.write_image(rgba)
    out.close()
    assert np.array_equal(read_exr(tmp_path / "a.exr"), rgba[:, :, :3])
    grey = rgba[:, :, :1].copy()
    spec = oiio.ImageSpec(5, 6, 1, "float")
    out = oiio.ImageOutput.create(str(tmp_path / "g.exr"))
    out.open(str(tmp_path / "g.exr"), spec)
    out.write_image(grey)
    out.close()
    assert np.array_equal(read_exr(tmp_path / "g.exr"), np.repeat(grey, 3, axis=2))


def test_truncated_exr_is_a_clear_error(tmp_path):
    good = tmp_path / "good.exr"
    write_exr(good, _rgb(64, 64))
    data = good.read_bytes()
    for cut, words in ((len(data) // 2, "incomplete or corrupt"), (len(data) - 20,
                       "incomplete or corrupt"), (100, "not a readable image")):
        bad = tmp_path / f"cut{cut}.exr"
        bad.write_bytes(data[:cut])
        with pytest.raises(PovskyError, match=words) as err:
            read_exr(bad)
        assert str(bad) in str(err.value)


def test_missing_and_garbage_files(tmp_path):
    with pytest.raises(PovskyError, match="does not exist"):
        read_exr(tmp_path / "nope.exr")
    (tmp_path / "junk.exr").write_text("not an image")
    with pytest.raises(PovskyError, match="not a readable image"):
        read_exr(tmp_path / "junk.exr")
    with pytest.raises(PovskyError, match="not a file"):
        read_exr(tmp_path)


def test_unwritable_output(tmp_path):
    with pytest.raises(PovskyError, match="does not exist"):
        write_png(tmp_path / "missing" / "a.png", np.zeros((2, 2, 3), np.uint8))
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(PovskyError, match="cannot write"):
        write_exr(blocker / "a.exr", _rgb(2, 2))


def test_writes_are_atomic(tmp_path):
    dest = tmp_path / "a.exr"
    write_exr(dest, _rgb(4, 4, seed=3))
    before = dest.read_bytes()
    with pytest.raises(RuntimeError), atomic_output(dest) as tmp:
        assert tmp.parent == dest.parent and tmp.suffix == ".exr" and tmp != dest
        tmp.write_bytes(b"partial")
        raise RuntimeError("writer died")
    assert dest.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.exr"]  # no temp left over
    write_exr(dest, _rgb(4, 4, seed=4))
    assert dest.read_bytes() != before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.exr"]
    assert (dest.stat().st_mode & 0o777) != 0o600  # not mkstemp's private mode


def test_same_pixels_give_byte_identical_exr_files(tmp_path):
    """No write time in the header: bake directories compare and cache as files."""
    import time

    pixels = np.random.default_rng(1).random((6, 8, 3), dtype=np.float32)
    write_exr(tmp_path / "a.exr", pixels, {"key": "k"}, half=False)
    time.sleep(1.05)  # the header's DateTime has a resolution of one second
    write_exr(tmp_path / "b.exr", pixels, {"key": "k"}, half=False)
    assert (tmp_path / "a.exr").read_bytes() == (tmp_path / "b.exr").read_bytes()
    assert "DateTime" not in read_exr_header(tmp_path / "a.exr").metadata
