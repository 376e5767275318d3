"""The sensor cameras (povsky.pov.sensorcam) against POV-Ray 3.7 itself: every sensor's row,
every ray's direction, the row offset, and the sun probe's cos(theta) * visibility."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from povsky.images import read_exr
from povsky.pov.sensorcam import (
    hemisphere_camera_sdl,
    hemisphere_size,
    probe_camera_sdl,
    probe_layout,
    probe_values,
    sensor_rows,
)
from povsky.sensors.rays import cosine_directions, hemisphere_rays

pytestmark = [pytest.mark.povray, pytest.mark.timeout(120)]

#: radiance 1 above the horizon (y > 0), 0 below, as povsky's sky layers
SKY = ("sky_sphere { pigment { function { select(y, 0, 0, 0.75) } color_map { [0 rgb 0] "
       "[0.5 rgb 1] [1 rgb 1] } } emission rgb 1 }\n")


def render(tmp: Path, body: str, size: tuple[int, int], name: str = "s") -> np.ndarray:
    pov = tmp / f"{name}.pov"
    pov.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1 ambient_light 0 }\n" + body)
    out = tmp / f"{name}.exr"
    subprocess.run(["povray", f"+I{pov.name}", f"+O{out.name}", f"+W{size[0]}",
                    f"+H{size[1]}", "-D", "+FE", "+WT1", "-A", "-GA"], cwd=tmp, check=True,
                   capture_output=True, timeout=100)
    return read_exr(out)


def test_cosine_directions_are_unit_upper_and_cosine_weighted():
    d = cosine_directions(4096)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.all(d[:, 2] > 0)
    # E[cos] under the density cos/pi is 2/3; the set's mean within 1e-3
    assert abs(d[:, 2].mean() - 2 / 3) < 1e-3


def test_every_row_is_its_sensor_and_every_ray_its_direction(tmp_path):
    """Tilted sensors under a sky of 1 above the horizon: pixel (i, j) is 1 exactly when ray j
    of sensor i points above the horizon -- no row or column is another sensor's (POV-Ray's
    row offset is undone), and the row means give the tilted plane's sky view pi (1 + cos a)/2."""
    s, n_rays = 12, 1024
    a = np.radians(np.arange(s) * 180 / (s - 1))
    normals = np.stack([np.sin(a), np.cos(a), 0 * a], axis=1)
    points = np.stack([np.arange(s, dtype=float), np.zeros(s), np.zeros(s)], axis=1)
    img = render(tmp_path, SKY + hemisphere_camera_sdl(points, normals, n_rays),
                 hemisphere_size(s, n_rays))
    rows = sensor_rows(img)[..., 0]
    expected = (hemisphere_rays(normals, n_rays)[..., 1] > 0).astype(float)
    assert rows.shape == (s, n_rays)
    assert np.array_equal(rows, expected)
    assert np.allclose(np.pi * rows.mean(axis=1), np.pi * (1 + np.cos(a)) / 2, atol=0.01)


def test_without_the_extra_row_the_last_sensor_is_lost(tmp_path):
    """The measured POV-Ray behaviour the extra row is for: an image of exactly sensors x rays
    shows sensor 0 twice and never the last one."""
    normals = np.array([[0, 1, 0], [0, -1, 0], [0, 1, 0]], dtype=float)
    img = render(tmp_path, SKY + hemisphere_camera_sdl(np.zeros((3, 3)), normals, 64), (64, 3))
    e = np.pi * img[..., 0].mean(axis=1)
    assert np.allclose(e, [np.pi, np.pi, 0.0])


def test_probe_reads_cos_theta_times_visibility(tmp_path):
    """A unit parallel sun at 30 degrees elevation from the south (-z): an open upward sensor
    reads sin 30 = 0.5, a vertical one facing the sun cos 30, one facing away 0, one under a
    box 0, one under a clear pane of filter 0.6 reads 0.6 x 0.5."""
    sun = np.array([0.0, 0.5, -np.sqrt(3) / 2])
    points = np.array([[0, 0, 0], [3, 0, 0], [6, 0, 0], [9, 0, 0], [12, 0, 0]], dtype=float)
    normals = np.array([[0, 1, 0], [0, 0, -1], [0, 0, 1], [0, 1, 0], [0, 1, 0]], dtype=float)
    scene = (f"light_source {{ <{sun[0]}, {sun[1]}, {sun[2]}> * 1e5 rgb 1 parallel "
             "point_at 0 }\n"
             "box { <8, 1, -3>, <10, 1.2, 1> pigment { rgb 0.5 } }\n"
             "box { <11, 1, -3>, <13, 1.01, 1> pigment { rgbf <1, 1, 1, 0.6> } "
             "finish { ambient 0 diffuse 0 } }\n")
    width, height = probe_layout(len(points))
    img = render(tmp_path, scene + probe_camera_sdl(points, normals), (width, height))
    got = probe_values(img, len(points))[:, 0]
    assert np.allclose(got, [0.5, np.sqrt(3) / 2, 0.0, 0.0, 0.36 * 0.5], atol=2e-3)


def test_probe_layout_wraps_many_sensors(tmp_path):
    """1500 sensors (more than a probe row holds) each read their own value."""
    count = 1500
    el = np.radians(np.linspace(5, 85, count))
    points = np.stack([np.arange(count) * 0.01, np.zeros(count), np.zeros(count)], axis=1)
    normals = np.stack([np.zeros(count), np.sin(el), -np.cos(el)], axis=1)
    scene = "light_source { <0, 1e5, 0> rgb 1 parallel point_at 0 }\n"
    img = render(tmp_path, scene + probe_camera_sdl(points, normals), probe_layout(count))
    got = probe_values(img, count)[:, 0]
    assert np.allclose(got, np.sin(el), atol=2e-3)
