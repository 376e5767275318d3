"""Hostile inputs for every command: the one case list of ``tests/test_bad_inputs.py`` and of
``scripts/bad_inputs_table.py`` (which writes ``docs/bad-inputs.md``).

Every case must exit non-zero with one line ``povsky: error: ...`` that names the option (or
the file), never a traceback, and never start POV-Ray: :func:`run_case` refuses renders, so a
value checked only after rendering starts fails the case.  Commands that take a bake directory
get a synthetic one (random images and a manifest, :func:`synthetic.make_bake`), commands that
take a scene a tiny one, and every case asks for tiny images in case a check is missing.

Placeholders in the command lines: ``{tmp}`` the work folder, ``{bake}`` the synthetic bake,
``{scene}`` a tiny scene, ``{folder}`` a folder, ``{notes}`` a plain text file, ``{binary}``
random bytes, ``{latin1}`` a CSV that is not UTF-8, ``{nan_csv}`` a CSV with b = nan,
``{csv}`` a good ``time,b`` CSV, ``{writes_abs}`` / ``{writes_up}`` scenes that ``#fopen`` a
file outside their folder (an absolute name, ``../``) for ``append`` at line 3, ``{huge}`` a
100 MB (sparse) file, ``{userdir}`` a folder of the user's (notes, a manifest and
``sdl/room.pov`` of their own), ``{images_file}`` and ``{logs_file}`` folders with a file named
``images`` / ``logs``, ``{images_link}`` one whose ``images`` is a symbolic link.  A case's
``fault`` names a failure injected while it runs (:data:`FAULTS`: a full disk, a file too
large, a read-only file system...).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shlex
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from unittest import mock

from click.testing import CliRunner, Result
from synthetic import make_bake

SCENE = """#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { location <0, 1.2, -3> look_at <0, 0.6, 0> angle 70 }
light_source { <2, 4, -3> rgb 1 }
plane { y, 0 pigment { rgb 0.6 } }
sphere { <0, 0.5, 0>, 0.5 pigment { rgb <0.9, 0.3, 0.2> } }
"""


@dataclass(frozen=True)
class Case:
    """One hostile command line: what it is, its arguments, what the message must name."""

    name: str
    line: str  # the arguments after ``povsky``, with placeholders
    names: str  # the option or file the one-line message must name
    fault: str | None = None

    @property
    def id(self) -> str:
        return self.name.replace(" ", "-")

    def argv(self, paths: dict[str, str]) -> list[str]:
        return [word.format(**paths) for word in shlex.split(self.line)]


def _cases(command: str, base: str, rows: list[tuple]) -> list[Case]:
    """Cases of one command: ``(name, extra arguments, names[, fault])`` after ``base``."""
    return [Case(row[0], f"{command} {base} {row[1]}".strip(), row[2], *row[3:])
            for row in rows]


TINY = "--size 8x6 --quiet"
R = "{scene} -o {tmp}/r.exr " + TINY  # a render's other arguments
STILL = "{bake} --no-sun"
DAY = "--date 2026-06-21 --lat 39.95 --lon -75.19 --tz America/New_York"

CASES: list[Case] = [
    *_cases("basis", "", [
        ("basis negative order", "--order -1", "--order"),
        ("basis order too high", "--order 100", "--order"),
        ("basis order not a number", "--order two", "--order"),
        ("basis unknown directions", "--directions bogus", "--directions"),
        ("basis unknown sky model", "--sky-model cie:99", "--sky-model"),
        ("basis empty sky model", "--sky-model ''", "--sky-model"),
        ("basis unknown fit", "--fit bogus", "--fit"),
    ]),
    *_cases("inspect", "", [
        ("inspect missing scene", "{tmp}/missing.pov", "missing.pov"),
        ("inspect a folder as scene", "{folder}", "folder"),
        ("inspect missing library path", "{scene} -L {tmp}/nowhere", "-L"),
        ("inspect a file as library path", "{scene} -L {notes}", "-L"),
        ("inspect unknown lights mode", "{scene} --lights bogus", "--lights"),
        ("inspect unknown scene-sun mode", "{scene} --scene-sun bogus", "--scene-sun"),
        ("inspect without a scene", "", "SCENE"),
    ]),
    *_cases("render", R, [
        ("render sun azimuth nan", "--sun nan,30", "--sun"),
        ("render sun azimuth inf", "--sun inf,30", "--sun"),
        ("render sun empty pair", "--sun ,", "--sun"),
        ("render sun elevation above 90", "--sun 180,95", "--sun"),
        ("render cloudiness nan", "--sun 180,30 --cloudiness nan", "--cloudiness"),
        ("render cloudiness above 1", "--sun 180,30 --cloudiness 2", "--cloudiness"),
        ("render zero width", "--sun 180,30 --size 0x6", "--size"),
        ("render empty size", "--sun 180,30 --size ''", "--size"),
        ("render unknown quality", "--sun 180,30 --quality ultra", "--quality"),
        ("render radiosity count nan", "--sun 180,30 --radiosity count=nan", "--radiosity"),
        ("render radiosity count negative", "--sun 180,30 --radiosity count=-5", "--radiosity"),
        ("render radiosity count huge", "--sun 180,30 --radiosity count=1e9", "--radiosity"),
        ("render radiosity error_bound inf", "--sun 180,30 --radiosity error_bound=inf",
         "--radiosity"),
        ("render radiosity fractional count", "--sun 180,30 --radiosity nearest_count=2.5",
         "--radiosity"),
        ("render radiosity unknown key", "--sun 180,30 --radiosity bogus=1", "--radiosity"),
        ("render radiosity empty", "--sun 180,30 --radiosity ''", "--radiosity"),
        ("render supersample zero", "--sun 180,30 --supersample 0", "--supersample"),
        ("render order too high", "--sun 180,30 --order 99", "--order"),
        ("render sky poly order not a number", "--sun 180,30 --sky poly:x", "--sky"),
        ("render empty north", "--sun 180,30 --north ''", "--north"),
        ("render zero up vector", "--sun 180,30 --up 0,0,0", "--up"),
        ("render up with nan", "--sun 180,30 --up nan,1,0", "--up"),
        ("render unknown directions", "--sun 180,30 --directions ''", "--directions"),
        ("render zero jobs", "--sun 180,30 --jobs 0", "--jobs"),
        ("render missing sun", "", "--sun"),
        ("render library path is a file", "--sun 180,30 -L {notes}", "-L"),
        ("render size above the limit", "--sun 180,30 --size 20000x20000", "16384"),
        ("render size times supersample above the limit",
         "--sun 180,30 --size 16384x16384 --supersample 8", "--supersample"),
    ]),
    *_cases("render", "", [
        ("render missing scene", "{tmp}/missing.pov --sun 180,30 -o {tmp}/r.exr " + TINY,
         "missing.pov"),
        ("render output not exr", "{scene} --sun 180,30 -o {tmp}/r.png " + TINY, "r.png"),
        ("render output is a folder", "{scene} --sun 180,30 -o {folder} " + TINY, "-o"),
        ("render output in unwritable place",
         "{scene} --sun 180,30 -o /proc/povsky-test/r.exr " + TINY, "/proc/povsky-test"),
    ]),
    *_cases("bake", "", [
        ("bake missing scene", "{tmp}/missing.pov " + TINY, "missing.pov"),
        ("bake a folder as scene", "{folder} " + TINY, "is a folder, not a scene file"),
        ("bake empty time zone", "{scene} --tz '' " + TINY, "--tz"),
        ("bake empty date", "{scene} --date '' " + TINY, "--date"),
        ("bake latitude nan", "{scene} --lat nan " + TINY, "--lat"),
        ("bake tolerance nan", "{scene} --tolerance nan " + DAY + " " + TINY, "--tolerance"),
        ("bake tolerance without request", "{scene} --tolerance 0.1 " + TINY, "--tolerance"),
        ("bake key tolerance zero", "{scene} --key-tolerance 0 " + DAY + " " + TINY,
         "--key-tolerance"),
        ("bake negative sun key spacing", "{scene} --sun-key-spacing -5 " + DAY + " " + TINY,
         "--sun-key-spacing"),
        ("bake max order too high", "{scene} --tolerance 0.1 --max-order 99 " + DAY + " " + TINY,
         "--max-order"),
        ("bake out is a file", "{scene} --out {notes} " + TINY, "--out"),
        ("bake missing library path", "{scene} -L {tmp}/nowhere " + TINY, "-L"),
        ("bake rewritten scene too large", "{scene} " + TINY, "scene.pov", "efbig-scene"),
        ("bake disk full", "{scene} " + TINY, "scene.pov", "enospc"),
        ("bake out holds a user's files", "{scene} --out {userdir} " + TINY, "userdir"),
        ("bake out has a file named images", "{scene} --out {images_file} " + TINY,
         "images"),
        ("bake out has a file named logs", "{scene} --out {logs_file} " + TINY, "logs"),
        ("bake out has images as a symlink", "{scene} --out {images_link} " + TINY,
         "symbolic link"),
        ("bake out holds another scene's bake", "{scene} --out {bake} " + TINY, "--force"),
        ("bake size needs more memory than the machine",
         "{scene} --size 16384x16384 --quiet", "--size"),
        ("bake scene writes an absolute file", "{writes_abs} " + TINY, "writes_abs.pov:3"),
        ("bake scene writes a file in ../", "{writes_up} " + TINY, "writes_up.pov:3"),
    ]),
    *_cases("plan", "", [
        ("plan scene writes an absolute file", "{writes_abs} " + TINY, "writes_abs.pov:3"),
    ]),
    *_cases("render", "", [
        ("render scene writes an absolute file",
         "{writes_abs} --sun 180,30 -o {tmp}/r.exr " + TINY, "writes_abs.pov:3"),
    ]),
    *_cases("animate", "", [
        ("animate scene writes a file in ../", "{writes_up} -o {tmp}/day.mp4 " + TINY,
         "writes_up.pov:3"),
    ]),
    *_cases("plan", "{scene}", [
        ("plan step nan", "--step nan " + TINY, "--step"),
        ("plan step zero", "--step 0 " + TINY, "--step"),
        ("plan start not a time", "--start 25:61 " + TINY, "--start"),
        ("plan start skipped by the DST change",
         "--date 2026-03-08 --tz America/New_York --start 02:30 " + TINY, "--start"),
        ("plan cloudiness nan", "--cloudiness nan " + TINY, "--cloudiness"),
        ("plan cloudiness binary file", "--cloudiness {binary} " + TINY, "--cloudiness"),
        ("plan cloudiness not utf-8", "--cloudiness {latin1} " + TINY, "--cloudiness"),
        ("plan cloudiness folder", "--cloudiness {folder} " + TINY, "--cloudiness"),
        ("plan sun tolerance inf", "--sun-tolerance inf " + TINY, "--sun-tolerance"),
        ("plan order and tolerance", "--order 2 --tolerance 0.1 " + TINY, "--order"),
        ("plan key times over several days",
         "--basis keytimes --dates 2026-06-21,2026-12-21 " + TINY, "--basis"),
        ("plan key times with the complete basis", "--basis keytimes --full " + DAY + " "
         + TINY, "--basis"),
        ("plan key times without the sun", "--basis keytimes --no-sun " + DAY + " " + TINY,
         "--basis"),
        ("plan unknown basis", "--basis best " + TINY, "--basis"),
        ("plan full basis needs more memory than the machine",
         "--size 16384x16384 --full --quiet", "--size"),
    ]),
    *_cases("plan", "", [
        ("plan missing scene", "{tmp}/missing.pov " + TINY, "missing.pov"),
    ]),
    *_cases("weights", "{bake}", [
        ("weights empty time zone", "--tz ''", "--tz"),
        ("weights unknown time zone", "--tz Mars/Olympus", "--tz"),
        ("weights time zone offset out of range", "--tz UTC+99", "--tz"),
        ("weights empty date", "--date ''", "--date"),
        ("weights impossible date", "--date 2026-02-30", "--date"),
        ("weights latitude nan", "--lat nan", "--lat"),
        ("weights latitude out of range", "--lat 95", "--lat"),
        ("weights longitude inf", "--lon inf", "--lon"),
        ("weights empty latitude", "--lat ''", "--lat"),
        ("weights step inf", "--step inf", "--step"),
        ("weights start after end", "--start 15:00 --end 09:00", "--start"),
        ("weights cloudiness binary file", "--cloudiness {binary}", "--cloudiness"),
        ("weights cloudiness csv with nan", "--cloudiness {nan_csv}", "nan.csv"),
        ("weights cloudiness empty", "--cloudiness ''", "--cloudiness"),
        ("weights lamps nan", "--lamps nan", "--lamps"),
        ("weights lamps negative", "--lamps -1", "--lamps"),
        ("weights cloudiness from /dev/zero", "--cloudiness /dev/zero", "/dev/zero"),
        ("weights cloudiness file too large", "--cloudiness {huge}", "huge.csv"),
        ("weights latitude without longitude", "--lat 27.7 --tz Asia/Kathmandu", "--lon"),
        ("weights longitude without latitude", "--lon 85.3", "--lat"),
        ("weights time zone without a place", "--tz Asia/Kathmandu", "--tz"),
        ("weights time zone offset past -12", "--tz UTC-12:01", "--tz"),
        ("weights date past the sun model", "--date 9999-12-31", "--date"),
        ("weights date before year one in UTC",
         "--date 0001-01-01 --lat -14 --lon 170 --tz UTC+14", "--date"),
        ("weights step past the whole day", "--date 2026-06-21 --step 2000", "--step"),
    ]),
    *_cases("weights", "{bake}", [  # weather files, several days, per-frame skies
        ("weights missing weather file", "--weather {tmp}/nowhere.epw", "--weather"),
        ("weights folder as weather file", "--weather {folder}", "--weather"),
        ("weights text file as weather file", "--weather {notes}", "--weather"),
        ("weights binary file as weather file", "--weather {binary}", "--weather"),
        ("weights weather and cloudiness", "--weather {notes} --cloudiness 0.5", "--weather"),
        ("weights to before from", "--from 2026-06-07 --to 2026-06-01", "--from"),
        ("weights date and from", "--date 2026-06-21 --from 2026-06-01 --to 2026-06-02",
         "--date"),
        ("weights range over a year", "--from 2026-01-01 --to 2027-06-01", "--to"),
        ("weights bad dates", "--dates 2026-06-21,June", "--dates"),
        ("weights impossible date in dates", "--dates 2026-02-30", "--dates"),
        ("weights unknown per-frame sky", "--sky-model cie:99 " + DAY, "--sky-model"),
    ]),
    *_cases("weights", "", [
        ("weights missing bake", "{tmp}/nobake", "nobake"),
        ("weights scene file as bake", "{scene}", "scene.pov"),
    ]),
    *_cases("still", STILL, [
        ("still word as cloudiness with sun", "--sun 180,30 --cloudiness cloudy -o {tmp}/o.png",
         "--cloudiness"),
        ("still csv cloudiness with sun", "--sun 180,30 --cloudiness {csv} -o {tmp}/o.png",
         "--cloudiness"),
        ("still sun nan", "--sun nan,30 -o {tmp}/o.png", "--sun"),
        ("still sun empty", "--sun '' -o {tmp}/o.png", "--sun"),
        ("still exposure nan", "--sun 180,30 --exposure nan -o {tmp}/o.png", "--exposure"),
        ("still exposure inf", "--sun 180,30 --exposure inf -o {tmp}/o.png", "--exposure"),
        ("still exposure empty", "--sun 180,30 --exposure '' -o {tmp}/o.png", "--exposure"),
        ("still exposure huge", "--sun 180,30 --exposure 5000 -o {tmp}/o.png", "--exposure"),
        ("still lamps nan", "--sun 180,30 --lamps nan -o {tmp}/o.png", "--lamps"),
        ("still lamps negative", "--sun 180,30 --lamps -1 -o {tmp}/o.png", "--lamps"),
        ("still sun and time", "--sun 180,30 --time 12:00 -o {tmp}/o.png", "--sun"),
        ("still neither sun nor time", "-o {tmp}/o.png", "--sun"),
        ("still time not a time", "--time 25:00 -o {tmp}/o.png", "--time"),
        ("still empty time", "--time '' -o {tmp}/o.png", "--time"),
        ("still empty time zone", "--time 12:00 --tz '' -o {tmp}/o.png", "--tz"),
        ("still empty date", "--time 12:00 --date '' -o {tmp}/o.png", "--date"),
        ("still cloudiness not utf-8", "--time 12:00 --cloudiness {latin1} -o {tmp}/o.png",
         "--cloudiness"),
        ("still output not png or exr", "--sun 180,30 -o {tmp}/o.txt", "o.txt"),
        ("still output is a folder", "--sun 180,30 -o {folder}", "-o"),
        ("still output under a file", "--sun 180,30 -o {notes}/sub/o.png", "-o"),
        ("still output in unwritable place", "--sun 180,30 -o /proc/povsky-test/o.png",
         "/proc/povsky-test"),
        ("still missing output", "--sun 180,30", "--output"),
        ("still disk full", "--sun 180,30 -o {tmp}/o.png", "o.png", "enospc"),
        ("still file too large", "--sun 180,30 -o {tmp}/o.exr", "o.exr", "efbig"),
        ("still read-only file system", "--sun 180,30 -o {tmp}/o.png", "o.png", "erofs"),
        ("still folder not writable", "--sun 180,30 -o {tmp}/o.png", "o.png", "eacces"),
        ("still output replaces a basis image", "--sun 180,30 -o {bake}/images/sky00.exr",
         "sky00.exr"),
        ("still output into the bake's sdl folder", "--sun 180,30 -o {bake}/sdl/o.png",
         "sdl/o.png"),
    ]),
    *_cases("still", STILL + " --sun 180,30", [  # daylighting outputs, per-frame skies
        ("still falsecolor range reversed", "--falsecolor --falsecolor-range 100,1 -o {tmp}/o.png",
         "--falsecolor-range"),
        ("still falsecolor range nan", "--falsecolor --falsecolor-range nan,10 -o {tmp}/o.png",
         "--falsecolor-range"),
        ("still falsecolor range without falsecolor", "--falsecolor-range 1,10 -o {tmp}/o.png",
         "--falsecolor"),
        ("still falsecolor range of 600 decades",
         "--falsecolor --falsecolor-range 1e-300,1e300 -o {tmp}/o.png", "--falsecolor-range"),
        ("still exr in unwritable place", "--exr /proc/povsky-test/o.exr -o {tmp}/o.png",
         "/proc/povsky-test"),
        ("still unknown per-frame sky", "--sky-model cie:0 -o {tmp}/o.png", "--sky-model"),
        ("still weather with a sun position", "--weather {notes} -o {tmp}/o.png", "--weather"),
    ]),
    *_cases("still", "", [
        ("still missing bake", "{tmp}/nobake --sun 180,30 -o {tmp}/o.png", "nobake"),
        ("still folder without manifest", "{folder} --sun 180,30 -o {tmp}/o.png", "folder"),
    ]),
    *_cases("animate", STILL + " --quiet", [
        ("animate fps nan", "--fps nan -o {tmp}/day.mp4", "--fps"),
        ("animate fps zero", "--fps 0 -o {tmp}/day.mp4", "--fps"),
        ("animate exposure nan", "--exposure nan -o {tmp}/day.mp4", "--exposure"),
        ("animate lamps inf", "--lamps inf -o {tmp}/day.mp4", "--lamps"),
        ("animate empty time zone", "--tz '' -o {tmp}/day.mp4", "--tz"),
        ("animate output not mp4", "-o {tmp}/day.png", "day.png"),
        ("animate frames dir is a file", "--frames-dir {notes} -o {tmp}/day.mp4",
         "--frames-dir"),
        ("animate full with a bake", "--full -o {tmp}/day.mp4", "--full"),
        ("animate disk full", "-o {tmp}/day.mp4", "day.mp4", "enospc"),
        ("animate fps huge", "--fps 1000000 -o {tmp}/day.mp4", "--fps"),
        ("animate fps tiny", "--fps 1e-300 -o {tmp}/day.mp4", "--fps"),
        ("animate fps 1e300", "--fps 1e300 -o {tmp}/day.mp4", "--fps"),
        ("animate output into the bake's images", "-o {bake}/images/day.mp4", "-o"),
        ("animate frames dir in the bake's images", "--frames-dir {bake}/images "
         "-o {tmp}/day.mp4", "--frames-dir"),
        ("animate falsecolor range of 600 decades",
         "--falsecolor --falsecolor-range 1e-300,1e300 -o {tmp}/day.mp4", "--falsecolor-range"),
    ]),
    *_cases("animate", "", [
        ("animate missing scene", "{tmp}/missing.pov -o {tmp}/day.mp4 " + TINY, "missing.pov"),
    ]),
    *_cases("view", "{bake}", [
        ("view port out of range", "--port 70000", "--port"),
        ("view port not a number", "--port http", "--port"),
        ("view empty host", "--host ''", "--host"),
        ("view impossible date", "--date 2026-02-30", "--date"),
        ("view latitude nan", "--lat nan", "--lat"),
        ("view bake settings with a bake directory", "--size 8x6", "--size"),
    ]),
    *_cases("view", "", [
        ("view missing bake", "{tmp}/nobake", "nobake"),
    ]),
    *_cases("report", "{scene} --size 8x6 --orders 1 --qualities draft --quiet", [
        ("report orders not numbers", "--orders 1,x", "--orders"),
        ("report frames beyond one a minute", "--frames 100000", "--frames"),
        ("report order too high", "--orders 99", "--orders"),
        ("report unknown quality", "--qualities draft,ultra", "--qualities"),
        ("report sun nan", "--suns nan,30", "--suns"),
        ("report no sun", "--suns ';'", "--suns"),
        ("report partly cloudy nan", "--partly-cloudy nan", "--partly-cloudy"),
        ("report partly cloudy above 1", "--partly-cloudy 3", "--partly-cloudy"),
        ("report zero frames", "--frames 0", "--frames"),
        ("report out is a file", "--out {notes}", "--out"),
        ("report zero jobs", "--jobs 0", "--jobs"),
        ("report unknown sky model", "--sky-model bogus", "--sky-model"),
        ("report sun key spacing nan", "--sun-key-spacing nan", "--sun-key-spacing"),
    ]),
    *_cases("report", "", [
        ("report missing scene", "{tmp}/missing.pov --size 8x6 --quiet", "missing.pov"),
    ]),
]


def make_workspace(root: Path) -> dict[str, str]:
    """The files the cases use, under ``root``; returns the placeholders' values."""
    root.mkdir(parents=True, exist_ok=True)
    bake, _ = make_bake(root / "b")  # its scene (b/scene.pov) is missing: no sun renders
    (root / "scene.pov").write_text(SCENE)
    (root / "folder").mkdir()
    (root / "notes.txt").write_text("not a folder\n")
    (root / "random.bin").write_bytes(bytes(range(256)) * 4)
    (root / "latin1.csv").write_bytes("time,b\n08:00,0.5\n# caf\xe9\n".encode("latin-1"))
    (root / "nan.csv").write_text("time,b\n08:00,nan\n09:00,0.5\n")
    (root / "b.csv").write_text("time,b\n08:00,0.5\n16:00,1\n")
    for name, target in (("writes_abs", root / "outside" / "x.txt"), ("writes_up", "../x.txt")):
        lines = SCENE.splitlines(keepends=True)
        lines[2:2] = [f'#fopen F "{target}" append\n', '#write (F, "x")\n', "#fclose F\n"]
        (root / f"{name}.pov").write_text("".join(lines))
    with open(root / "huge.csv", "wb") as handle:  # sparse: 100 MB that take no disk
        handle.truncate(100 << 20)
    user = root / "userdir"  # a user's folder: nothing of povsky's
    (user / "Documents").mkdir(parents=True)
    (user / "sdl").mkdir()
    (user / "images").mkdir()
    (user / "notes.txt").write_text("my notes\n")
    (user / "manifest.json").write_text('{"my": "own manifest"}\n')
    (user / "sdl" / "room.pov").write_text("// mine\n")
    (user / "images" / "thesis.partial.docx").write_text("three years of work\n")
    for name in ("images", "logs"):  # a file where povsky keeps a folder
        (root / f"{name}_file").mkdir()
        (root / f"{name}_file" / name).write_text("a file\n")
    (root / "images_link").mkdir()
    (root / "elsewhere").mkdir()
    (root / "images_link" / "images").symlink_to(root / "elsewhere")
    return {"tmp": str(root), "bake": str(bake), "scene": str(root / "scene.pov"),
            "folder": str(root / "folder"), "notes": str(root / "notes.txt"),
            "binary": str(root / "random.bin"), "latin1": str(root / "latin1.csv"),
            "nan_csv": str(root / "nan.csv"), "csv": str(root / "b.csv"),
            "writes_abs": str(root / "writes_abs.pov"), "writes_up": str(root / "writes_up.pov"),
            "huge": str(root / "huge.csv"), "userdir": str(user),
            "images_file": str(root / "images_file"), "logs_file": str(root / "logs_file"),
            "images_link": str(root / "images_link")}


