"""``povsky weights`` on a key-time bake (:mod:`povsky.compose.keyweights`): the table's numbers
and files, put together as its ``formula`` says (the documented bilinear tile blend done here
with ``np.interp``, not the compositor's code), reproduce ``povsky still --exr``; the JSON
round-trips; the CLI prints it for people, as JSON and as CSV; a frame the bake cannot compose
as it is says why.

One tiny real bake per colour model (interior, 48x36 draft, June, a frame every two hours),
module-scoped, and one of a scene with a lamp."""

from __future__ import annotations

import csv
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky import api
from povsky.api import settings as _s
from povsky.bake.tileweights import tile_axes, tile_index, weight_maps
from povsky.cli import main
from povsky.compose.keybake import load_keytime_bake
from povsky.compose.keytimes import KeyTimeComposer
from povsky.compose.keyweights import _tiles, keytime_weights_table
from povsky.errors import ParameterError
from povsky.images import read_exr

REPO = Path(__file__).resolve().parents[1]
PLACE = {"lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
CLI_PLACE = ["--lat", "39.95", "--lon", "-75.19", "--tz", "America/New_York"]
JUNE, DECEMBER = "2026-06-21", "2026-12-21"
TINY = {"size": "48x36", "quality": "draft"}
#: the day's frames 06:00 .. 20:00; these are no key (their weights are interpolated)
TIMES = ("08:00", "14:00", "18:00")


@pytest.fixture(scope="module")
def bakes(tmp_path_factory):
    root = tmp_path_factory.mktemp("keyweights")
    shutil.copy(REPO / "scenes" / "interior.pov", root / "interior.pov")
    out = {"root": root}
    for colour in ("none", "preetham"):
        out[colour] = api.bake(root / "interior.pov", step=120, basis="keytimes", date=JUNE,
                               out=str(root / colour), sky_colour=colour, **PLACE,
                               **TINY).directory
    return out


def _table(bake: Path, colour: str, date: str = JUNE, **kw) -> dict:
    return api.weights(bake, date=date, step=120, sky_colour=colour, **PLACE, **kw)


def _blend(values: np.ndarray, centres: list[float], n: int) -> np.ndarray:
    """(n, ...) ``values`` (T, ...) at each pixel along an axis: linear between the tile
    centres, clamped at the ends (the table's documented blend)."""
    flat = values.reshape(values.shape[0], -1)
    out = np.stack([np.interp(np.arange(n), centres, flat[:, j]) for j in range(flat.shape[1])],
                   axis=-1)
    return out.reshape(n, *values.shape[1:])


def _weights_per_pixel(day: dict, key_weights) -> np.ndarray:
    """(H, W, K, 3) per-pixel weights from a frame's rows x cols x K (x 3) tile weights."""
    width, height = day["size"]
    w = np.asarray(key_weights, dtype=float)
    if w.ndim == 3:
        w = np.repeat(w[..., None], 3, axis=-1)
    cx = [c[0] for c in day["tile_centres"][0]]
    cy = [row[0][1] for row in day["tile_centres"]]
    along_y = _blend(w, cy, height)  # (H, cols, K, 3)
    return np.moveaxis(_blend(np.moveaxis(along_y, 1, 0), cx, width), 0, 1)


def _from_table(table: dict, bake: Path, i: int) -> np.ndarray:
    """Frame ``i`` (H, W, 3) in kcd/m^2 from the table and the image files it names."""
    f = table["frames"][i]
    day = next(d for d in table["key_days"] if d["day"] == f["day"])
    img = {}

    def read(name):
        if name not in img:
            img[name] = read_exr(bake / name).astype(np.float64)
        return img[name]

    maps = _weights_per_pixel(day, f["key_weights"])
    out = np.zeros_like(read(day["keys"][0]["total_file"]))
    for k, key in enumerate(day["keys"]):
        bounced = read(key["total_file"]) - np.asarray(key["beam_rgb"]) * read(key["direct_file"])
        out += maps[:, :, k] * bounced
    out *= f["b"]
    if f["overcast_weight"]:
        out += f["overcast_weight"] * read(day["overcast_file"])
    if f["direct_file"] is not None:
        out += np.asarray(f["beam_rgb"]) * read(f["direct_file"])
    if day["lamps_file"] is not None:
        out += f["lamps_gain"] * read(day["lamps_file"])
    return out


def _still(bake: Path, tmp: Path, time: str, colour: str, **kw) -> np.ndarray:
    """``still --exr`` at ``time``, in kcd/m^2 (the EXR holds cd/m^2)."""
    name = f"{time[:2]}-{'exact' if kw.get('exact_sky', True) else 'plain'}"
    api.still(bake, output=tmp / f"{name}.png", exr=tmp / f"{name}.exr", time=time,
              date=JUNE, sky_colour=colour, **PLACE, **kw)
    return read_exr(tmp / f"{name}.exr").astype(np.float64) / 1000.0


def _relative(got: np.ndarray, want: np.ndarray) -> float:
    return float(np.linalg.norm(got - want) / np.linalg.norm(want))


@pytest.mark.povray
@pytest.mark.timeout(300)
@pytest.mark.parametrize("colour", ["none", "preetham"])
def test_the_tables_weights_reproduce_the_still(bakes, tmp_path, colour):
    bake = bakes[colour]
    table = json.loads(json.dumps(_table(bake, colour)))  # as a reader of the JSON has it
    times = [f["time"][11:16] for f in table["frames"]]
    assert all(f["served"] for f in table["frames"]) and len(table["key_days"]) == 1
    sky = KeyTimeComposer(bake).index  # the pixels that see the sky
    for time in TIMES:
        i = times.index(time)
        mine = _from_table(table, bake, i)
        plain = _still(bake, tmp_path, time, colour, exact_sky=False)
        error = _relative(mine, plain)
        print(f"{colour} {time}: {error:.2e} relative RMS vs still --exr (no exact sky)")
        assert error <= 1e-3, (time, error)
        # with the exact seen sky: the same everywhere but the pixels that see the sky
        exact = _still(bake, tmp_path, time, colour)
        keep = np.ones(mine.shape[0] * mine.shape[1], dtype=bool)
        keep[sky] = False
        keep = keep.reshape(mine.shape[:2])
        assert sky.size and not np.allclose(exact[~keep], plain[~keep])
        assert _relative(mine[keep], exact[keep]) <= 1e-3


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_a_cloudy_frame_adds_the_overcast_image_at_its_weight(bakes, tmp_path):
    bake = tmp_path / "bake"
    shutil.copytree(bakes["none"], bake)
    # the first cloudy still renders the overcast image into the bake
    truth = _still(bake, tmp_path, "14:00", "none", exact_sky=False, cloudiness=0.5)
    table = _table(bake, "none", cloudiness=0.5)
    i = [f["time"][11:16] for f in table["frames"]].index("14:00")
    frame = table["frames"][i]
    assert frame["served"] and frame["b"] == 0.5 and frame["overcast_weight"] > 0
    assert table["key_days"][0]["overcast_file"] is not None
    error = _relative(_from_table(table, bake, i), truth)
    print(f"b = 0.5, 14:00: {error:.2e} relative RMS vs still --exr")
    assert error <= 1e-3


@pytest.fixture(scope="module")
def lamp_bake(tmp_path_factory):
    """A key-time bake of a scene with a lamp (tests/scenes/basic/room.pov): a lamps layer."""
    root = tmp_path_factory.mktemp("keyweights-lamp")
    shutil.copy(REPO / "tests" / "scenes" / "basic" / "room.pov", root / "room.pov")
    return api.bake(root / "room.pov", step=120, basis="keytimes", date=JUNE,
                    out=str(root / "bake"), sky_colour="none", **PLACE, **TINY).directory


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_lamps_layer_adds_at_its_gain(lamp_bake, tmp_path):
    table = _table(lamp_bake, "none", lamps_gain=2.5)
    assert table["key_days"][0]["lamps_file"] is not None
    i = [f["time"][11:16] for f in table["frames"]].index("14:00")
    assert table["frames"][i]["lamps_gain"] == 2.5
    truth = _still(lamp_bake, tmp_path, "14:00", "none", exact_sky=False, lamps_gain=2.5)
    error = _relative(_from_table(table, lamp_bake, i), truth)
    print(f"lamps x 2.5, 14:00: {error:.2e} relative RMS vs still --exr")
    assert error <= 1e-3
    unlit = _from_table(_table(lamp_bake, "none", lamps_gain=0.0), lamp_bake, i)
    assert _relative(unlit, truth) > 1e-2  # the lamps count


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_frames_the_bake_cannot_compose_say_why_per_frame(bakes):
    bake = bakes["none"]
    loaded = load_keytime_bake(bake)
    december = _s.day_timeline(date=DECEMBER, step=120, **PLACE)
    table = keytime_weights_table(loaded, december, sky_colour="none")
    assert len(table["frames"]) == len(december) > 0
    for f in table["frames"]:
        assert not f["served"] and f["key_weights"] is None and f["day"] is None
        assert "off the key times' path" in f["note"] and "--basis" in f["note"]
    hourly = _s.day_timeline(date=JUNE, step=60, **PLACE)
    table = keytime_weights_table(loaded, hourly, sky_colour="none")
    for f in table["frames"]:
        baked = int(f["time"][11:13]) % 2 == 0  # the bake's frames: every two hours
        assert f["served"] == baked and f["key_weights"] is not None
        assert (f["direct_file"] is not None) == baked
        assert baked or "no direct-sun image" in f["note"]
    with pytest.raises(ParameterError) as info:
        keytime_weights_table(loaded, hourly, sky_colour="preetham")
    assert info.value.parameter == "sky_colour"


@pytest.mark.povray
@pytest.mark.timeout(300)
@pytest.mark.parametrize("colour", ["none", "preetham"])
def test_the_cli_prints_the_table_as_text_json_and_csv(bakes, colour):
    bake = bakes[colour]
    args = ["weights", str(bake), "--date", JUNE, "--step", "120", *CLI_PLACE,
            "--sky-colour", colour]
    runner = CliRunner()
    text = runner.invoke(main, args)
    assert text.exit_code == 0, text.output
    lines = text.output.strip().splitlines()
    table = _table(bake, colour)
    n_frames, day = len(table["frames"]), table["key_days"][0]
    n_keys = len(day["keys"])
    assert lines[0].startswith("key-time day 1 (2026-06-21)") and len(lines) == 1 + n_frames
    assert all(f" k{n_keys - 1} " in line for line in lines[1:])
    as_json = runner.invoke(main, [*args, "--json"])
    assert as_json.exit_code == 0 and json.loads(as_json.output) == table
    as_csv = runner.invoke(main, [*args, "--csv"])
    assert as_csv.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(as_csv.output)))
    rows_, cols_ = day["tiles"]
    assert len(rows) == n_frames * rows_ * cols_ * n_keys
    one = next(r for r in rows if r["time"] == table["frames"][3]["time"] and r["tile_row"] == "1"
               and r["tile_col"] == "2" and r["key"] == "1")
    want = table["frames"][3]["key_weights"][1][2][1]
    got = ([float(one[f"weight_{c}"]) for c in "rgb"] if colour != "none"
           else float(one["weight"]))
    assert got == want
    assert [int(v) for v in (one["x0"], one["y0"], one["x1"], one["y1"])] == \
        day["tile_rects"][1][2]


