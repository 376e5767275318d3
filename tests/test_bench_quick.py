"""Every benchmark in ``bench/`` runs with ``--quick`` (tiny sizes, seconds), so a bench that
breaks fails the suite instead of rotting until someone runs ``make bench``.

A new ``bench/bench_*.py`` is picked up by itself; it must take ``--quick`` and print its
JSON result first.  The benches that render are marked ``povray`` (``make check`` hides
POV-Ray, so a wrong entry in ``NO_POVRAY`` fails there).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BENCHES = sorted((REPO / "bench").glob("bench_*.py"))
#: the benches that run no POV-Ray (synthetic images, weights only)
NO_POVRAY = {"bench_weights.py", "bench_compose.py", "bench_inspect.py"}


def _param(path: Path):
    marks = () if path.name in NO_POVRAY else (pytest.mark.povray, pytest.mark.timeout(600))
    return pytest.param(path, id=path.stem, marks=marks)


def test_every_bench_is_found():
    names = {p.name for p in BENCHES}
    assert {"bench_bake.py", "bench_compose.py", "bench_weights.py"} <= names
    assert names >= NO_POVRAY  # no stale entry


@pytest.mark.parametrize("bench", [_param(p) for p in BENCHES])
def test_bench_quick_runs(bench: Path, tmp_path: Path):
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # whatever a bench leaves, it leaves here
    proc = subprocess.run([sys.executable, str(bench), "--quick"], cwd=REPO, env=env,
                          capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=540)
    assert proc.returncode == 0, f"{bench.name} --quick failed:\n{proc.stderr[-3000:]}"
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    result, _ = json.JSONDecoder().raw_decode(proc.stdout.lstrip())
    assert isinstance(result, dict) and result, proc.stdout[:500]
