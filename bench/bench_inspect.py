"""Benchmark: scene analysis (``povsky inspect``) on CAD-sized SDL.

Writes a scene the way CAD exporters and city models write them: a camera, a light, a
``mesh2`` of ``--vertices`` vertices with integer-ish coordinates and, in an ``#include``, a
``union`` of ``--parts`` cylinders and boxes with integer coordinates padded with runs of
spaces (``< -12000,     0, -4000 >``); the defaults (10⁶ vertices, 10⁴ parts) make 12 MB.
Times the library's ``api.inspect`` on the scene (the analysis ``povsky inspect`` prints;
its imports apart) and tokenizing each file alone, checks it found the camera and the light,
and prints JSON and a short table.  The goal: the full scene inspects in at most 10 s.

``--quick``: about 200 KB (the suite runs it, ``tests/test_bench_quick.py``).
"""

from __future__ import annotations

import argparse
import json
import random
import tempfile
import time
from pathlib import Path

import quick  # noqa: E402  (bench/quick.py: the shared --quick option)

from povsky import api
from povsky.pov.tokenizer import clear_token_cache, tokenize

#: --quick: about 200 KB of SDL
QUICK = {"vertices": 3000, "parts": 2400}


def cad_union(parts: int, name: str = "City", seed: int = 0) -> str:
    """A ``#declare NAME = union { ... }`` of ``parts`` cylinders and boxes, CAD style."""
    rng = random.Random(seed)
    out = [f"// exported by a CAD program: {parts} parts, integer millimetres",
           f"#declare {name} = union {{"]
    for i in range(parts):
        x, z = rng.randrange(-20000, 20000, 100), rng.randrange(-20000, 20000, 100)
        h = rng.randrange(300, 9000, 100)
        if i % 2:
            out.append(f"  cylinder {{ < {x:6d}, {0:6d}, {z:6d} >, < {x:6d}, {h:6d}, {z:6d} >,"
                       f" {rng.randrange(10, 400):4d} }}")
        else:
            out.append(f"  box {{ < {x:6d},      0, {z:6d} >,"
                       f" < {x + 400:6d}, {h:6d}, {z + 300:6d} > }}")
    out.append("  pigment { rgb <0.7, 0.7, 0.7> }")
    out.append("}")
    return "\n".join(out) + "\n"


def mesh2(vertices: int, seed: int = 1) -> str:
    """A ``mesh2`` with ``vertices`` integer-ish vertices (a strip of triangles over them)."""
    rng = random.Random(seed)
    lines = ["mesh2 {", "  vertex_vectors {", f"    {vertices},"]
    row: list[str] = []
    for i in range(vertices):
        row.append(f"<{rng.randrange(-99, 99)},{rng.randrange(0, 9)},{rng.randrange(-99, 99)}>")
        if len(row) == 8 or i == vertices - 1:
            lines.append("    " + ",".join(row) + ("," if i < vertices - 1 else ""))
            row = []
    faces = max(vertices // 100, 1)
    lines.append("  }")
    lines.append("  face_indices {")
    lines.append(f"    {faces},")
    lines.append(",\n".join(f"    <{3 * f},{3 * f + 1},{3 * f + 2}>" for f in range(faces)))
    lines.append("  }")
    lines.append("  pigment { rgb <0.8, 0.6, 0.4> }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_scene(folder: Path, vertices: int, parts: int) -> Path:
    """Write ``scene.pov`` (camera, light, mesh2) and ``city.inc`` (the union) into ``folder``."""
    (folder / "city.inc").write_text(cad_union(parts))
    scene = folder / "scene.pov"
    scene.write_text(
        "#version 3.7;\n"
        "global_settings { assumed_gamma 1 }\n"
        "camera { location <0, 20000, -40000> look_at <0, 0, 0> }\n"
        "light_source { <10000, 30000, -20000> rgb 1 }\n"
        '#include "city.inc"\n'
        "object { City }\n"
        "plane { y, 0 pigment { rgb 0.5 } }\n"
        + mesh2(vertices)
    )
    return scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--vertices", type=int, default=1_000_000, help="the mesh2's vertices")
    ap.add_argument("--parts", type=int, default=10_000, help="cylinders and boxes in the union")
    args = quick.parse_args(ap, QUICK)
    with tempfile.TemporaryDirectory(prefix="bench_inspect_") as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        scene = write_scene(folder, args.vertices, args.parts)
        write_s = time.perf_counter() - t0
        files = [scene, folder / "city.inc"]
        sizes = {f.name: f.stat().st_size for f in files}
        t0 = time.perf_counter()
        import povsky.pov.inspect_report  # noqa: F401  (its imports are a fixed cost: apart)
        import_s = time.perf_counter() - t0
        clear_token_cache()
        t0 = time.perf_counter()
        found = api.inspect(scene)
        inspect_s = time.perf_counter() - t0
        tok_s, tokens = {}, {}
        for f in files:
            data = f.read_bytes()
            clear_token_cache()
            t0 = time.perf_counter()
            tokens[f.name] = len(tokenize(data, f))
            tok_s[f.name] = time.perf_counter() - t0
        cameras = [f"{f.file.name}:{f.line}" for f in found.analysis.of_kind("camera")]
        lights = [f"{f.file.name}:{f.line}" for f in found.analysis.of_kind("light_source")]
        ok = cameras == ["scene.pov:3"] and lights == ["scene.pov:4"]
    total = sum(sizes.values())
    print(json.dumps({"bench": "inspect", "bytes": total, "vertices": args.vertices,
                      "parts": args.parts, "write_s": write_s, "import_s": import_s,
                      "tokenize_s": tok_s,
                      "tokens": tokens, "inspect_s": inspect_s,
                      "cameras": cameras, "lights": lights,
                      "mb_per_s": total / 1e6 / inspect_s, "found_camera_and_light": ok}))
    print(f"{'file':12s} {'bytes':>11s} {'tokens':>9s} {'tokenize s':>11s}")
    for f in files:
        print(f"{f.name:12s} {sizes[f.name]:11d} {tokens[f.name]:9d} {tok_s[f.name]:11.3f}")
    print(f"inspect of {total / 1e6:.2f} MB: {inspect_s:.2f} s"
          f" ({total / 1e6 / inspect_s:.2f} MB/s); camera and light found: {ok}")
    if not ok:
        raise SystemExit("bench_inspect: inspect did not find the scene's camera and light")


if __name__ == "__main__":
    main()
