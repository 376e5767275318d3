"""The scene-sun probe: POV-Ray itself evaluates light and camera positions.

:mod:`povsky.pov.scenesun` needs each light_source's location, point_at, colour and
area_light axes after its transforms, and each camera's location and look_at.  When they are
not literals (``#declare``d vectors, ``vrotate``, macros such as sunpos.inc's ``SunPos``,
transforms), the probe parses a rewritten copy of the scene
(:func:`povsky.pov.rewrite.rewrite` with ``extra`` insertions) in which every probed block
prints them with ``#debug`` just before its closing brace (directives are legal inside
blocks; one value per line, as POV-Ray wraps long console lines), and which ends with
``#error`` right after the scene: nothing is rendered, no photons or radiosity are traced.
Transforms are applied with transform functions (``function { transform { ... } }``, redefined
after ``#undef``), to what each one follows (:mod:`povsky.pov.lightbody`).  A block inside a
macro or a loop prints once per run; one that never runs prints nothing.

POV-Ray runs single-threaded in the copy's directory with the scene's ``+L`` paths, exactly
as the render driver does.  When the parse fails at a probed block's inserted lines (a body
povsky misread) that block is left out and the probe runs again (at most three times).
For small scenes it costs about POV-Ray's start-up (docs/results.md, "Measurements behind
design choices"); the result is cached by the scene's file hashes.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from povsky import atomic
from povsky.pov import confine
from povsky.pov.analysis import Block, SceneAnalysis
from povsky.pov.lightbody import Body, Transform
from povsky.pov.rewrite import rewrite
from povsky.pov.runner import povray_binary, povray_version
from povsky.pov.safepaths import library_links
from povsky.pov.tokenizer import Token

__all__ = ["ProbeItem", "camera_probe_sdl", "light_probe_sdl", "parse_probe", "run_probe"]

_PROBE_REVISION = 2
_PROBE_CACHE = "scene_sun_probe.json"
_TAG = "POVSKY_PROBE"
_LINE = re.compile(rf"^{_TAG} (\w+) ([\w.]+)(?: (\S+))?\s*$")
_END_MARK = "povsky scene-sun probe: the scene parsed"


@dataclass
class ProbeItem:
    """A light_source or camera block: its tokens and what lightbody read."""

    id: str
    block: Block | None
    file: Path
    line: int
    tokens: list[Token]
    open: int  # token index of '{'
    close: int  # token index of '}'
    body: Body
    conditional: bool = False  # inside a macro or #if/#while: may run 0 or many times
    #: (byte offset, SDL) inserted besides the values (povsky.pov.lightdirectives' marks)
    marks: tuple[tuple[int, str], ...] = ()
    marks_only: bool = False  # print only the marks (the block's branches), no values


def _transform_sdl(name: str, transforms: Sequence[Transform]) -> str:
    inner = " ".join(t.text for t in transforms)
    return (f"#ifdef ({name}) #undef {name} #end\n"
            f"#declare {name} = function {{ transform {{ {inner} }} }};\n")


def _print_vector(item: str, tag: str, expr: str) -> str:
    return "".join(f'#debug concat("{_TAG} {item} {tag}.{c} ", str(({expr}).{c}, 0, 12), "\\n")\n'
                   for c in "xyz")


def _apply(fn: str, var: str) -> str:
    return f"{fn}({var}.x, {var}.y, {var}.z)"


def light_probe_sdl(item: ProbeItem) -> str:
    b = item.body
    n = f"{_TAG}_V"
    out = [f'\n#debug "\\n{_TAG} {item.id} begin\\n"\n',
           _transform_sdl(f"{_TAG}_F", b.transforms),
           f"#declare {n} = <0, 0, 0> + ({b.location.text});\n",  # type: ignore[union-attr]
           _print_vector(item.id, "loc", _apply(f"{_TAG}_F", n))]
    if "point_at" in b.items:
        index, (expr,) = b.items["point_at"]
        out += [_transform_sdl(f"{_TAG}_G", b.after(index)),
                f"#declare {n} = <0, 0, 0> + ({expr.text});\n",
                _print_vector(item.id, "point_at", _apply(f"{_TAG}_G", n))]
    else:  # a parallel light's default point_at, moved by every transform
        out += [f"#declare {n} = <0, 0, 1>;\n",
                _print_vector(item.id, "point_at", _apply(f"{_TAG}_F", n))]
    colour = b.colour or "rgb 1"
    out += [f"#declare {_TAG}_C = color {colour};\n",
            "".join(f'#debug concat("{_TAG} {item.id} col.{c} ", '
                    f'str({_TAG}_C.{name}, 0, 12), "\\n")\n'
                    for c, name in zip("xyz", ("red", "green", "blue"), strict=True))]
    if "area_light" in b.items:
        index, exprs = b.items["area_light"]
        out.append(_transform_sdl(f"{_TAG}_H", b.after(index)))
        zero = f"{_TAG}_H(0, 0, 0)"
        for tag, expr in (("ax1", exprs[0]), ("ax2", exprs[1])):
            out += [f"#declare {n} = <0, 0, 0> + ({expr.text});\n",
                    _print_vector(item.id, tag, f"{_apply(f'{_TAG}_H', n)} - {zero}")]
        for k, expr in enumerate(exprs[2:]):
            out.append(f'#debug concat("{_TAG} {item.id} n.{k} ", str({expr.text}, 0, 0), "\\n")\n')
    if "adaptive" in b.items:
        out.append(f'#debug concat("{_TAG} {item.id} adaptive ", '
                   f'str({b.items["adaptive"][1][0].text}, 0, 0), "\\n")\n')
    return "".join(out)


def camera_probe_sdl(item: ProbeItem) -> str:
    b = item.body
    n = f"{_TAG}_V"
    out = [f'\n#debug "\\n{_TAG} {item.id} begin\\n"\n']
    for word in ("location", "look_at"):
        if word in b.items:
            index, (expr,) = b.items[word]
            out += [_transform_sdl(f"{_TAG}_F", b.after(index)),
                    f"#declare {n} = <0, 0, 0> + ({expr.text});\n",
                    _print_vector(item.id, word, _apply(f"{_TAG}_F", n))]
    if "location" not in b.items:
        out += [_transform_sdl(f"{_TAG}_F", b.transforms), f"#declare {n} = <0, 0, 0>;\n",
                _print_vector(item.id, "location", _apply(f"{_TAG}_F", n))]
    return "".join(out)


def parse_probe(text: str) -> dict[str, list[dict]]:
    """Probe output -> item id -> one dict per run (vectors as tuples)."""
    runs: dict[str, list[dict]] = {}
    for line in text.splitlines():
        m = _LINE.match(line.strip())
        if not m:
            continue
        item, tag, value = m.groups()
        if tag == "begin":
            runs.setdefault(item, []).append({})
            continue
        if item not in runs or value is None:
            continue
        run = runs[item][-1]
        name, _, comp = tag.partition(".")
        if name in ("n", "adaptive") or not comp:
            run.setdefault(name, []).append(float(value))
        else:
            run.setdefault(name, [0.0, 0.0, 0.0])["xyz".index(comp)] = float(value)
    return runs


@functools.cache
def _povray_version() -> str:
    return povray_version()


def _probe_key(analysis: SceneAnalysis, items: Sequence[ProbeItem]) -> str:
    data = {"revision": _PROBE_REVISION, "files": {str(k): v for k, v in analysis.files.items()},
            "library_paths": [str(p) for p in analysis.library_paths],
            "items": [(i.id, str(i.file), i.line, i.marks_only) for i in items],
            "povray": _povray_version()}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def run_probe(analysis: SceneAnalysis, items: list[ProbeItem], cache_dir: Path | None,
              cache_name: str = _PROBE_CACHE) -> tuple[dict[str, list[dict]], dict]:
    """Run (or read from the cache ``cache_dir/cache_name``) the probe of ``items``; (runs per
    item id, info)."""
    cache = Path(cache_dir) / cache_name if cache_dir else None
    key = _probe_key(analysis, items) if cache is not None else ""
    if cache is not None and cache.is_file():
        try:
            saved = json.loads(cache.read_text())
            if saved.get("key") == key:
                return saved["runs"], saved["info"] | {"cached": True}
        except (OSError, ValueError, KeyError, TypeError):
            pass
    skipped: list[ProbeItem] = []
    start = time.perf_counter()
    runs: dict[str, list[dict]] = {}
    error = None
    for _attempt in range(4):
        active = [i for i in items if i not in skipped]
        text, ok = _probe_once(analysis, active)
        if ok:
            runs, error = parse_probe(text), None
            break
        error = _probe_error(text)
        bad = _failing_item(text, active)
        if bad is None:
            break
        skipped.append(bad)
    info = {"seconds": round(time.perf_counter() - start, 3), "cached": False, "error": error,
            "skipped": [f"{analysis.rel(i.file)}:{i.line}" for i in skipped],
            "skipped_ids": [i.id for i in skipped]}
    if cache is not None and error is None:
        atomic.write_text(cache, json.dumps({"key": key, "runs": runs, "info": info}))
    return runs, info


def _probe_once(analysis: SceneAnalysis, items: Sequence[ProbeItem]) -> tuple[str, bool]:
    extra: dict[Path, list[tuple[int, str]]] = {}
    for item in items:
        inserts = extra.setdefault(item.file.resolve(), [])
        inserts.extend(item.marks)
        if item.marks_only:
            continue
        sdl = light_probe_sdl(item) if item.block is not None else camera_probe_sdl(item)
        inserts.append((item.tokens[item.close].start, sdl))
    with tempfile.TemporaryDirectory(prefix="povsky-sun-probe-") as tmp:
        scene = rewrite(analysis, Path(tmp), "keep", extra=extra, layer="full")
        out = scene.out_dir  # POV-Ray runs here, as the render driver does (rewrite's contract)
        wrapper = out / "povsky_sun_probe.pov"
        wrapper.write_text(
            "// povsky: the scene-sun probe (povsky.pov.scenesun); parses the scene only\n"
            "#version 3.7;\n"
            f'#include "{scene.main.relative_to(out).as_posix()}"\n'
            f'#debug "\\n{_TAG} end done\\n"\n#error "{_END_MARK}"\n')
        cmd = [povray_binary(), f"+I{wrapper.name}", "-D", "-F", "+W1", "+H1",
               "Work_Threads=1", *(f"+L{p}" for p in library_links(out, scene.library_paths))]
        proc = subprocess.run(cmd, cwd=out, capture_output=True, text=True, errors="replace",
                              check=False, preexec_fn=confine.child_setup([Path(tmp)]))
    text = proc.stdout + "\n" + proc.stderr
    return text, f"{_TAG} end done" in text


def _probe_error(text: str) -> str:
    lines = [ln.strip() for ln in text.splitlines() if "Parse Error" in ln or "rror" in ln]
    return lines[0] if lines else "POV-Ray failed without a parse error"


def _failing_item(text: str, items: Sequence[ProbeItem]) -> ProbeItem | None:
    """The probed item whose inserted lines POV-Ray stopped at (they sit on its '}' line)."""
    m = re.search(r"File '([^']+)' line (\d+): (?:Possible )?Parse Error", text)
    if not m:
        return None
    name, line = Path(m.group(1)).name, int(m.group(2))
    for item in items:
        if item.file.name == name and item.tokens[item.close].line == line:
            return item
    return None
