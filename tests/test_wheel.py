"""povsky as a package: a wheel built from the checkout and installed into a fresh virtualenv
outside it bakes and composes the bundled scene, and the README's Python example runs there.

The fresh virtualenv gets the wheel with ``--no-deps``; its dependencies (numpy, OpenImageIO,
...) come from the test's own environment through a ``.pth`` line, which adds those folders
without processing the ``.pth`` files in them, so the checkout's editable install is not on
the path: ``import povsky`` finds only the wheel.
"""

from __future__ import annotations

import re
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

pytestmark = [pytest.mark.povray, pytest.mark.timeout(900)]


def _run(args, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    result = subprocess.run([str(a) for a in args], cwd=cwd, capture_output=True, text=True,
                            timeout=timeout)
    assert result.returncode == 0, f"{args}\n{result.stdout}\n{result.stderr}"
    return result


def _readme_example() -> str:
    text = (REPO / "README.md").read_text()
    section = text[text.index("## From Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path]:
    """(the fresh virtualenv's python, a work folder outside the checkout)."""
    root = tmp_path_factory.mktemp("wheel")
    wheels = root / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", wheels, REPO],
         cwd=root)
    (wheel,) = wheels.glob("povsky-*.whl")
    venv = root / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=root)
    python = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps",
          wheel], cwd=root)
    purelib = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                        cwd=root).stdout.strip())
    (purelib / "zz_povsky_test_deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    work = root / "work"
    work.mkdir()
    return python, work


def test_the_wheel_carries_its_data_and_imports_from_itself(installed):
    python, work = installed
    out = _run([python, "-c", "import povsky, povsky.resources as r; print(povsky.__file__); "
                "print(r.data_dir('templates')); print(r.bundled_scene())"], cwd=work).stdout
    module, templates, scene = out.split()
    venv = python.parent.parent
    for path in (module, templates, scene):
        assert Path(path).is_relative_to(venv), out
    assert (Path(templates) / "sky_sphere.inc").is_file() and Path(scene).is_file()


def test_the_installed_command_bakes_and_composes_the_bundled_scene(installed):
    python, work = installed
    povsky = python.parent / "povsky"
    place = ["--date", "2026-06-21", "--lat", "39.95", "--lon", "-75.19",
             "--tz", "America/New_York"]
    day = _run([povsky, "animate", *place, "--size", "32x24", "--step", "180", "-o",
                "day.mp4", "--quiet"], cwd=work)
    assert (work / "day.mp4").stat().st_size > 0, day.stderr
    assert (work / "interior.povsky" / "manifest.json").is_file()  # beside us, not in the venv
    _run([povsky, "still", "interior.povsky", *place, "--time", "15:00", "-o", "s.png"],
         cwd=work)
    assert (work / "s.png").stat().st_size > 0
    packaged = python.parent.parent.rglob("*.povsky")
    assert list(packaged) == []  # nothing written inside the installed package


def test_the_readme_python_example_runs_from_the_wheel(installed, tmp_path):
    python, _ = installed
    (tmp_path / "example.py").write_text(_readme_example())
    result = _run([python, "example.py"], cwd=tmp_path)
    assert "frames" in result.stdout and "sun az" in result.stdout, result.stdout
    assert re.search(r"\d+/\d+: [\d.]+ s", result.stdout)  # the progress callback was called
    assert (tmp_path / "day.mp4").stat().st_size > 0 and (tmp_path / "still.png").is_file()
    assert result.stderr == ""  # the library prints nothing itself


def test_the_wheel_data_is_the_tracked_files_one_by_one():
    """force-include copies a folder verbatim (no .gitignore applies): a bundled scene's bake
    directory (``scenes/interior.povsky`` after ``make demo``) would ship in the wheel.  So the
    wheel's data is listed file by file, and the list is exactly the tracked files."""
    import tomllib

    if not (REPO / ".git").exists():
        pytest.skip("needs the git checkout's list of tracked files (an sdist has none)")
    config = tomllib.loads((REPO / "pyproject.toml").read_text())
    mapped = config["tool"]["hatch"]["build"]["targets"]["wheel"]["force-include"]
    tracked = subprocess.run(["git", "ls-files", "scenes", "templates"], cwd=REPO, check=True,
                             capture_output=True, text=True).stdout.split()
    assert sorted(mapped) == sorted(tracked)
    assert all(target == f"povsky/{source}" for source, target in mapped.items())