# --------------------------------------------------------------------------------------------
# faults


def _raise(code: int) -> Callable:
    def fail(*args, **kwargs):
        raise OSError(code, os.strerror(code))

    return fail


def _scene_write(code: int) -> Callable:
    real = Path.write_bytes

    def write_bytes(self, data):  # the rewritten scene is written as bytes
        if self.suffix == ".pov":
            raise OSError(code, os.strerror(code))
        return real(self, data)

    return write_bytes


#: Failures injected while a case runs: a full disk when a finished file is renamed into
#: place, a file too large for the file system (the rewritten scene, or an image), a
#: read-only file system or a folder without write permission for the temporary file.
FAULTS: dict[str, Callable[[], contextlib.AbstractContextManager]] = {
    "enospc": lambda: mock.patch("povsky.atomic.os.replace", _raise(errno.ENOSPC)),
    "efbig": lambda: mock.patch("povsky.atomic.os.replace", _raise(errno.EFBIG)),
    "efbig-scene": lambda: mock.patch.object(Path, "write_bytes", _scene_write(errno.EFBIG)),
    "erofs": lambda: mock.patch("povsky.atomic.tempfile.mkstemp", _raise(errno.EROFS)),
    "eacces": lambda: mock.patch("povsky.atomic.tempfile.mkstemp", _raise(errno.EACCES)),
}


