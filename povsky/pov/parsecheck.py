"""When a render fails to parse: whose error is it, and where is it in the *user's* files.

povray parses povsky's copy of the scene (:mod:`povsky.pov.rewrite`) from the bake's ``sdl/``
folder, so its messages name the copies (``scene.pov``, ``povsky_ext/0/x.inc``,
``povsky_main.pov``) or the ``povsky_lib/N`` links (:mod:`povsky.pov.safepaths`).  The copies
keep the user's line numbers, so :func:`to_user_paths` only renames files.

Whether the user's scene itself parses is asked of POV-Ray, only after a failure (a
successful bake pays nothing): :func:`original_parse_error` parses the untouched original
(linked under an ASCII name, the scene's folder and ``+L`` paths as library paths) and stops
at a marker after the last line, so no pixel is rendered.  A parse error there is the user's
to fix, at their file and line; none means povsky's rewrite broke the scene.
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from povsky.pov import confine
from povsky.pov.runner import povray_binary
from povsky.pov.safepaths import LINK_DIR, library_links

_MARK = "povsky parse check: end of scene"
#: a parse error, not one of POV-Ray's "Possible Parse Error" warnings
_REAL_PARSE_ERROR = re.compile(r"(?<!Possible )Parse Error")
_ERROR_LINE = re.compile(r"File '([^']+)' line (\d+): (?:Possible )?Parse Error: ?(.*)")


def to_user_paths(text: str, names: Mapping[str, Path],
                  links: Sequence[Path] = ()) -> str:
    """``text`` with every copy's name replaced by its user file, and ``povsky_lib/N/...``
    by the directory it links to (``links[N]``)."""
    def user(name: str) -> str | None:
        if name in names:
            return str(names[name])
        m = re.match(rf"{LINK_DIR}/(\d+)/(.+)$", name)
        if m and int(m.group(1)) < len(links):
            return str(Path(links[int(m.group(1))]) / m.group(2))
        return None

    def file_line(m: re.Match) -> str:
        found = user(m.group(1))
        return m.group(0) if found is None else f"{found}:{m.group(2)}"

    def quoted(m: re.Match) -> str:
        found = user(m.group(1))
        return m.group(0) if found is None else f"File '{found}'"

    text = re.sub(r"(?<![\w/.-])([\w./+-]+\.\w+):(\d+)", file_line, text)
    return re.sub(r"File '([^']+)'", quoted, text)


def _povray(binary: str | None, args: list[str], cwd: Path, timeout: float = 120) -> str:
    cmd = [binary or povray_binary(), *args, "-D", "-F", "+W1", "+H1", "Work_Threads=1"]
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, errors="replace",
                              check=False, preexec_fn=confine.child_setup([cwd]),
                              stdin=subprocess.DEVNULL, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        return f"{exc.stdout or ''}\n{exc.stderr or ''}\n(timed out)"
    return proc.stdout + "\n" + proc.stderr


def _parses_as_main(binary: str | None, links: list[str], work: Path) -> bool:
    text = _povray(binary, ["+Iscene.pov", f"+O{work / 'pixel.png'}", *links], work)
    return (not _REAL_PARSE_ERROR.search(text) and "Fatal error in parser" not in text
            and "(timed out)" not in text)


def original_parse_error(main: Path, library_paths: Sequence[Path],
                         binary: str | None = None) -> str | None:
    """POV-Ray's parse error for the user's untouched scene, as ``file:line: message`` with the
    user's paths, or None when it parses (run in a temporary folder)."""
    main = Path(main).resolve()
    dirs = [main.parent, *[Path(p).resolve() for p in library_paths]]
    with tempfile.TemporaryDirectory(prefix="povsky-parse-") as tmp:
        work = Path(tmp)
        os.symlink(main, work / "scene.pov")
        (work / "check.pov").write_text(
            '#include "scene.pov"\n'
            f'#debug "\\n{_MARK}\\n"\n#error "{_MARK}"\n')
        links = [f"+L{p}" for p in library_links(work, dirs)]
        text = _povray(binary, ["+Icheck.pov", *links], work)
        if f"\n{_MARK}" in text:
            return None
        # included, a scene may parse differently than as the main file (a top-level #local
        # in a #while, measured): confirm with the scene itself as the main file (1 pixel)
        if "Parse Error" in text and _parses_as_main(binary, links, work):
            return None
    m = _ERROR_LINE.search(text)
    if not m:
        tail = [ln.strip() for ln in text.splitlines() if ln.strip()][-3:]
        return f"{main}: POV-Ray cannot parse the scene: " + " | ".join(tail)
    file, line, what = m.groups()
    rest = text[m.end():].lstrip("\r\n").splitlines()
    what = f"{what} {rest[0].strip()}".strip() if rest else what
    names = {"scene.pov": main, "check.pov": main}
    return to_user_paths(f"{file}:{line}: {what}", names, dirs)
