"""light_source blocks that hold conditional directives: POV-Ray decides their branches.

A daylight scene's sun is often written ``light_source { <...> color ... #if (AreaLight=on)
area_light ... #end }``.  :mod:`povsky.pov.lightbody` reads no directives, so such a block is
resolved first: the scene-sun probe (:mod:`povsky.pov.sunprobe`) parses a copy of the scene in
which each ``#if``/``#ifdef``/``#ifndef`` branch of the block prints a mark (``#debug``) where
it starts, and each run of the block prints ``begin`` after its ``{``; the branches POV-Ray
took give the block's tokens without directives, which are then read like any other.  Only
``#if``, ``#ifdef``, ``#ifndef``, ``#else`` and ``#end`` are resolved; any other directive in
the block (``#declare``, ``#while``, ``#switch``, ``#macro`` ...) leaves it unread, named by
its line, and a block whose runs take different branches is unread too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from povsky.pov.tokenizer import Token, TokenKind

__all__ = ["Branching", "branching", "marks", "resolve", "taken_branches"]

_CONDITIONALS = ("if", "ifdef", "ifndef")
TAG = "POVSKY_PROBE"  # the probe's line tag (povsky.pov.sunprobe)


@dataclass
class Branching:
    """The conditionals of one block, numbered in order: their ``#`` token, the token after
    their condition, their ``#else`` (if any) and ``#end``; or the ``problem`` that stops
    povsky from resolving the block."""

    starts: list[int] = field(default_factory=list)
    bodies: list[int] = field(default_factory=list)
    elses: dict[int, int] = field(default_factory=dict)
    ends: dict[int, int] = field(default_factory=dict)
    problem: str | None = None


def _directive(token: Token) -> str:
    return str(token.value)


def branching(tokens: Sequence[Token], open_: int, close: int) -> Branching:
    """The conditional structure of the block between the braces at ``open_``/``close``."""
    br = Branching()
    stack: list[int] = []
    i = open_ + 1
    while i < close:
        t = tokens[i]
        if t.kind is not TokenKind.DIRECTIVE:
            i += 1
            continue
        name = _directive(t)
        if name in _CONDITIONALS:
            j = i + 1
            if j >= close or not tokens[j].is_punct("("):
                br.problem = f"#{name} without a parenthesised condition at line {t.line}"
                return br
            depth = 0
            while j < close:
                if tokens[j].is_punct("("):
                    depth += 1
                elif tokens[j].is_punct(")"):
                    depth -= 1
                    if depth == 0:
                        break
                j += 1
            if j >= close:
                br.problem = f"#{name} with an unclosed condition at line {t.line}"
                return br
            stack.append(len(br.starts))
            br.starts.append(i)
            br.bodies.append(j + 1)
            i = j + 1
            continue
        if name == "else" and stack and stack[-1] not in br.elses:
            br.elses[stack[-1]] = i
        elif name == "end" and stack:
            br.ends[stack.pop()] = i
        else:
            br.problem = f"#{name} at line {t.line} (povsky resolves only #if, #ifdef, #ifndef)"
            return br
        i += 1
    if stack:
        br.problem = f"#{_directive(tokens[br.starts[stack[-1]]])} at line " \
                     f"{tokens[br.starts[stack[-1]]].line} without its #end in the block"
    return br


def marks(item_id: str, tokens: Sequence[Token], open_: int, br: Branching
          ) -> list[tuple[int, str]]:
    """Byte offsets and SDL for the probe: ``begin`` after the ``{``, ``b<n> 1`` where the
    true branch of conditional ``n`` starts, ``b<n> 0`` after its ``#else``."""
    out = [(tokens[open_].end, f'\n#debug "\\n{TAG} {item_id} begin\\n"\n')]
    for n, body in enumerate(br.bodies):
        out.append((tokens[body - 1].end, f'\n#debug "\\n{TAG} {item_id} b{n} 1\\n"\n'))
        if n in br.elses:
            out.append((tokens[br.elses[n]].end, f'\n#debug "\\n{TAG} {item_id} b{n} 0\\n"\n'))
    return out


def taken_branches(runs: Sequence[dict], br: Branching) -> dict[int, bool] | None:
    """Which branch of each conditional every run took (True: the condition's), or None when
    runs differ or there is none.  A conditional without a mark was false with no ``#else``,
    or inside a branch not taken (then it does not matter)."""
    seen = []
    for run in runs:
        taken = {}
        for n in range(len(br.starts)):
            values = run.get(f"b{n}", [])
            taken[n] = bool(values) and values[-1] == 1.0
        seen.append(taken)
    if not seen or any(s != seen[0] for s in seen[1:]):
        return None
    return seen[0]


def resolve(tokens: Sequence[Token], open_: int, close: int, br: Branching,
            taken: dict[int, bool]) -> list[Token]:
    """The block's tokens from ``{`` to ``}`` with the branches POV-Ray did not take, and
    every directive and condition, left out."""
    drop: set[int] = set()
    for n, start in enumerate(br.starts):
        end = br.ends[n]
        other = br.elses.get(n)
        drop.update(range(start, br.bodies[n]))  # #if (condition)
        drop.add(end)
        if other is not None:
            drop.add(other)
        if taken.get(n):
            if other is not None:
                drop.update(range(other, end))
        else:
            drop.update(range(br.bodies[n], other if other is not None else end))
    return [tokens[open_], *(tokens[i] for i in range(open_ + 1, close) if i not in drop),
            tokens[close]]
