"""Any CIE-form sky composed from one bake's basis (povsky.sky.anysky), pure numpy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky.errors import PovskyError
from povsky.sky.anysky import (
    FrameSkies,
    extra_gradations,
    fit_errors,
    frame_sky_weights,
    frame_targets,
    gradation_singular_values,
    parse_frame_skies,
)
from povsky.sky.colourfit import basis_functions, hemisphere_quadrature
from povsky.sky.models import CIE_SKIES, CieSky, gradation
from povsky.sky.weights import basis_spec

SPEC = basis_spec("cie:12", 2, "solid-angle", "paper", True)


def _basis(u):
    return basis_functions(SPEC, u)


def _sun(el_deg, az_deg=0.0):
    el, az = np.radians(el_deg), np.radians(az_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 15), st.floats(0.0, 89.9), st.floats(0, 360), st.floats(0, 1))
def test_every_cie_sky_composes_within_its_order_error(n, el, az, b):
    """Every CIE general sky at any sun and cloudiness: the illuminance of every surface
    normal within 2.5 % (the order-2 indicatrix's own error), the horizontal one within 0.3 %,
    weights finite and bounded."""
    w, e = frame_sky_weights(_basis, FrameSkies.uniform(CIE_SKIES[n], 1), _sun(el, az)[None],
                             b)
    assert np.all(np.isfinite(w)) and np.abs(w).max() < 1e3
    assert e["illuminance"][0] <= 0.025 and e["horizontal"][0] <= 0.003


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 4.0), st.floats(-1.0, -0.1), st.floats(0, 24), st.floats(-3, -1),
       st.floats(0, 0.45), st.floats(0.0, 89.0), st.floats(0.5, 2.0))
def test_fit_is_linear_in_the_target_scale_and_exact_for_basis_skies(a, bb, c, d, e, el, k):
    if 1 + a * np.exp(bb) < 0:
        return
    sky = CieSky(a, bb, c, d, e)
    u = hemisphere_quadrature()[0]
    basis = _basis(u)
    t, clear, _ = frame_targets(FrameSkies.uniform(sky, 1), _sun(el)[None], 1.0, u)
    w1, _ = frame_sky_weights(_basis, FrameSkies.uniform(sky, 1), _sun(el)[None], 1.0)
    from povsky.sky.anysky import SkyMetric

    m = SkyMetric(basis)
    np.testing.assert_allclose(m.weights(k * t[0]), k * w1[0], rtol=1e-9, atol=1e-9)
    exact = basis @ np.linspace(0.1, 1.0, basis.shape[1])  # a sky the basis holds
    err = fit_errors(basis, m.weights(exact)[:, None], exact[:, None])
    assert err["illuminance"][0] < 1e-3 and err["horizontal"][0] < 1e-3


def test_stiff_cases_steep_gradation_horizon_sun_circumsolar_and_a_key_direction():
    cases = [(1, 0.0), (2, 0.0), (1, 89.99), (15, 0.01), (15, 45.0), (12, 0.0)]
    key = SPEC.directions[1]  # a sun exactly on a basis direction
    suns = [_sun(el) for _, el in cases] + [key]
    skies = parse_frame_skies([f"cie:{n}" for n, _ in cases] + ["cie:15"], len(suns))
    w, e = frame_sky_weights(_basis, skies, np.array(suns), 1.0)
    assert np.all(np.isfinite(w))
    assert e["illuminance"].max() <= 0.025, e["illuminance"]
    assert e["horizontal"].max() <= 0.003


def test_coloured_frames_fit_per_channel():
    w, e = frame_sky_weights(_basis, FrameSkies.uniform(CIE_SKIES[3], 2),
                             np.array([_sun(10), _sun(50)]), 1.0, colour=True)
    assert w.shape == (2, 3, SPEC.n_sky_images + 1) and np.all(np.isfinite(w))
    assert e["illuminance"].max() < 0.025


def test_gradation_family_is_low_rank_and_extra_gradations_are_non_negative():
    sv = gradation_singular_values()
    assert sv[3] < 0.02 and sv[1] > 0.05
    extra = extra_gradations([CIE_SKIES[12]], 3)
    uz = np.linspace(1e-6, 1, 500)
    for a, b in extra:
        assert gradation(CieSky(a, b, 0, -1, 0), uz).min() >= 0
    assert len(set(extra)) == 3


def test_bad_sky_models_are_refused():
    for bad in ("cie:0", "cie:16", "perez", 3, ["cie:1", "cie:2"]):
        with pytest.raises(PovskyError):
            parse_frame_skies(bad, 3)
    assert parse_frame_skies("clear", 2).sky(1) == CIE_SKIES[12]
