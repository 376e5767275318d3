"""The bake directory's manifest as a store of both kinds of basis (:mod:`povsky.bake.manifest`):
the ``plan`` list, :func:`~povsky.bake.manifest.merge` keeping the other kind,
:func:`~povsky.bake.manifest.holds`, and the loaders of a directory holding both (synthetic
bakes: random EXRs and a manifest written here; no POV-Ray)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic import make_bake

from povsky.bake import manifest
from povsky.bake.bakedir import bake_basis, holds, load_bake
from povsky.bake.keyrecord import KEYTIMES_FILE, add_day
from povsky.compose.keybake import load_keytime_bake
from povsky.errors import PovskyError


def _unit(az: float, el: float) -> list[float]:
    a, e = np.radians(az), np.radians(el)
    return [float(np.cos(e) * np.sin(a)), float(np.cos(e) * np.cos(a)), float(np.sin(e))]


def _day(el: float, key: str, date: str) -> dict:
    """A small key-time day section (two candidate suns along elevation ``el``, one key)."""
    a, b = _unit(120.0, el), _unit(130.0, el)
    entry = {"key": key, "file": f"images/{key}.exr"}
    return {"version": 1, "size": [16, 12], "quality": {}, "key_quality": {}, "sky": "cie:12",
            "tolerance": 0.015, "reach_deg": 6.0, "candidate_suns": [a, b], "tiles": [1, 1],
            "key_weights": [[[[1.0]]], [[[1.0]]]],
            "keys": [{"direction": a, "beam": 2.0, "total": entry, "direct": entry}],
            "direct": [{"direction": a, **entry}, {"direction": b, **entry}], "dark": [],
            "overcast": None, "lamps": None, "escape": None, "pilot": {},
            "request": {"frames": 2, "first": f"{date}T10:00-04:00"}}


POINTER = {"basis": "keytimes", "keytimes": {"file": KEYTIMES_FILE, "keys": 1, "days": 1}}


def _with_key_times(bdir, *days) -> dict:
    """The synthetic steerable bake ``bdir`` with key-time ``days`` added (as
    :func:`povsky.bake.keyplan.execute_keytime_plan` leaves it)."""
    for day in days:
        add_day(bdir, day)
    _, data = manifest.read(bdir)
    data = manifest.merge(data, data | POINTER | {"images": [], "plan": {
        "basis": "keytimes", "request": days[-1]["request"]}}, "keytimes")
    manifest.write(bdir, data)
    return data


def test_a_steerable_bake_with_key_times_loads_both(tmp_path):
    bdir, _ = make_bake(tmp_path)
    _with_key_times(bdir, _day(60.0, "a" * 16, "2026-06-21"), _day(20.0, "b" * 16,
                                                                  "2026-12-21"))
    bake = load_bake(bdir)  # the steerable images, though the manifest says key times
    assert bake.n_images == 11 and bake_basis(bdir) == "steerable"
    held = holds(bdir)
    assert held["steerable"] and held["images"] == 11 and held["size"] == [16, 12]
    assert held["keytime_days"] == ["2026-06-21", "2026-12-21"]
    assert held["keytimes_problem"] is None and json.loads(json.dumps(held)) == held
    # a sun a day covers: that day (whose synthetic images are not there, so it refuses
    # naming one); a sun no day covers: None (the steerable basis composes it)
    with pytest.raises(PovskyError, match="images/a{16}.exr"):
        load_keytime_bake(bdir, np.array([_unit(125.0, 60.0)]))
    assert load_keytime_bake(bdir, np.array([_unit(200.0, 40.0)])) is None


def test_key_times_alone_are_refused_by_the_steerable_loader_naming_the_fix(tmp_path):
    bdir, _ = make_bake(tmp_path)
    add_day(bdir, _day(60.0, "a" * 16, "2026-06-21"))
    _, data = manifest.read(bdir)
    manifest.write(bdir, data | POINTER | {"images": []})
    with pytest.raises(PovskyError) as info:
        load_bake(bdir)
    text = str(info.value)
    assert "holds key times only" in text and "--basis steerable" in text
    assert holds(bdir)["keytime_days"] == ["2026-06-21"] and not holds(bdir)["steerable"]


def test_no_key_time_days_is_no_key_time_bake_whatever_the_basis_says(tmp_path):
    bdir, _ = make_bake(tmp_path)
    _, data = manifest.read(bdir)
    manifest.write(bdir, data | POINTER)  # says key times, has no keytimes.json
    assert load_keytime_bake(bdir) is None
    assert load_bake(bdir).n_images == 11
    (bdir / KEYTIMES_FILE).write_text("{not json")  # a broken record beside a steerable basis
    assert load_keytime_bake(bdir) is None
    assert str(bdir / KEYTIMES_FILE) in holds(bdir)["keytimes_problem"]


def test_a_broken_key_time_record_alone_is_said_naming_it(tmp_path):
    bdir, _ = make_bake(tmp_path)
    _, data = manifest.read(bdir)
    manifest.write(bdir, data | POINTER | {"images": []})
    (bdir / KEYTIMES_FILE).write_text("{not json")
    with pytest.raises(PovskyError, match=str(bdir / KEYTIMES_FILE)):
        load_keytime_bake(bdir)


def test_an_old_single_plan_reads_as_a_list_and_a_bad_entry_is_named(tmp_path):
    bdir, _ = make_bake(tmp_path)
    _, data = manifest.read(bdir)
    manifest.write(bdir, data | {"plan": {"mode": "key-suns", "request": {"frames": 3}}})
    assert manifest.plans(manifest.read(bdir)[1]) == [{"mode": "key-suns",
                                                       "request": {"frames": 3}}]
    (bdir / "manifest.json").write_text(json.dumps(data | {"plan": [{"mode": "x"}, 3]}))
    with pytest.raises(PovskyError, match=r"manifest\.json: plan\[1\] is not a JSON object"):
        manifest.read(bdir)
    (bdir / "manifest.json").write_text(json.dumps(data | {"plan": "x"}))
    with pytest.raises(PovskyError, match="'plan' is not a JSON list or dict"):
        manifest.read(bdir)


def test_a_new_directory_holds_nothing(tmp_path):
    held = holds(tmp_path / "nowhere")
    assert not held["steerable"] and held["keytime_days"] == [] and held["requests"] == []


_STEERABLE = {"images": [{"kind": "sky", "key": "s1"}], "sky": {"model": "cie:12"},
              "render": {"width": 48}, "options": {"size": [48, 36]}, "sun": {"direct": []},
              "escape": {"sees_sky": True}, "constant": None, "scene": {"path": "a"},
              "frame": {"up": [0, 0, 1]}}


def _plan(i: int, kind: str) -> dict:
    return {"basis": kind, "request": {"frames": i}}


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["keytimes", "steerable"]),
                          st.integers(0, 3)), min_size=1, max_size=8))
def test_merging_never_forgets_the_other_kind(bakes):
    """Whatever order the two kinds are baked in (the same request again or not): the
    steerable sections are the last steerable bake's, the key-time pointer the last key-time
    bake's, and every request baked is listed once, the last one last."""
    data = None
    last = {}
    for n, (kind, i) in enumerate(bakes):
        if kind == "steerable":
            new = {"format": 1, **_STEERABLE, "images": [{"kind": "sky", "key": f"s{n}"}],
                   "plan": _plan(i, kind)}
        else:
            new = {"format": 1, "images": [], "sky": {"model": "other"}, "basis": "keytimes",
                   "keytimes": {"days": n}, "plan": _plan(i, kind)}
        data = manifest.merge(data, new, kind)
        last[kind] = new
    requests = [(p["basis"], p["request"]["frames"]) for p in manifest.plans(data)]
    assert len(requests) == len(set(requests)) == len(set(bakes))
    assert requests[-1] == bakes[-1]
    if "steerable" in last:
        assert data["images"] == last["steerable"]["images"]
        assert data["sky"] == _STEERABLE["sky"]
    if "keytimes" in last:
        assert data["keytimes"] == last["keytimes"]["keytimes"]
        assert data["basis"] == "keytimes"


def test_a_replaced_steerable_basis_drops_its_requests_keeps_the_key_times():
    first = manifest.merge(None, {**_STEERABLE, "plan": _plan(1, "steerable")}, "steerable")
    both = manifest.merge(first, {"images": [], "basis": "keytimes", "keytimes": {"days": 1},
                                  "plan": _plan(2, "keytimes")}, "keytimes")
    other = manifest.merge(both, {**_STEERABLE, "render": {"width": 96},
                                  "plan": _plan(3, "steerable")}, "steerable",
                           keep_steerable=False)
    assert [p["request"]["frames"] for p in other["plan"]] == [2, 3]
    assert other["keytimes"] == {"days": 1} and other["render"] == {"width": 96}
