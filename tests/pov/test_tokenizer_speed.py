"""Tokenizing and scene analysis stay linear and fast on CAD-sized SDL.

CAD exports and city models write integer coordinates padded with runs of spaces
(``< -12000,     0, -4000 >``); the tokenizer's mesh-data pattern once backtracked into every
such digit string (seconds per 100 KB), and each analysis of one ``inspect`` tokenized every
file again.  See docs/scene-analysis-speed.md.
"""

from __future__ import annotations

import gc
import random
import re
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import povsky.pov.tokenizer as tokenizer
from povsky import api
from povsky.pov.domes import find_domes
from povsky.pov.tokenizer import TokenKind, clear_token_cache, tokenize

SCENES = Path(__file__).resolve().parents[1] / "scenes"

#: the tokenizer's master pattern before it was made atomic: the reference for what it matches
_OLD_NUM = r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_OLD_DATA = re.compile(r"(?:" + _OLD_NUM + r"(?:[ \t\r\n]*[,<>])+[ \t\r\n]*){32,}")
_NEW_DATA = re.compile(tokenizer._DATA)


def cad_parts(parts: int, seed: int = 0) -> str:
    """A CAD-style union: ``parts`` cylinders and boxes, integer coordinates, padded."""
    rng = random.Random(seed)
    out = ["#declare Parts = union {"]
    for i in range(parts):
        x, z, h = rng.randrange(-20000, 20000), rng.randrange(-20000, 20000), rng.randrange(9000)
        if i % 2:
            out.append(f"  cylinder {{ < {x:6d}, {0:6d}, {z:6d} >, < {x:6d}, {h:6d}, {z:6d} >,"
                       f" {rng.randrange(10, 400):4d} }}")
        else:
            out.append(f"  box {{ < {x:6d},      0, {z:6d} >, < {x + 400:6d}, {h:6d}, {z:6d} > }}")
    out.append("}")
    return "\n".join(out) + "\n"


def _best(fn, repeat: int = 5) -> float:
    """The least CPU time (this process's, so other processes' load does not count) of
    ``repeat`` runs, with the cyclic garbage collector off while timing: its full passes over
    a growing heap of token objects made one run of 64 copies 9x slower than the rest in a
    loaded suite."""
    times = []
    gc.collect()
    was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            t0 = time.process_time()
            fn()
            times.append(time.process_time() - t0)
    finally:
        if was:
            gc.enable()
    return min(times)


# --- the atomic mesh-data pattern matches what the backtracking one matched ------------------

#: numbers the backtracking pattern reads one way only (one integer digit before the point)...
_number = st.one_of(
    st.integers(-9, 9).map(str),
    st.from_regex(r"[-+]?[0-9]\.[0-9]{0,3}([eE][+-]?[0-9]{1,2})?", fullmatch=True),
    st.from_regex(r"\.[0-9]{1,3}", fullmatch=True),
)
#: ... and a few multi-digit integers, which it reads as many ways as they have digits: more
#: than a few of them in a run of 31 and the reference takes hours
_big = st.integers(-99999, 99999).filter(lambda v: abs(v) > 9).map(str)
_separator = st.from_regex(r"[ \t\n]{0,3}[,<>]([ \t\n]{0,2}[,<>]){0,2}[ \t\n]{0,5}",
                           fullmatch=True)
_breaker = st.sampled_from(["}", " pigment", "x", " /* c */ ", "1.2.3", "e5"])


@st.composite
def mesh_text(draw) -> str:
    """Runs of numbers and separators, sometimes broken, around the 32-number threshold."""
    parts = []
    for _ in range(draw(st.integers(1, 3))):
        count = draw(st.integers(25, 40))
        big = set(draw(st.lists(st.integers(0, count - 1), max_size=3)))
        for i in range(count):
            parts.append(draw(_big if i in big else _number) + draw(_separator))
        parts.append(draw(_breaker))
    return "".join(parts)


@settings(max_examples=60, deadline=None)
@given(mesh_text())
def test_atomic_data_pattern_matches_as_the_backtracking_one(text):
    for pos in range(0, len(text), 7):
        old, new = _OLD_DATA.match(text, pos), _NEW_DATA.match(text, pos)
        assert (old and old.span()) == (new and new.span()), (pos, text)


# --- n copies cost n times one copy -------------------------------------------------------------

_chunks = st.sampled_from([
    cad_parts(40),
    'light_source { < 2000,   300, -100 > color rgb 1 } /* a /* nested */ note */\n',
    '#declare S = "a \\" string { }"; // comment { \n sphere { <0, 1, 2>, 3 }\n',
    "mesh2 { vertex_vectors { 40, " + ", ".join(f"<{i}, {i % 7},  {-i}>" for i in range(40))
    + " } }\n",
])


