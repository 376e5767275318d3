"""The basis seam (issue 30, ``povsky/bake/basis/``): two bases, one protocol, one plan interface.

Without renders: both registered bases are :class:`~povsky.bake.basis.protocol.Basis`, both
plan classes carry every :class:`~povsky.bake.basis.protocol.BasisPlan` method, the choice
over the registered bases is each basis's own ``why_not`` (a hypothesis property over the
requests' days, cloudiness and sun), and :func:`povsky.bake.execute.execute_plan` refuses a
plan its basis does not bake.  With POV-Ray (48x36 draft): a key-time day and a steerable
request planned and baked into one directory through the one ``execute_plan``; each plan
answers the plan interface, the key-time basis extends its day by a still's direct sun,
and the store holds both kinds.
"""

from __future__ import annotations

import inspect
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import povsky.api.settings as _s
from povsky.bake.basis import (
    BASES,
    KEYTIMES,
    REGISTERED,
    STEERABLE,
    Basis,
    BasisPlan,
    KeyTimePlan,
    basis_named,
    choose_basis,
    plan_request,
    require_basis,
)
from povsky.bake.context import BakeOptions, parse_size
from povsky.bake.execute import execute_plan
from povsky.bake.plan import Plan
from povsky.bake.request import Request
from povsky.compose.keybake import load_frames
from povsky.errors import ParameterError, PovskyError
from povsky.pov.quality import get_quality

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "interior.pov"
DAY = {"date": "2026-06-21", "lat": 39.95, "lon": -75.19, "tz": "America/New_York"}
OPTIONS = BakeOptions(size=parse_size("48x36"), quality=get_quality("draft"))
AUTO = {"sun": True, "full": False, "tolerance": None, "sun_key_spacing": None}
#: The plan interface's methods (what callers may use of any plan).
PLAN_METHODS = ("images_to_render", "needs_rendering", "estimated_seconds", "counts",
                "sun_pass_timings", "summary", "format", "to_json", "manifest_section")


def _day(**day) -> Request:
    return Request.from_timeline(_s.day_timeline(**{**DAY, "step": 60, **day}))


def test_the_registered_bases_are_one_protocol_and_auto_tries_them_in_order():
    assert [b.name for b in REGISTERED] == ["keytimes", "steerable"]
    assert BASES == ("auto", "keytimes", "steerable")
    for b in REGISTERED:
        assert isinstance(b, Basis) and basis_named(b.name) is b
    with pytest.raises(ParameterError, match="expected auto, keytimes, steerable, got 'x'"):
        basis_named("x")


@pytest.mark.parametrize("cls", [Plan, KeyTimePlan])
def test_both_plans_carry_the_one_plan_interface(cls):
    for name in PLAN_METHODS:
        assert inspect.isfunction(getattr(cls, name, None)), f"{cls.__name__}.{name}"
    fields = getattr(cls, "__dataclass_fields__", {})
    for name in ("scene", "ctx", "request", "mode", "estimate", "seconds", "basis"):
        assert name in fields, f"{cls.__name__}.{name}"
    assert fields["basis"].default in {b.name for b in REGISTERED}


@settings(max_examples=40, deadline=None)
@given(days=st.integers(1, 2), b=st.sampled_from([0.0, 0.4, 1.0]),
       sky=st.sampled_from(["cie:12", "cie:8", "cie:3"]), sun=st.booleans())
def test_the_choice_is_each_basis_s_own_why_not(days, b, sky, sun):
    """auto: key times exactly when their why_not is None; else the steerable basis with
    key times' reason; a basis asked for that cannot serve is refused naming ``basis``."""
    if days == 1:
        request = _day(cloudiness=b)
    else:
        request = Request.from_timeline(_s.day_timeline(
            **{k: v for k, v in DAY.items() if k != "date"}, dates="2026-06-21,2026-12-21",
            step=120, cloudiness=b))
    options = replace(OPTIONS, sky=sky)
    facts = {**AUTO, "sun": sun}
    why = KEYTIMES.why_not(request, options, **facts)
    assert STEERABLE.why_not(request, options, **facts) is None
    chosen, said = choose_basis("auto", request, options, **facts)
    if why is None:
        assert chosen == "keytimes" and "one day with the sun" in said
        assert choose_basis("keytimes", request, options, **facts)[0] == "keytimes"
    else:
        assert (chosen, said) == ("steerable", why)
        with pytest.raises(ParameterError, match="key times cannot serve") as err:
            choose_basis("keytimes", request, options, **facts)
        assert err.value.parameter == "basis" and why in str(err.value)
    assert choose_basis("steerable", request, options, **facts) == (
        "steerable", "asked for (--basis steerable)")


