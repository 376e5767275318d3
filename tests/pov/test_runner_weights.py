"""The local runner's job weights: radiosity renders one to a slot, radiosity-off batches
several to a slot (:attr:`povsky.pov.runner.RenderJob.weight`), started in order as they fit.

A stand-in povray records when each job ran; the intervals show how many ran at once."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from povsky.pov.runner import LIGHT_JOB_NICENESS, LocalRunner, RenderJob

pytestmark = pytest.mark.timeout(120)

_FAKE = """#!/bin/sh
name=$(basename "$1" .ini)
echo "start $name $(date +%s.%N)" >> times.log
sleep {sleep}
echo x > "$name.exr"
echo "end $name $(date +%s.%N)" >> times.log
echo 'POV-Ray finished' >&2
"""


def _runner(tmp_path: Path, jobs: int, sleep: float = 0.4) -> LocalRunner:
    script = tmp_path / "fake-povray"
    script.write_text(_FAKE.format(sleep=sleep))
    script.chmod(0o755)
    return LocalRunner(jobs, binary=str(script))


def _jobs(tmp_path: Path, spec: list[tuple[str, float]]) -> list[RenderJob]:
    out = []
    for name, weight in spec:
        (tmp_path / f"{name}.ini").write_text("\n")
        out.append(RenderJob(key=name, label=name, ini=Path(f"{name}.ini"), cwd=tmp_path,
                             output=tmp_path / f"{name}.exr", log=tmp_path / f"{name}.log",
                             weight=weight))
    return out


def _intervals(tmp_path: Path) -> dict[str, list[float]]:
    spans: dict[str, list[float]] = {}
    for line in (tmp_path / "times.log").read_text().splitlines():
        what, name, when = line.split()
        spans.setdefault(name, [0.0, 0.0])[what == "end"] = float(when)
    return spans


def _most_at_once(spans: dict[str, list[float]], weights: dict[str, float]) -> tuple[float, int]:
    """The largest weight sum and job count running at one moment (at each start)."""
    most_weight, most_jobs = 0.0, 0
    for start, _ in spans.values():
        live = [n for n, (s, e) in spans.items() if s <= start < e]
        most_weight = max(most_weight, sum(weights[n] for n in live))
        most_jobs = max(most_jobs, len(live))
    return most_weight, most_jobs


def test_quarter_slot_jobs_run_four_to_a_slot(tmp_path):
    spec = [(f"light{i}", 0.25) for i in range(10)]
    results = list(_runner(tmp_path, 2, sleep=2.0).run(_jobs(tmp_path, spec)))
    assert len(results) == 10 and all(r.ok for r in results)
    weight, count = _most_at_once(_intervals(tmp_path), dict(spec))
    assert count == 8 and weight <= 2.0 + 1e-9  # eight side by side, never the tenth too


def test_light_jobs_wait_until_a_heavy_one_leaves_room(tmp_path):
    spec = [("heavy1", 1.0), ("heavy2", 1.0)] + [(f"light{i}", 0.25) for i in range(8)]
    results = list(_runner(tmp_path, 2).run(_jobs(tmp_path, spec)))
    assert len(results) == 10 and all(r.ok for r in results)
    spans = _intervals(tmp_path)
    assert _most_at_once(spans, dict(spec))[0] <= 2.0 + 1e-9
    first_light = min(spans[f"light{i}"][0] for i in range(8))
    assert first_light >= min(spans["heavy1"][1], spans["heavy2"][1]) - 0.05


def test_a_light_job_fills_the_slot_a_heavy_one_leaves(tmp_path):
    """Three heavy jobs on two slots: while the third runs alone, the light ones use the other
    slot (backfilling in order) rather than waiting for it."""
    spec = [("heavy1", 1.0), ("heavy2", 1.0), ("heavy3", 1.0)] + [
        (f"light{i}", 0.25) for i in range(4)]
    results = list(_runner(tmp_path, 2, sleep=2.0).run(_jobs(tmp_path, spec)))
    assert all(r.ok for r in results)
    spans = _intervals(tmp_path)
    third = spans["heavy3"]
    lights = [spans[f"light{i}"] for i in range(4)]
    assert all(s < third[1] for s, _ in lights), "the light jobs waited for the third heavy one"
    assert _most_at_once(spans, dict(spec))[0] <= 2.0 + 1e-9


def test_a_job_heavier_than_the_free_slots_still_runs_alone(tmp_path):
    results = list(_runner(tmp_path, 1, sleep=0.1).run(
        _jobs(tmp_path, [("a", 1.0), ("b", 1.0), ("c", 0.5)])))
    assert sorted(r.job.key for r in results) == ["a", "b", "c"]
    weight, count = _most_at_once(_intervals(tmp_path), {"a": 1.0, "b": 1.0, "c": 0.5})
    assert count == 1 and weight <= 1.0


def test_light_jobs_run_at_a_lower_priority(tmp_path):
    """A job lighter than a slot fills what the full-slot jobs leave: it runs niced."""
    script = tmp_path / "fake-povray"
    script.write_text("#!/bin/sh\nname=$(basename \"$1\" .ini)\n"
                      "nice > \"$name.nice\"\necho x > \"$name.exr\"\n"
                      "echo 'POV-Ray finished' >&2\n")
    script.chmod(0o755)
    results = list(LocalRunner(2, binary=str(script)).run(
        _jobs(tmp_path, [("full", 1.0), ("light", 0.25)])))
    assert all(r.ok for r in results)
    base = os.nice(0)
    assert int((tmp_path / "full.nice").read_text()) == base
    assert int((tmp_path / "light.nice").read_text()) == min(19, base + LIGHT_JOB_NICENESS)


def test_a_freed_slot_starts_its_next_job_while_the_caller_stores_a_result(tmp_path):
    """The caller stores each result's images (~30 ms a full-size image) before it asks for
    the next; the slot the result freed is busy again meanwhile."""
    import time

    results = []
    for result in _runner(tmp_path, 1, sleep=0.3).run(_jobs(tmp_path, [("a", 1.0),
                                                                        ("b", 1.0)])):
        results.append(result)
        time.sleep(1.6)  # a slow store
    assert [r.job.key for r in results] == ["a", "b"] and all(r.ok for r in results)
    spans = _intervals(tmp_path)
    # b started as a ended, not 1.6 s later when the caller came back
    assert spans["b"][0] - spans["a"][1] < 1.0, spans