@settings(max_examples=12, deadline=None)
@given(_chunks, st.integers(2, 6))
def test_n_copies_tokenize_as_n_shifted_copies_of_one(chunk, n):
    """Deterministic: the tokens of n copies are one copy's, shifted, n times (no token looks
    across a copy's boundary, every line number is counted once)."""
    one = tokenize(chunk, "one.inc")
    many = tokenize(chunk * n, "many.inc")
    assert len(many) == n * len(one)
    lines = chunk.count("\n")
    for k in range(n):
        for a, b in zip(one, many[k * len(one):(k + 1) * len(one)], strict=True):
            assert (b.kind, b.text) == (a.kind, a.text)
            assert b.start == a.start + k * len(chunk)
            assert b.line == a.line + k * lines


def test_tokenizing_cost_grows_linearly():
    """64 copies take about 64 times one copy (min of 5 runs each; bound 3x, loaded machine)."""
    chunk = cad_parts(300)  # ~21 KB
    one = _best(lambda: tokenizer._tokenize(chunk, Path("a"), False))
    many = _best(lambda: tokenizer._tokenize(chunk * 64, Path("a"), False), repeat=3)
    assert many < 3 * 64 * one, (one, many)


def test_integer_coordinates_tokenize_at_plain_scan_speed():
    """Tokenizing CAD integer coordinates costs a small multiple of one plain regex pass over
    the same text (measured 6x; with the backtracking pattern it was ~400x)."""
    text = cad_parts(300)
    plain = re.compile(r"[A-Za-z_]\w*|[-+]?\d+|\S")
    ratios = []
    for _ in range(5):  # interleaved, so both see the same load
        ref = _best(lambda: [(m.group(), m.start(), m.end()) for m in plain.finditer(text)], 3)
        tok = _best(lambda: tokenizer._tokenize(text, Path("a"), False), 3)
        ratios.append(tok / ref)
    assert min(ratios) < 40, ratios


# --- the same file is tokenized once ------------------------------------------------------------

def test_same_source_is_tokenized_once_and_copies_are_independent():
    clear_token_cache()
    text = cad_parts(5)
    first = tokenize(text, "x.inc")
    first.clear()  # a caller's list is its own
    again = tokenize(text, "x.inc")
    assert len(again) > 0 and again[0] is tokenize(text, "x.inc")[0]  # kept, not redone
    spans = [(t.kind, t.text, t.start, t.end) for t in tokenize(text.encode(), "x.inc")]
    assert spans == [(t.kind, t.text, t.start, t.end) for t in again]
    assert tokenize(text, "other.inc")[0].file == Path("other.inc")


def test_kept_token_lists_are_bounded(monkeypatch):
    monkeypatch.setattr(tokenizer, "_CACHE_TOKENS", 500)
    clear_token_cache()
    texts = [cad_parts(10, seed) for seed in range(20)]  # ~110 tokens each
    def spans(text):
        return [(t.kind, t.text, t.start, t.end, t.line) for t in tokenize(text, "p.inc")]

    firsts = [spans(t) for t in texts]
    assert 0 < sum(len(v) for v in tokenizer._CACHE.values()) <= 500
    assert tokenize(cad_parts(60), "big.inc") and len(tokenizer._CACHE) <= 5  # 600: not kept
    assert [spans(t) for t in texts] == firsts  # evicted ones are redone alike
    clear_token_cache()


def test_inspect_tokenizes_each_file_once(monkeypatch):
    calls: list[Path] = []
    real = tokenizer._tokenize

    def counting(source, path, keep_comments):
        calls.append(path)
        return real(source, path, keep_comments)

    monkeypatch.setattr(tokenizer, "_tokenize", counting)
    clear_token_cache()
    found = api.inspect(SCENES / "cad/city.pov")
    assert sorted(p.name for p in calls) == ["city.pov", "city_parts.inc"]
    assert len(found.analysis.files) == 2


# --- the CAD-style scenes ------------------------------------------------------------------------

def _findings(found) -> dict[str, list[str]]:
    a = found.analysis
    return {kind: [f"{f.file.name}:{f.line}" for f in a.of_kind(kind)]
            for kind in ("camera", "light_source")}


