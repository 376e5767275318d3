"""Reading a fog's colour for the glow/attenuation split (povsky.pov.fogsplit)."""

from __future__ import annotations

import pytest

from povsky.pov.fogsplit import FogColour, fog_colour, glowless


@pytest.mark.parametrize("body, expected", [
    ("distance 5 color rgb <0.6, 0.6, 0.7>", FogColour((0.6, 0.6, 0.7), 0.0, 0.0)),
    ("colour rgbft<0.3, 0.5, 0.2, 1.0, 0.1> distance 150", FogColour((0.3, 0.5, 0.2), 1.0, 0.1)),
    ("color rgbt <.7,.7,.7,.25> fog_type 2", FogColour((0.7, 0.7, 0.7), 0.0, 0.25)),
    ("rgbf <1, 0.5, 0, 0.4>", FogColour((1.0, 0.5, 0.0), 0.4, 0.0)),
    ("color rgb 0.5 filter 0.3 transmit 0.2", FogColour((0.5, 0.5, 0.5), 0.3, 0.2)),
    ("color rgb 1 color rgb <0, 0.1, 0.2>", FogColour((0.0, 0.1, 0.2), 0.0, 0.0)),  # last wins
    ("color Gray50 distance 3", FogColour(None, 0.0, 0.0)),  # colors.inc names: plain
    ("distance 3 turbulence <0.1, 0.2, 0.3> color rgb 1", FogColour((1.0, 1.0, 1.0), 0, 0)),
])
def test_fog_colour(body, expected):
    assert fog_colour(body.encode()) == expected


def test_a_colour_expression_is_not_read():
    assert fog_colour(b"color rgb <1, 1, 1> * Brightness") is None


def test_glowless_keeps_transmit_and_adds_a_filtering_fog_only_for_a_filter():
    inside, after = glowless(FogColour((0.3, 0.5, 0.2), 0.0, 0.25))
    assert inside == " color rgbft <0, 0, 0, 0, 0.25> " and after == ""
    inside, after = glowless(FogColour((0.3, 0.5, 0.2), 1.0, 0.1))
    assert "0.1>" in inside and "distance 1e30" in after and "<0.3, 0.5, 0.2, 1, 0>" in after
