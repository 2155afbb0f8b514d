"""ISO 2631-1 comfort: Wk against the standard's table, VDV, categories, exact aw."""

from __future__ import annotations

import numpy as np
import pytest

from suspensim import QuarterCar, RandomRoad, simulate
from suspensim.analysis import exact_weighted_rms, stationary_stats
from suspensim.comfort import (
    comfort,
    comfort_category,
    comfort_of_signal,
    wk_filter,
    wk_weighting,
)
from suspensim.controllers import FSLQR, Passive
from suspensim._checks import SuspensionError

CAR = QuarterCar()
ROAD = RandomRoad("C", 35.0)

#: ISO 2631-1:1997 Table 3, Wk weighting factors x 1000 at the one-third-octave bands.
ISO_WK = {0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531,
          2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988,
          12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246,
          63.0: 186, 80.0: 132}


def test_wk_matches_the_standard_table():
    f = np.array(list(ISO_WK))
    table = np.array(list(ISO_WK.values())) / 1000.0
    # the table is rounded to 3 figures; ISO 8041 allows far more (about +-1 dB)
    np.testing.assert_allclose(np.abs(wk_weighting(f)), table, rtol=4e-3)


@pytest.mark.parametrize("f", [1.0, 5.0, 12.5])
def test_digital_filter_has_the_analogue_gain(f):
    dt = 1e-3
    t = np.arange(20000) * dt
    y = wk_filter(np.sin(2 * np.pi * f * t), dt)[5000:]
    assert np.sqrt(2 * np.mean(y * y)) == pytest.approx(abs(wk_weighting(f)), rel=2e-3)


def test_vdv_of_a_sine_is_the_fourth_power_integral():
    dt, amp, f = 1e-3, 0.8, 5.0
    t = np.arange(60000) * dt
    c = comfort_of_signal(amp * np.sin(2 * np.pi * f * t), dt)
    a = amp * abs(wk_weighting(f))
    assert c.aw[0] == pytest.approx(a / np.sqrt(2), rel=3e-3)
    # int (a sin)^4 dt = 3/8 a^4 T
    assert c.vdv[0] == pytest.approx((0.375 * a**4 * 60.0) ** 0.25, rel=3e-3)
    # the start-up transient of the filter lifts the peak a little above sqrt(2) aw
    assert np.sqrt(2) * 0.999 < c.crest_factor[0] < 1.05 * np.sqrt(2)


def test_categories_of_annex_c_overlap_as_the_standard_says():
    assert comfort_category(0.2) == ("not uncomfortable",)
    assert comfort_category(0.55) == ("a little uncomfortable", "fairly uncomfortable")
    assert comfort_category(0.9) == ("fairly uncomfortable", "uncomfortable")
    assert comfort_category(2.2) == ("very uncomfortable", "extremely uncomfortable")
    assert comfort_category(5.0) == ("extremely uncomfortable",)


@pytest.mark.parametrize("ctrl", [Passive(), FSLQR.designed(CAR)], ids=lambda c: c.name)
def test_unweighted_spectral_integral_equals_the_lyapunov_rms(ctrl):
    exact = stationary_stats(ctrl, ROAD).rms_samples["acc"][0]  # the discrete spectrum's
    assert exact_weighted_rms(ctrl, ROAD, weighted=False) == pytest.approx(exact, rel=1e-6)


def test_exact_aw_agrees_with_a_long_simulation():
    ctrl = FSLQR.designed(CAR)
    exact = exact_weighted_rms(ctrl, ROAD)
    r = simulate(ctrl, ROAD, duration=60.0, samples=8, seed=5, ranges=None, warmup=5.0)
    aw = comfort(r).aw
    # 8 cars x 60 s: the mean of aw^2 has a relative sampling error of about 2 %
    assert np.sqrt(np.mean(aw**2)) == pytest.approx(exact, rel=0.06)
    assert exact < exact_weighted_rms(Passive(), ROAD)


def test_errors():
    r = simulate(Passive(), ROAD, duration=1.0, record="stats", ranges=None)
    with pytest.raises(SuspensionError, match="record='series'"):
        comfort(r)
    with pytest.raises(SuspensionError, match="dt must be <= 2.5 ms"):
        wk_filter(np.zeros(10), 0.01)
    with pytest.raises(SuspensionError, match="aw must be >= 0"):
        comfort_category(-1.0)
    with pytest.raises(SuspensionError, match="finite series"):
        comfort_of_signal([np.nan, 1.0, 2.0], 1e-3)
    with pytest.raises(SuspensionError, match="needs a RandomRoad"):
        exact_weighted_rms(Passive(), "bump")
