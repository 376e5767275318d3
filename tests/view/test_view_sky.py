"""``povsky view`` of a bake under any CIE general sky (issue 30): the view API's frame of a
``cie:N`` sky is the one ``povsky still --sky-model cie:N`` composes (no browser: the page's
sum of the served layers, direct sun and exact-sky image), a bake that cannot fit the sky is
extended for it or, with ``--no-render``, refused naming the flag; and the view of a date a
key-time day serves gets the steerable basis it composes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import PLACE, copy_bake
from test_view_server import _get

from povsky import api
from povsky.api.extend import NotRenderedError
from povsky.cli import main
from povsky.images import read_exr
from povsky.view import arrays

pytestmark = pytest.mark.povray

#: A CIE type the 64x48 day bake (b = 0.5: it has its overcast image) fits as it is, and one
#: its sky images fit to 0.067 only (the plan's tolerance is 0.02: 3 sky directions more).
FITS, UNFIT = "cie:3", "cie:15"


def page_composite(url: str, frame: dict) -> np.ndarray:
    """What the page sums for ``frame`` (an ``/api/frame`` answer), linear, (H, W, 3):
    ``sum_k w_k L_k`` over the served layers, the beam colour times the served direct-sun
    image, and the frame's exact seen sky image (``sky_image``) when its sky is its own."""
    w = np.asarray(frame["weights"], dtype=np.float64)
    rows = w if w.ndim == 2 else np.stack([w, w, w])
    img = 0.0
    for k in range(rows.shape[1]):
        layer = arrays.decode(_get(url, f"/data/layer/{k}")[1]).astype(np.float64)
        img = img + rows[:, k] * layer
    colour = np.asarray(frame["colour"], dtype=np.float64)
    if frame["direct"] is not None and np.any(colour != 0):
        img = img + colour * arrays.decode(_get(url, f"/data/direct/{frame['direct']}")[1])
    if frame.get("sky_image"):
        status, raw = _get(url, frame["sky_image"])
        assert status == 200, raw[:200]
        img = img + arrays.decode(raw)
    return img


def relative_rms(a: np.ndarray, ref: np.ndarray) -> float:
    return float(np.linalg.norm(a - ref) / np.linalg.norm(ref))


@pytest.mark.timeout(300)
@pytest.mark.parametrize("colour", ["preetham", "none"])
def test_a_cie_frame_of_the_view_api_is_the_still_of_that_sky(day_bake, tmp_path, colour):
    bake = copy_bake(day_bake, tmp_path / "copy")
    server = api.view(bake, wait=False, render=False, sky_model=FITS, sky_colour=colour,
                      date=PLACE["date"])
    try:
        status, body = _get(server.url, "/api/frame?time=15:00&b=0.5")
        frame = json.loads(body)
        assert status == 200, body[:300]
        assert frame["sky_model"].startswith("CIE 3") and not frame["own_sky"]
        assert not frame["sky_fix"] and frame["sky_image"]  # the shader's sky is the bake's
        page = page_composite(server.url, frame)
        other = json.loads(_get(server.url, "/api/frame?time=15:00&b=0.5&cie=")[1])
        assert other["own_sky"] and "sky_image" not in other
        day = json.loads(_get(server.url, "/api/day?b=0.5")[1])
        assert day["served"] and day["sky_model"].startswith("CIE 3")
    finally:
        server.close()
    out = tmp_path / "still.exr"
    still = api.still(bake, time="15:00", cloudiness=0.5, sky_model=FITS, sky_colour=colour,
                      output=out, render=False, **PLACE)
    assert still["weights"]  # composed from the bake's images, nothing rendered
    err = relative_rms(page, read_exr(out).astype(np.float64))
    print(f"{FITS} {colour}: view API vs still relative RMS {err:.2e}")
    assert err <= 1e-3
    # the bake's own sky through the same sum differs from the CIE 3 still: the test sees it
    own = api.still(bake, time="15:00", cloudiness=0.5, sky_colour=colour,
                    output=tmp_path / "own.exr", render=False, **PLACE)
    assert own and relative_rms(read_exr(tmp_path / "own.exr").astype(np.float64),
                                read_exr(out).astype(np.float64)) > 1e-2


