"""The SDL tokenizer: comments (nested), strings, directives, offsets, literals."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.errors import PovskyError
from povsky.pov.tokenizer import (
    TokenKind,
    decode_string,
    eval_literal,
    is_zero,
    match_braces,
    tokenize,
)


def texts(source: str, **kw) -> list[str]:
    return [t.text for t in tokenize(source, "t.pov", **kw)]


def test_basic_kinds_and_positions():
    src = '#declare A = <1, 2.5, .5e1>;\n  sphere { A, 1 }'
    toks = tokenize(src.encode(), "s.pov")
    assert [t.kind for t in toks[:4]] == [TokenKind.DIRECTIVE, TokenKind.IDENT, TokenKind.PUNCT,
                                          TokenKind.PUNCT]
    assert toks[0].value == "declare"
    assert [t.value for t in toks if t.kind is TokenKind.NUMBER] == [1.0, 2.5, 5.0, 1.0]
    sphere = next(t for t in toks if t.text == "sphere")
    assert (sphere.line, sphere.col, sphere.start) == (2, 3, src.index("sphere"))
    assert sphere.where == "s.pov:2"
    for t in toks:
        assert src[t.start:t.end] == t.text


def test_line_comments_hide_block_openers():
    assert texts("a // b /* c\nd */") == ["a", "d", "*", "/"]


def test_block_comments_nest_and_ignore_line_comments_and_quotes():
    # POV-Ray 3.7: /* /* */ */ is one comment; inside, // and " mean nothing (measured)
    assert texts("a /* x /* y */ z */ b") == ["a", "b"]
    assert texts('a /* // */ b /* " */ c') == ["a", "b", "c"]
    assert texts("a /*/ still comment */ b") == ["a", "b"]
    assert texts("a /**/ b") == ["a", "b"]


def test_comments_kept_on_request():
    toks = tokenize("a // one\n/* two /* three */ */ b", "t.pov", keep_comments=True)
    assert [t.kind for t in toks] == [TokenKind.IDENT, TokenKind.COMMENT, TokenKind.COMMENT,
                                      TokenKind.IDENT]
    assert toks[2].text == "/* two /* three */ */"


def test_strings_with_escapes_braces_and_newlines():
    src = r'#declare S = "a \"q\" { } /* // \\";' + '\n#declare T = "two\nlines";'
    toks = tokenize(src, "t.pov")
    strings = [t for t in toks if t.kind is TokenKind.STRING]
    assert strings[0].value == 'a "q" { } /* // \\'
    assert strings[1].value == "two\nlines"
    assert [t.text for t in toks if t.kind is TokenKind.PUNCT].count("{") == 0


def test_string_decoding():
    assert decode_string(r"a\nb\tc\\d\"e") == 'a\nb\tc\\d"e'
    assert decode_string(r"C:\dir\x") == r"C:\dir\x"  # unknown escapes are kept
    assert decode_string("caf\xc3\xa9") == "café"  # bytes (Latin-1 view) read as UTF-8


def test_directives_with_blanks():
    toks = tokenize("#  include \"x.inc\"\n#ifdef (A) #else #end", "t.pov")
    assert toks[0].kind is TokenKind.DIRECTIVE and toks[0].value == "include"
    assert [t.value for t in toks if t.kind is TokenKind.DIRECTIVE] == [
        "include", "ifdef", "else", "end"]
    assert toks[0].is_directive("include")


def test_byte_offsets_with_utf8_and_bom():
    data = "\ufeff// é\n#declare N = \"ü\";\nsphere".encode()
    toks = tokenize(data, "t.pov")
    assert toks[0].text == "#declare"
    sphere = toks[-1]
    assert data[sphere.start:sphere.end] == b"sphere"
    assert sphere.line == 3
    assert toks[3].value == "ü"


@pytest.mark.parametrize(
    "src, line",
    [("a\nb /* never closed", 2), ("a\n\n/* /* */ one left open", 3), ('x\n"abc', 2),
     ('"ok" "bad\\"', 1)],
)
def test_unterminated_is_an_error_naming_file_and_line(src, line):
    with pytest.raises(PovskyError, match=rf"scene\.pov:{line}: unterminated"):
        tokenize(src, Path("scene.pov"))


def test_operators_and_unknown_characters():
    assert texts("a<=b >= c != d") == ["a", "<=", "b", ">=", "c", "!=", "d"]
    assert texts("a @ b") == ["a", "@", "b"]  # POV-Ray reports these itself


def test_long_numeric_runs_are_one_data_token():
    vertices = ", ".join(f"<{i}, -{i}.5, {i}e-1>" for i in range(40))
    src = f"mesh2 {{ vertex_vectors {{ 40, {vertices} }} }} sphere {{ <0, 0, 0>, 1 }}"
    toks = tokenize(src, "m.inc")
    data = [t for t in toks if t.kind is TokenKind.DATA]
    assert len(data) == 1 and data[0].text.startswith("40, <0, -0.5")
    after = toks.index(data[0]) + 1
    assert [t.text for t in toks[after:after + 5]] == ["}", "}", "sphere", "{", "<"]
    assert eval_literal(toks, after + 4)[0] == (0, 0, 0)  # short vectors stay tokens


def test_match_braces():
    toks = tokenize("a { b { } c } }", "t.pov")
    pairs, unmatched = match_braces(toks)
    assert pairs == {1: 6, 3: 4}
    assert [t.col for t in unmatched] == [15]


@pytest.mark.parametrize(
    "src, value",
    [("0", 0.0), ("-2.5", -2.5), ("<0, 0, 1>", (0.0, 0.0, 1.0)), ("z", (0.0, 0.0, 1.0)),
     ("-y", (0.0, -1.0, 0.0)), ("2*x", (2.0, 0.0, 0.0)), ("<1,2,3>/2", (0.5, 1.0, 1.5)),
     ("(1+2)*3", 9.0), ("x+y", (1.0, 1.0, 0.0)), ("<1,1,1>*0", (0.0, 0.0, 0.0))],
)
def test_eval_literal(src, value):
    toks = tokenize(src + " look_at", "t.pov")
    got, end = eval_literal(toks, 0)
    assert got == pytest.approx(value)
    assert toks[end].text == "look_at"


@pytest.mark.parametrize("src", ["Up", "vnormalize(z)", "x + Up", "1 + 2 * N", "<0, A, 1>",
                                 "1 / 0", "z.x"])
def test_eval_literal_rejects_expressions(src):
    got, end = eval_literal(tokenize(src, "t.pov"), 0)
    assert got is None and end == 0


def test_eval_literal_colors():
    toks = tokenize("color rgb <0, 0, 0> rgb 1 srgb <0,0,0,1>", "t.pov")
    v, j = eval_literal(toks, 0, color=True)
    assert is_zero(v)
    v, j = eval_literal(toks, j, color=True)
    assert v == 1.0 and not is_zero(v)
    v, _ = eval_literal(toks, j, color=True)
    assert is_zero(v)  # only r, g, b count
    assert not is_zero(None)


# --- properties ----------------------------------------------------------------------------

_ident = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True)
_number = st.from_regex(
    r"([0-9]{1,4}(\.[0-9]{0,3})?|\.[0-9]{1,3})([eE][+-]?[0-9]{1,2})?", fullmatch=True
)
_string = st.lists(
    st.sampled_from(["a", "{", "}", " ", "/*", "*/", "//", "\\\"", "\\\\", "\n", "é", "#"]),
    max_size=8,
).map(lambda parts: '"' + "".join(parts) + '"')
_punct = st.sampled_from(list("{}()<>[],;=+-*/?:!&|.") + ["<=", ">=", "!="])
_directive = st.sampled_from(["#declare", "#local", "#include", "#if", "#end", "#macro",
                              "#version", "# declare"])
_block_comment = st.recursive(
    st.sampled_from(["/* x */", "/**/", "/* // \" { */"]),
    lambda inner: st.tuples(inner, inner).map(lambda p: f"/* {p[0]} a {p[1]} */"),
    max_leaves=4,
)
_fragment = st.one_of(
    st.tuples(st.just("tok"), st.one_of(_ident, _number, _string, _punct, _directive)),
    st.tuples(st.just("comment"), st.one_of(_block_comment, st.just("// line { \" /*"))),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_fragment, st.sampled_from([" ", "\n", "\t ", " \n "])), max_size=30))
def test_tokenizer_recovers_the_fragments(items):
    parts: list[str] = []
    expected: list[str] = []
    for (kind, text), sep in items:
        parts.append(text)
        parts.append("\n" if text.startswith("//") else sep)
        if kind == "tok":
            expected.append(text.encode().decode("latin-1"))  # Token.text is the byte view
    source = "".join(parts)
    toks = tokenize(source.encode(), "p.pov")
    assert [t.text for t in toks] == expected
    data = source.encode("utf-8").decode("latin-1")
    lines = data.split("\n")
    for t in toks:
        assert data[t.start:t.end] == t.text
        assert lines[t.line - 1][t.col - 1:].startswith(t.text.split("\n")[0])


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list('ab1 .\n"\\/*{}#<>,')), max_size=60))
def test_tokenizer_only_raises_povsky_errors(source):
    try:
        toks = tokenize(source, "fuzz.pov")
    except PovskyError as exc:
        assert "fuzz.pov:" in str(exc)
        return
    for a, b in zip(toks, toks[1:], strict=False):
        assert a.end <= b.start