class RenderStartedError(AssertionError):
    """A case reached POV-Ray: an input was checked only after rendering began."""


@contextlib.contextmanager
def no_renders() -> Iterator[None]:
    def refuse(self, job, progress=None):
        raise RenderStartedError(f"povray was started for {job}")

    with mock.patch("povsky.pov.runner.LocalRunner._run_one", refuse):
        yield


def run_case(case: Case, paths: dict[str, str]) -> Result:
    """Run ``povsky`` in-process with the case's arguments (no render may start)."""
    from povsky.cli import main

    with contextlib.ExitStack() as stack:
        stack.enter_context(no_renders())
        if case.fault:
            stack.enter_context(FAULTS[case.fault]())
        return CliRunner().invoke(main, case.argv(paths), prog_name="povsky")


def message_lines(result: Result) -> list[str]:
    """The non-blank lines the command printed, warnings left out."""
    text = result.stdout + result.stderr
    return [line for line in text.splitlines()
            if line.strip() and not line.startswith("povsky: warning:")]


def problems(case: Case, result: Result) -> list[str]:
    """What is wrong with a case's outcome (empty: it failed cleanly, naming what it must)."""
    out = []
    text = result.stdout + result.stderr
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        out.append(f"raised {type(result.exception).__name__}: {result.exception}")
    if result.exit_code == 0:
        out.append("exit status 0")
    if "Traceback" in text:
        out.append("a traceback in the output")
    lines = message_lines(result)
    if len(lines) != 1 or not lines[0].startswith("povsky: error: "):
        out.append(f"not one 'povsky: error:' line: {lines!r}")
    if case.names not in text:
        out.append(f"the message does not name {case.names!r}")
    return out


def workspace() -> contextlib.AbstractContextManager[str]:
    """A temporary folder for :func:`make_workspace` (for the table script)."""
    return tempfile.TemporaryDirectory(prefix="povsky-bad-inputs-")
