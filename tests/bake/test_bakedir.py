"""Bake directory loader on synthetic bakes (random EXRs + a manifest written here)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from synthetic import PAPER_DIRS, make_bake

from povsky.bake.bakedir import load_bake
from povsky.errors import PovskyError


def test_basis_order_is_sky_overcast_lamps(tmp_path):
    # manifest lists lamps first, then overcast, then the sky images backwards
    order = [10, 9, *range(8, -1, -1)]
    bdir, pix = make_bake(tmp_path, order=order)
    bake = load_bake(bdir)
    assert bake.kinds == ["sky"] * 9 + ["overcast", "lamps"]
    assert (bake.width, bake.height, bake.n_images) == (16, 12, 11)
    basis = bake.load_basis()
    assert basis.dtype == np.float32 and basis.shape == (11, 12 * 16 * 3)
    assert basis.flags.c_contiguous
    keys = [im["key"] for im in bake.images]
    assert keys == [f"sky{i:02d}" for i in range(8, -1, -1)] + ["overcast09", "lamps10"]
    for k, key in enumerate(keys):
        assert np.array_equal(basis[k], pix[key].reshape(-1))
    # sky directions follow the manifest's order of the sky images
    assert np.allclose(bake.directions, PAPER_DIRS[::-1])
    assert bake.load_basis() is basis  # loaded once
    assert load_bake(bdir / "manifest.json").n_images == 11


def test_without_overcast_and_lamps(tmp_path):
    bdir, _ = make_bake(tmp_path, n_sky=4, overcast=False, lamps=False)
    bake = load_bake(bdir, verify_pixels=False)
    assert bake.kinds == ["sky"] * 4 and not bake.has_overcast and not bake.has_lamps
    assert bake._basis is None
    assert bake.load_basis().shape == (4, 16 * 12 * 3)


def test_missing_image(tmp_path):
    bdir, _ = make_bake(tmp_path)
    (bdir / "images" / "sky03.exr").unlink()
    with pytest.raises(PovskyError, match="sky03.exr.*missing.*povsky bake"):
        load_bake(bdir)


def test_truncated_image(tmp_path):
    bdir, _ = make_bake(tmp_path, width=64, height=48)
    f = bdir / "images" / "overcast09.exr"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(PovskyError, match="overcast09.exr.*incomplete.*povsky bake"):
        load_bake(bdir)
    # without reading pixels the header is fine; the pixels fail when loaded
    bake = load_bake(bdir, verify_pixels=False)
    with pytest.raises(PovskyError, match="overcast09.exr"):
        bake.load_basis()


def test_garbage_image(tmp_path):
    bdir, _ = make_bake(tmp_path)
    (bdir / "images" / "lamps10.exr").write_text("oops")
    with pytest.raises(PovskyError, match="lamps10.exr.*povsky bake"):
        load_bake(bdir)


def test_mixed_sizes(tmp_path):
    bdir, _ = make_bake(tmp_path, sizes={"sky05": (15, 12)})
    with pytest.raises(PovskyError, match="sky05.exr is 15x12 but .*16x12.*same size"):
        load_bake(bdir)
    other = tmp_path / "b"
    other.mkdir()
    bdir, _ = make_bake(other, sizes={f"sky{i:02d}": (8, 6) for i in range(9)}
                        | {"overcast09": (8, 6), "lamps10": (8, 6)})
    with pytest.raises(PovskyError, match="manifest says 16x12"):
        load_bake(bdir)


@pytest.mark.parametrize("edit,match", [
    (lambda m: m.update(format=2), "format"),
    (lambda m: m.update(images=[]), "no images"),
    (lambda m: m["images"][0].update(kind="sun"), "unknown kind"),
    (lambda m: m["images"][0].update(direction=[0, 0]), "direction"),
    (lambda m: m["images"][0].pop("file"), "file"),
    (lambda m: m["images"].append(dict(m["images"][9])), "more than one 'overcast'"),
])
def test_bad_manifest(tmp_path, edit, match):
    bdir, _ = make_bake(tmp_path)
    m = json.loads((bdir / "manifest.json").read_text())
    edit(m)
    (bdir / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(PovskyError, match=match):
        load_bake(bdir)


def test_not_a_bake(tmp_path):
    with pytest.raises(PovskyError, match="does not exist"):
        load_bake(tmp_path / "nothing.povsky")
    with pytest.raises(PovskyError, match="no manifest.json"):
        load_bake(tmp_path)
    (tmp_path / "manifest.json").write_text("{\n  broken")
    with pytest.raises(PovskyError, match=r"manifest.json:2: invalid JSON"):
        load_bake(tmp_path)


def test_spec_and_weights_from_manifest(tmp_path):
    from povsky.sky import weights
    bdir, _ = make_bake(tmp_path, order=[10, 9, *range(9)])
    bake = load_bake(bdir)
    spec = bake.spec
    assert np.allclose(spec.directions, PAPER_DIRS)
    assert spec.overcast_image and spec.lamps_image
    suns = np.array([[0.3, -0.5, 0.81], [0.0, 0.6, 0.8]])
    suns /= np.linalg.norm(suns, axis=1, keepdims=True)
    w = bake.weights(suns, np.array([1.0, 0.4]), lamps_gain=2.0)
    assert w.shape == (2, 11)
    assert np.allclose(w, weights.image_weights(spec, suns, np.array([1.0, 0.4]), lamps_gain=2.0))