@pytest.mark.povray
@pytest.mark.timeout(300)
def test_the_cli_names_the_sky_colour_of_a_grey_bake(bakes):
    result = CliRunner().invoke(main, ["weights", str(bakes["none"]), "--date", JUNE,
                                       *CLI_PLACE])
    assert result.exit_code != 0 and "Traceback" not in result.output
    assert "--sky-colour none" in result.output and len(result.output.strip().splitlines()) == 1


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.integers(1, 30), st.integers(1, 9), st.integers(1, 7),
       st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_the_documented_tiles_and_blend_are_the_compositors(width, height, nx, ny, keys, seed):
    """The table's tile rectangles are the tiles the weights were fitted on, and its
    documented blend (linear between the tile centres, clamped) is the compositor's."""
    nx, ny = min(nx, width), min(ny, height)
    rects, centres = _tiles(width, height, (nx, ny))
    tid = tile_index(width, height, (nx, ny)).reshape(height, width)
    for r in range(ny):
        for c in range(nx):
            x0, y0, x1, y1 = rects[r][c]
            assert np.all(tid[y0:y1, x0:x1] == c + nx * r)
            assert np.count_nonzero(tid == c + nx * r) == (x1 - x0) * (y1 - y0)
    w = np.random.default_rng(seed).uniform(0, 2, (keys, ny, nx))
    want = weight_maps(w, tile_axes(width, height, (nx, ny))).reshape(keys, height, width)
    day = {"size": [width, height], "tile_centres": centres}
    got = _weights_per_pixel(day, np.moveaxis(w, 0, -1))[..., 0]  # (H, W, K)
    assert np.allclose(np.moveaxis(got, -1, 0), want, rtol=0, atol=1e-9)
