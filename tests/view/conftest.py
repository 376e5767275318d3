"""Shared by the ``povsky view`` tests: one tiny day bake of the bundled interior (64x48,
draft, a frame an hour, partly cloudy so it has its overcast image) and a headless browser."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from povsky import api
from povsky.resources import bundled_scene

PLACE = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
SIZE = "64x48"


@pytest.fixture(scope="session")
def day_bake(tmp_path_factory) -> Path:
    """The bundled interior baked for PLACE's day, b = 0.5, a frame an hour."""
    if shutil.which("povray") is None:
        pytest.skip("POV-Ray is not installed (make setup installs it)")
    root = tmp_path_factory.mktemp("view")
    scene = root / "interior.pov"
    shutil.copy(bundled_scene(), scene)
    job = api.bake(scene, size=SIZE, step=60, cloudiness=0.5, basis="steerable", **PLACE)
    return Path(job.directory)


def copy_bake(bake: Path, where: Path) -> Path:
    """A copy of a bake directory (its manifest's files are relative to it)."""
    out = where / bake.name
    shutil.copytree(bake, out, ignore=shutil.ignore_patterns("lock", "logs"))
    return out


def _browser_paths() -> tuple[str, str] | None:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


def browser_or_skip():
    """A headless chromium (software GL) driven by Selenium, or a skip saying why."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed (pip install -e '.[test]')")
    paths = _browser_paths()
    if paths is None:
        pytest.skip("no chromium + chromedriver (make setup installs Debian's chromium and "
                    "chromium-driver when run as root; else apt-get install them)")
    options = webdriver.ChromeOptions()
    # WebGL on SwiftShader (software GL); the page's own compositing on the CPU
    # (--disable-gpu-compositing: ~3x the frame rate in software, bench/bench_view.py)
    for arg in ("--headless=new", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                "--disable-gpu-compositing", "--no-sandbox", "--disable-dev-shm-usage",
                "--window-size=1200,900"):
        options.add_argument(arg)
    options.binary_location = paths[0]
    for attempt in range(3):  # a loaded machine sometimes loses a chromium start-up
        try:
            # TMPDIR short: chromium's unix sockets must have paths under ~108 bytes
            driver = webdriver.Chrome(options=options, service=Service(
                paths[1], env={**os.environ, "TMPDIR": "/tmp"}))
            break
        except Exception as exc:  # the browser cannot start: say so, do not hide it as a pass
            if attempt == 2:
                out = subprocess.run([paths[0], "--version"], capture_output=True, text=True)
                pytest.skip(f"chromium ({out.stdout.strip()}) does not start headless "
                            f"(3 tries): {exc}")
            time.sleep(2.0)
    driver.set_script_timeout(400)
    return driver


@pytest.fixture
def browser():
    driver = browser_or_skip()
    yield driver
    driver.quit()
