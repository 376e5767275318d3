"""Real scenes as they are: constructs that broke the rewrite or the composite, each baked.

Real povray, tiny renders.  Each scene is baked (the paper's complete basis, order 1) and its
composite for one sun compared with a direct render of the same polynomial sky
(``povsky render --sky poly``): the layers must add up to the scene (relative RMS <= 1e-3),
with the fog's and media's glow counted once, and the rewritten copies must parse wherever
the original does (layered textures, legacy ``#version``s, version switches).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from povsky.bake.bakedir import load_bake
from povsky.bake.baker import render_light
from povsky.bake.context import BakeOptions
from povsky.bake.direct import direct_sky_light
from povsky.bake.execute import bake
from povsky.compose.outputs import still
from povsky.daylight.frames import compass_to_math
from povsky.images import read_exr
from povsky.pov.quality import get_quality

pytestmark = pytest.mark.povray
SUN = (200.0, 35.0)

HEAD = """#version 3.7;
global_settings { assumed_gamma 1 }
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 0.8 }
plane { y, 0 pigment { checker rgb 0.7 rgb 0.3 } }
"""

SCENES = {
    # the last texture of a layered texture in a #declare: a directive there broke the parser
    "layered": HEAD + """#declare T =
  texture { pigment { rgb <0.8, 0.6, 0.4> } finish { diffuse 0.6 } }
  texture { pigment { rgbt <1, 0, 0, 0.6> } finish { diffuse 0.3 emission 0.2 } }
sphere { <0, 0.6, 0>, 0.6 texture { T } }
""",
    # legacy scene: ambient glows under radiosity, emission is not what it uses
    "legacy": """#version 3.6;
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
light_source { <2, 4, -3> color rgb 0.8 }
plane { y, 0 pigment { rgb 0.6 } finish { ambient 0.2 } }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } finish { ambient 0.5 diffuse 0.5 } }
""",
    # a file that switches #version several times, with finishes under each
    "switches": """#version 3.5;
camera { location <0, 1, -4> look_at <0, 0.5, 0> }
plane { y, 0 pigment { rgb 0.6 } finish { ambient 0.3 } }
#version 3.7;
sphere { <-0.8, 0.5, 0>, 0.5 pigment { rgb 1 } finish { emission 0.4 diffuse 0.5 } }
#version 3.6;
sphere { <0.8, 0.5, 0>, 0.5 pigment { rgb 1 } finish { ambient 0.4 diffuse 0.5 } }
""",
    "fog": HEAD + """fog { distance 5 color rgb <0.6, 0.6, 0.7> }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    "ground_fog": HEAD + """fog { fog_type 2 distance 3 color rgb <0.7, 0.7, 0.8>
      fog_offset 0.3 fog_alt 0.4 turbulence 0.2 up y }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    "fog_declared": HEAD + """#declare F = fog { distance 4 color rgb <0.5, 0.6, 0.7> }
fog { F }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    # POV-Ray's own interior/fog_f.pov and fog_ft.pov colours: filter, filter and transmit
    "fog_filter": HEAD + """fog { distance 5 colour rgbft <0.3, 0.5, 0.2, 1.0, 0.0> }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    "fog_filter_transmit": HEAD + """fog { distance 5 colour rgbft <0.3, 0.5, 0.2, 1.0, 0.1> }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    "ground_fog_transmit": HEAD + """fog { fog_type 2 distance 1.5 color rgbt <0.7, 0.7, 0.7, 0.25>
      fog_offset 0.2 fog_alt 0.5 up y }
fog { distance 8 color rgb <0.2, 0.3, 0.5> }
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
    "media": HEAD + """sphere { <0, 0.6, 0>, 0.6 pigment { rgbt 1 } hollow
  interior { media { emission <0.4, 0.2, 0.1> absorption 0.5 } } }
""",
    "scattering": HEAD + """sphere { <0, 0.6, 0>, 0.6 pigment { rgbt 1 } hollow
  interior { media { scattering { 1, 0.6 } emission 0.1 } } }
""",
    # an image map from the scene's folder
    "image_map": HEAD.replace("checker rgb 0.7 rgb 0.3",
                              'image_map { ppm "tex.ppm" } rotate x*90 scale 2') + """
sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }
""",
}


def _errors(folder: Path, name: str) -> dict[bool, float]:
    """Relative RMS of the composite against a direct render, without and with the lamps."""
    folder.mkdir(parents=True)
    (folder / "tex.ppm").write_text("P3\n2 2\n255\n255 0 0 0 255 0 0 0 255 255 255 255\n")
    scene = folder / "scene.pov"
    scene.write_text(SCENES[name])
    options = BakeOptions(size=(32, 24), quality=get_quality("draft"), order=1,
                          out=folder / "bake", quiet=True)
    bake(scene, options)
    baked = load_bake(folder / "bake")
    errors = {}
    for lamps in (False, True):
        out = folder / f"c{int(lamps)}.exr"
        still(baked, compass_to_math(*SUN), 1.0, out_path=out, with_sun=False,
              exact_sky=False, lamps_gain=1.0 if lamps else 0.0)
        path, _ = render_light(scene, options, direct_sky_light(options, "poly", SUN, 1.0,
                                                                lamps=lamps))
        composite, direct = read_exr(out), read_exr(path)
        assert np.linalg.norm(direct) > 0
        errors[lamps] = float(np.linalg.norm(composite - direct) / np.linalg.norm(direct))
    return errors


@pytest.mark.parametrize("name", sorted(SCENES))
def test_the_layers_add_up_to_the_scene(tmp_path, name):
    errors = _errors(tmp_path / name, name)
    assert max(errors.values()) <= 1e-3, errors


def test_fog_and_media_make_a_constant_layer_and_glow_once(tmp_path):
    folder = tmp_path / "fog"
    folder.mkdir()
    (folder / "scene.pov").write_text(SCENES["fog"])
    options = BakeOptions(size=(32, 24), quality=get_quality("draft"), order=1,
                          out=folder / "bake", quiet=True)
    result = bake(folder / "scene.pov", options)
    assert "constant" in result.manifest
    baked = load_bake(folder / "bake")
    constant = baked.load_constant()
    assert constant is not None and constant.mean() > 0.05  # the fog's glow
    sky = baked.load_basis()
    # no basis image holds the glow: with the sky black they would be black
    assert all(float(np.min(row)) >= 0 for row in sky)
    no_fog = tmp_path / "plain"
    no_fog.mkdir()
    (no_fog / "scene.pov").write_text(HEAD)
    plain = bake(no_fog / "scene.pov", BakeOptions(size=(16, 12), quality=get_quality("draft"),
                                                   order=1, out=no_fog / "bake", quiet=True))
    assert "constant" not in plain.manifest  # left out where the scene does not need it


def test_a_fog_whose_filter_is_not_a_literal_is_refused_naming_it(tmp_path):
    from povsky.errors import PovskyError

    scene = tmp_path / "scene.pov"
    scene.write_text(HEAD + "#declare C = rgb <0.6, 0.6, 0.7>; #declare F = 0.5;\n"
                     "fog { distance 5 color C filter F }\n")
    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    with pytest.raises(PovskyError, match=r"scene.pov:7: fog whose colour is not a literal"):
        bake(scene, options)
    assert not (tmp_path / "bake" / "images").exists()  # stopped before any render


def test_a_scene_that_reads_frame_number_is_never_batched(tmp_path):
    """Batches render several lights as frames of one animation; a scene that reads
    frame_number would render differently there than alone, so it gets no batches."""
    scene = tmp_path / "scene.pov"
    scene.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
                     "camera { location <0, 1, -4> look_at <0, 1, 0> }\n"
                     "sphere { <0, 1, 0>, 0.5 pigment { rgb 1 } }\n"
                     "#if (frame_number != 0) plane { y, 0 pigment { rgb 1 } } #end\n")
    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    bake(scene, options)
    assert not list((tmp_path / "bake" / "logs").glob("batch_*"))
    basis = load_bake(tmp_path / "bake").load_basis().reshape(-1, 12, 16, 3)
    assert basis.max() > 0 and float(np.abs(basis[:, 8:]).max()) == 0.0  # no plane below


@pytest.mark.parametrize("dome", [
    "sphere { 0, 10000 hollow pigment { gradient y color_map { [0 rgb 1] [1 rgb <0.2, 0.4, 1>] } }"
    " finish { emission 1 diffuse 0 } no_shadow }",
    "sphere { 0, 1 scale 5000 hollow texture { pigment { rgb <0.5, 0.6, 1> }"
    " finish { ambient 1 diffuse 0 } } no_shadow }",
])
def test_a_sky_dome_is_replaced_by_povskys_sky(tmp_path, dome):
    """A dome around the scene would hide povsky's sky (every basis image black behind it):
    it is cut from the copies, and the composite follows the sun."""
    scene = tmp_path / "scene.pov"
    scene.write_text(HEAD + "sphere { <0, 0.6, 0>, 0.6 pigment { rgb 1 } }\n" + dome + "\n")
    options = BakeOptions(size=(32, 24), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    bake(scene, options)
    baked = load_bake(tmp_path / "bake")
    east, west = tmp_path / "e.exr", tmp_path / "w.exr"
    for path, az in ((east, 90.0), (west, 270.0)):
        still(baked, compass_to_math(az, 30.0), 1.0, out_path=path, with_sun=False,
              exact_sky=False, lamps_gain=0.0)
    a, b = read_exr(east), read_exr(west)
    assert np.linalg.norm(a - b) / np.linalg.norm(b) > 0.05  # the sky reaches the scene


def test_light_from_nothing_stops_naming_the_texture(tmp_path):
    """transmit outside 0..1 (POV-Ray's own transmitfx.pov does it on purpose) blows radiosity
    up to non-finite pixels: the bake stops at the first (probe) render, naming the line."""
    from povsky.errors import PovskyError

    scene = tmp_path / "scene.pov"
    scene.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
                     "camera { location <0,1,-3> look_at <0,0.5,0> }\n"
                     "plane { y, 0 pigment { rgb 0.8 } }\n"
                     "sphere { <0,0.5,0>, 0.5 pigment { rgb 0.5 transmit 1000 } }\n"
                     "box { <-2,0,1>, <2,2,1.2> pigment { rgb 0.5 transmit -1 } }\n")
    options = BakeOptions(size=(16, 12), quality=get_quality("draft"), order=1,
                          out=tmp_path / "bake", quiet=True)
    with pytest.raises(PovskyError, match=r"scene.pov:5: transmit 1000: POV-Ray rendered "
                                          r"non-finite pixels.*scene.pov:6: transmit -1"):
        bake(scene, options)
