"""The main file's own ``#local`` statements, which change meaning once it is included.

POV-Ray gives ``#local`` outside every macro of the *main* file the meaning of ``#declare``
(a global identifier), but inside an included file a ``#local`` makes an identifier local
to that file.  povsky's render driver ``#include``\\ s the rewritten main file
(:mod:`povsky.pov.rewrite`), so a scene that counts with ``#declare i = 0;`` and
``#local i = i + 1;`` (POV-Ray's ``meshcam_persp_demo.pov``) stops parsing in the copy:
the new local is made before its value is read, and POV-Ray reports "Cannot assign
uninitialized identifier" (measured with POV-Ray 3.7).  :func:`main_file_locals` finds those
``#local`` directives, so the rewrite can write them as the ``#declare`` they are.
"""

from __future__ import annotations

from collections.abc import Sequence

from povsky.pov.tokenizer import OPENING_DIRECTIVES, Token, TokenKind

__all__ = ["main_file_locals"]


def main_file_locals(tokens: Sequence[Token]) -> list[Token]:
    """The ``#local`` directive tokens of a main file that lie outside every ``#macro``
    body (each ``#if``/``#while``/``#for``/``#switch``/``#macro`` is closed by its ``#end``).
    An unbalanced ``#end`` is ignored (POV-Ray reports it on the user's own file)."""
    found: list[Token] = []
    stack: list[str] = []  # the open sections, innermost last
    macros = 0
    for tok in tokens:
        if tok.kind is not TokenKind.DIRECTIVE:
            continue
        name = str(tok.value)
        if name in OPENING_DIRECTIVES:
            stack.append(name)
            macros += name == "macro"
        elif name == "end":
            if stack and stack.pop() == "macro":
                macros -= 1
        elif name == "local" and not macros:
            found.append(tok)
    return found