def test_a_cie_frame_query_is_checked(day_bake):
    server = api.view(day_bake, wait=False, render=False, date=PLACE["date"])
    try:
        for bad in ("16", "0", "cie:x", "blue"):
            status, body = _get(server.url, f"/api/frame?time=15:00&cie={bad}")
            assert status == 400 and "cie=" in json.loads(body)["error"], bad
    finally:
        server.close()


def test_no_render_refuses_a_cie_sky_the_bake_cannot_fit_naming_the_flag(day_bake, tmp_path):
    bake = copy_bake(day_bake, tmp_path / "copy")
    with pytest.raises(NotRenderedError) as err:
        api.view(bake, wait=False, render=False, sky_model=UNFIT, date=PLACE["date"])
    assert "render=False" in str(err.value) and "CIE 15" in str(err.value)
    result = CliRunner().invoke(main, ["view", str(bake), "--sky-model", UNFIT, "--no-render",
                                       "--date", PLACE["date"], "--lat", str(PLACE["lat"]),
                                       "--lon", str(PLACE["lon"]), "--tz", PLACE["tz"]])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "--no-render" in lines[0] and "CIE 15" in lines[0], lines
    assert "Traceback" not in result.output


@pytest.mark.timeout(600)
def test_a_cie_sky_the_bake_cannot_fit_is_rendered_into_it_first(day_bake, tmp_path):
    bake = copy_bake(day_bake, tmp_path / "copy")
    before = len(json.loads((bake / "manifest.json").read_text())["images"])
    events = []
    server = api.view(bake, wait=False, sky_model=UNFIT, date=PLACE["date"],
                      progress=events.append)
    try:
        after = len(json.loads((bake / "manifest.json").read_text())["images"])
        assert after > before  # its sky directions, rendered into the same bake
        day = json.loads(_get(server.url, "/api/day?b=0.5")[1])
        assert day["served"] and day["sky_model"].startswith("CIE 15")
        assert len(json.loads(_get(server.url, "/api/info")[1])["layers"]) > before
    finally:
        server.close()
    said = [e.message for e in events if getattr(e, "message", None)]
    print(said[:2])
    assert said and "rendering" in said[0], said[:3]  # one line first


@pytest.mark.timeout(600)
@pytest.mark.parametrize("sky", ["3", "12"])  # an overcast CIE type; the bake's own (CIE 12)
def test_the_page_composes_the_still_of_a_cie_sky(day_bake, browser, tmp_path, sky):
    """In a browser: the page's sky select at CIE N composes ``povsky still --sky-model
    cie:N`` within 2/255 (the frame's own exact seen sky from the server)."""
    from PIL import Image
    from test_view_browser import _open, _show

    bake = copy_bake(day_bake, tmp_path / "copy")
    server = api.view(bake, wait=False, render=False, date=PLACE["date"])
    try:
        _open(browser, server.url)
        shown = _show(browser, "15:00", b=0.5, cie=sky)
    finally:
        server.close()
    pngs = {}
    for name, model in (("cie", f"cie:{sky}"), ("own", None)):
        out = tmp_path / f"{name}.png"
        api.still(bake, time="15:00", cloudiness=0.5, output=out, render=False,
                  **({} if model is None else {"sky_model": model}), **PLACE)
        pngs[name] = np.asarray(Image.open(out).convert("RGB")).astype(int)
    diff = np.abs(shown.astype(int) - pngs["cie"])
    print(f"page vs still --sky-model cie:{sky}: max {diff.max()}/255, mean {diff.mean():.3f}")
    assert diff.max() <= 2 and pngs["cie"].mean() > 10
    if sky != "12":  # another sky is another image: the comparison tells them apart
        assert np.abs(pngs["own"] - pngs["cie"]).max() > 2