def test_a_basis_given_that_a_command_cannot_use_is_refused_in_one_place():
    require_basis("steerable", "steerable", "the view needs it")
    with pytest.raises(ParameterError, match="the view needs it: leave basis out") as err:
        require_basis("auto", "steerable", "the view needs it")
    assert err.value.parameter == "basis"


def test_execute_plan_refuses_a_plan_its_basis_does_not_bake(tmp_path):
    class Odd:
        basis = "keytimes"
        ctx = type("Ctx", (), {"directory": tmp_path})()

    with pytest.raises(PovskyError, match="a keytimes plan is not a key-time plan"):
        execute_plan(Odd())
    Odd.basis = "steerable"
    with pytest.raises(PovskyError, match="a steerable plan is not a steerable plan"):
        execute_plan(Odd())
    Odd.basis = "other"
    with pytest.raises(ParameterError, match="got 'other'"):
        execute_plan(Odd())


@pytest.mark.povray
@pytest.mark.timeout(600)
def test_both_bases_plan_and_bake_through_the_one_execute_plan(tmp_path):
    out = tmp_path / "bake"
    options = replace(OPTIONS, out=out)
    day = _day(step=120)
    key, result = plan_request(SCENE, options, day, sun=True, bake_it=False, ahead=True)
    assert isinstance(key, BasisPlan) and key.basis == "keytimes"
    assert key.needs_rendering() and key.images_to_render()[0] == f"{key.n_keys} key times"
    counts = key.counts()
    assert counts["order"] is None and counts["sun_keys"] == key.n_keys
    assert counts["radiosity_renders"] == key.estimate["radiosity_renders"]
    assert key.estimated_seconds() == key.estimate["wall_seconds"] > 0
    assert result is None and not KEYTIMES.holds(out)
    baked = execute_plan(key)
    assert KEYTIMES.holds(out) and not STEERABLE.holds(out)
    assert key.sun_pass_timings(baked.timings)["wall"] == baked.timings["wall_seconds"]
    assert baked.manifest["keytimes"]["keys"] == key.n_keys
    # a still between the day's frames: the basis extends the day it holds by its direct sun
    between = _s.day_timeline(**DAY, start="13:10", end="13:10")
    source = load_frames(out, between.suns)
    assert KEYTIMES.extension_missing(source, out, between.suns, between.b, "13:10")
    extended = KEYTIMES.extend(out, between.suns, between.b, quiet=True)
    assert extended is not None and extended["rendered"] == 1
    assert "rendered the key times' missing images for 13:10" in KEYTIMES.extended(
        "13:10", extended)
    assert KEYTIMES.extend(out, between.suns, between.b, quiet=True) is None
    source = load_frames(out, between.suns)
    assert KEYTIMES.extension_missing(source, out, between.suns, between.b, "13:10") is None

    steer, _ = plan_request(SCENE, options, day, basis="steerable", sun=True)
    assert isinstance(steer, BasisPlan) and steer.basis == "steerable"
    assert steer.to_json()["basis"] == {"chosen": "steerable",
                                        "why": "asked for (--basis steerable)"}
    words = steer.images_to_render()
    assert words[0] == f"{sum(im.kind == 'sky' for im in steer.to_render)} sky images"
    assert steer.needs_rendering() and steer.counts()["order"] == steer.order
    baked = execute_plan(steer)
    assert STEERABLE.holds(out) and KEYTIMES.holds(out)  # one store, both kinds
    timings = steer.sun_pass_timings(baked.timings)
    assert timings["wall"] == baked.timings["sun"]["wall_seconds"] and 0 <= timings["share"] <= 1
    again, _ = plan_request(SCENE, options, day, basis="steerable", sun=True)
    assert not again.needs_rendering()  # everything it needs is stored
    assert np.isfinite(again.estimated_seconds())