def test_inspect_of_the_cad_scene_finds_its_camera_and_light():
    found = api.inspect(SCENES / "cad/city.pov")
    assert _findings(found) == {"camera": ["city.pov:6"], "light_source": ["city.pov:10"]}
    assert found.analysis.has_lamps and found.data["sky_domes"] == []
    data = tokenize((SCENES / "cad/city_parts.inc").read_bytes(), "city_parts.inc")
    assert [t.kind for t in data].count(TokenKind.DATA) == 2  # the mesh2's vertices and faces


@pytest.mark.timeout(120)
def test_inspect_of_a_200_kb_cad_include(tmp_path):
    (tmp_path / "parts.inc").write_text(cad_parts(2800))
    assert (tmp_path / "parts.inc").stat().st_size > 195_000
    scene = tmp_path / "scene.pov"
    scene.write_text("#version 3.7;\nglobal_settings { assumed_gamma 1 }\n"
                     "camera { location <0, 20000, -40000> look_at <0, 0, 0> }\n"
                     "light_source { <10000, 30000, -20000> rgb 1 }\n"
                     '#include "parts.inc"\nobject { Parts }\n')
    clear_token_cache()
    t0 = time.process_time()
    found = api.inspect(scene)
    seconds = time.process_time() - t0
    assert _findings(found) == {"camera": ["scene.pov:3"], "light_source": ["scene.pov:4"]}
    assert [p.name for p in found.analysis.files] == ["scene.pov", "parts.inc"]
    assert seconds < 15  # measured 0.5 s (it was 33 s)


@pytest.mark.timeout(120)
def test_inspect_of_two_thousand_declared_street_lamps(tmp_path):
    """Whether a declared light is used, and whether a light is in a light_group, are looked
    up in indexes built once (each was a scan of the whole scene per light)."""
    lines = ["#version 3.7;", "global_settings { assumed_gamma 1 }",
             "camera { location <0, 20000, -40000> look_at <0, 0, 0> }"]
    for i in range(2000):
        lines.append(f"#declare Lamp{i} = light_source {{ < {i * 10:6d},   500,  {-i:6d} >"
                     " color rgb <1, 0.9, 0.7> fade_distance 1000 fade_power 2 }")
        lines.append(f"object {{ Lamp{i} }}")
    lines.append("#declare Spare = light_source { < 0,   500, 0 > color rgb 1 }")
    lines.append("light_group { light_source { < 0,   900, 0 > color rgb 1 } sphere { 0, 1 } }")
    scene = tmp_path / "lamps.pov"
    scene.write_text("\n".join(lines) + "\n")
    t0 = time.process_time()
    found = api.inspect(scene)
    seconds = time.process_time() - t0
    status = {light["where"]: light["status"] for light in found.data["scene_sun"]["lights"]}
    assert len(status) == 2002
    assert status["lamps.pov:4004"] == "not in scene"
    assert status["lamps.pov:4005"] == "lamp"
    assert list(status.values()).count("lamp") == 2001
    assert seconds < 10, seconds  # measured 1.4 s (it was 21 s)


@pytest.mark.timeout(120)
def test_inspect_and_bake_view_of_a_thousand_sky_domes(tmp_path):
    """Which blocks and lamp reasons a cut dome takes away is found by bisection in the
    file's tokens and in the merged cut spans (each was a scan per dome: over 120 s)."""
    lines = ["#version 3.7;", "global_settings { assumed_gamma 1 }",
             "camera { location <0, 20000, -40000> look_at <0, 0, 0> }",
             "light_source { <1000, 30000, 0> rgb 1 }",
             "#macro Win(P) sphere { P, 30 pigment { rgb 1 } finish { emission 0.5 } } #end"]
    for i in range(1000):
        lines.append(f"#declare B{i} = union {{ box {{ < 0,     0, 0 >, < 400,   {i:5d}, 300 > }}"
                     " sphere { < 0, 0, 0 >, 50000 pigment { rgb 1 } finish { emission 1 } } }")
        lines.append(f"object {{ B{i} translate < {i * 20:6d}, 0, 0 > }}")
        lines.append(f"Win(< {i:5d}, 100, 0 >)")
    scene = tmp_path / "domes.pov"
    scene.write_text("\n".join(lines) + "\n")
    t0 = time.process_time()
    found = api.inspect(scene)
    search = find_domes(found.analysis)
    baked = search.for_bake(found.analysis)
    seconds = time.process_time() - t0
    assert len(search.domes) == 1000 and {d.action for d in search.domes} == {"remove"}
    assert baked.lamp_reasons == ["light_source at domes.pov:4", "emission at domes.pov:5"]
    assert not any(b.line > 5 and b.kind == "finish" for b in baked.blocks)
    assert seconds < 10, seconds  # measured 1.7 s (it was over 120 s)
