"""Synthetic bake directories (random EXRs + a manifest) for compositor and loader tests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from povsky.images import write_exr

#: A small open scene with its own sky, background and radiosity (povsky replaces them).
OPEN_SCENE = """#version 3.7;
global_settings { assumed_gamma 1.0 radiosity { count 10 } }
camera { location <0, 1.2, -3> look_at <0, 0.6, 0> angle 70 }
sky_sphere { pigment { rgb <0.3, 0.5, 1> } }
background { rgb <0.2, 0.3, 0.9> }
plane { y, 0 pigment { rgb 0.6 } finish { diffuse 0.8 } }
box { <-0.8, 0, -0.2>, <-0.2, 1.1, 0.4> pigment { rgb <0.9, 0.3, 0.2> } }
sphere { <0.5, 0.45, 0>, 0.45 pigment { rgb <0.3, 0.8, 0.4> } }
"""

PAPER_DIRS = np.array([(0, 0, 1), (0.9102, 0, 0.4142), (0, 0.9102, 0.4142),
                       (-0.9102, 0, 0.4142), (0, -0.9102, 0.4142), (0.6436, 0.6436, -0.4142),
                       (-0.6436, 0.6436, -0.4142), (-0.6436, -0.6436, -0.4142),
                       (0.6436, -0.6436, -0.4142)])
PAPER_DIRS = PAPER_DIRS / np.linalg.norm(PAPER_DIRS, axis=1, keepdims=True)


def make_bake(root: Path, width=16, height=12, n_sky=9, overcast=True, lamps=True,
              order=None, seed=0, sizes=None, half=False) -> tuple[Path, dict[str, np.ndarray]]:
    """Write ``root/scene.povsky`` with random images; returns (dir, {key: pixels}).

    ``order``: permutation of the manifest entries (default: sky..., overcast, lamps).
    ``sizes``: optional {key: (w, h)} overrides.
    """
    rng = np.random.default_rng(seed)
    bdir = root / "scene.povsky"
    (bdir / "images").mkdir(parents=True)
    entries, pixels = [], {}
    dirs = PAPER_DIRS if n_sky == 9 else rng.normal(size=(n_sky, 3))
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    kinds = [("sky", d) for d in dirs] + ([("overcast", None)] if overcast else []) \
        + ([("lamps", None)] if lamps else [])
    for i, (kind, d) in enumerate(kinds):
        key = f"{kind}{i:02d}"
        w, h = (sizes or {}).get(key, (width, height))
        img = rng.uniform(0, 2, size=(h, w, 3)).astype(np.float32)
        write_exr(bdir / "images" / f"{key}.exr", img, {"povsky:key": key}, half=half)
        pixels[key] = img
        entries.append({"kind": kind, "direction": None if d is None else [float(v) for v in d],
                        "key": key, "file": f"images/{key}.exr", "sha256": "0" * 64,
                        "seconds": 1.0})
    if order is not None:
        entries = [entries[i] for i in order]
    manifest = {
        "format": 1, "povsky_version": "0.1.0", "povray_version": "3.7.0.10",
        "scene": {"path": "scene.pov", "sha256": "0" * 64, "includes": {}},
        "frame": {"up": [0, 1, 0], "north": [0, 0, 1], "east": [1, 0, 0]},
        "sky": {"model": "cie:12", "order": 2, "fit": "angle", "directions": "paper",
                "legendre": [1.6316, 1.9116, 2.2607], "polynomial": [0.5012, 1.9116, 3.3911],
                "overcast": "image" if overcast else "fit"},
        "render": {"width": width, "height": height, "quality": "draft", "settings": {}},
        "images": entries,
    }
    (bdir / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return bdir, pixels
