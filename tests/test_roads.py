"""Roads: ISO 8608 PSD of the random road (eq. 24), its exact AR(1) step, the bump of eq. 23."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from scipy.signal import welch

from suspensim import ROAD_CLASSES, Bump, MeasuredProfile, RandomRoad, SuspensionError
from suspensim.roads import WHITE_NOISE_INTENSITY, iso8608_psd


def test_class_roughness_values():
    expected = [16, 64, 256, 1024, 4096, 16384, 65536, 262144]
    assert list(ROAD_CLASSES) == list("ABCDEFGH")
    np.testing.assert_allclose(list(ROAD_CLASSES.values()), np.array(expected) * 1e-6,
                               rtol=1e-15)
    # the paper's C-grade value
    assert RandomRoad("C").roughness == pytest.approx(256e-6)


@pytest.mark.parametrize("road_class, speed_kmh, seed", [("B", 35.0, 1), ("C", 35.0, 2),
                                                         ("B", 90.0, 3), ("C", 90.0, 4)])
def test_generated_profile_has_the_iso8608_psd(road_class, speed_kmh, seed):
    """One-sided spatial PSD of a 2000 s profile vs Gq(n0) (n/n0)^-2, 0.05-2 cycles/m.

    Welch with 40 s segments (resolution 0.025 Hz) gives ~100 segments, i.e. a relative
    standard error of ~10 % per frequency bin; the bins are therefore averaged in six
    logarithmic bands of 16 to 900 bins each, which brings the standard error of a band
    below 2.5 %, so 10 % is > 4 standard errors even in the narrowest band.
    """
    road = RandomRoad(road_class, speed_kmh)
    dt = 1e-3
    z = road.profile(dt, 2_000_000, np.random.default_rng(seed))
    f, g_t = welch(z, fs=1.0 / dt, nperseg=40_000)
    n = f / road.speed  # temporal -> spatial frequency
    g_s = road.speed * g_t  # G_s(n) = V G_t(n V)
    edges = np.geomspace(0.05, 2.0, 7)
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (n >= lo) & (n < hi)
        assert band.sum() >= 16
        iso = road.roughness * (n[band] / 0.1) ** -2.0
        ratio = np.mean(g_s[band] / iso)
        assert abs(ratio - 1.0) < 0.10, (lo, hi, ratio)
        # and closer still to the exact PSD of the filtered noise (cut-off included)
        exact = np.mean(g_s[band] / road.spatial_psd(n[band]))
        assert abs(exact - 1.0) < 0.05, (lo, hi, exact)


def test_spatial_psd_is_the_filter_response():
    """|b / (a + i 2 pi n V)|^2 times the one-sided input PSD 1, converted to space."""
    road = RandomRoad("D", 60.0)
    n = np.geomspace(1e-3, 10, 50)
    a = 2 * math.pi * 0.0628
    b = 2 * math.pi * 0.1 * math.sqrt(1024e-6 * 60.0 / 3.6)
    g_t = np.abs(b / (a + 2j * math.pi * n * road.speed)) ** 2
    np.testing.assert_allclose(road.spatial_psd(n), road.speed * g_t, rtol=1e-12)
    # far above the cut-off it is the ISO 8608 line
    np.testing.assert_allclose(road.spatial_psd(n[n > 1]), iso8608_psd(n[n > 1], "D"),
                               rtol=1e-4)


@pytest.mark.parametrize("road_class, speed_kmh, dt", [("C", 35.0, 1e-3), ("A", 120.0, 0.05)])
def test_ar1_is_the_exact_ou_transition(road_class, speed_kmh, dt):
    """phi and sigma against the Ornstein-Uhlenbeck transition by quadrature and Van Loan."""
    road = RandomRoad(road_class, speed_kmh)
    phi, sigma = road.ar1(dt)
    a, b = road.pole, road.gain
    q = WHITE_NOISE_INTENSITY  # E[w(t) w(s)] = q delta(t - s)
    assert q == 0.5
    assert phi == pytest.approx(math.exp(-2 * math.pi * road.f0 * dt), rel=1e-15)
    # transition variance int_0^dt e^{-2 a s} b^2 q ds, by quadrature
    var_quad = scipy.integrate.quad(lambda s: math.exp(-2 * a * s) * b * b * q, 0, dt,
                                    epsabs=0, epsrel=1e-13)[0]
    assert sigma**2 == pytest.approx(var_quad, rel=1e-10)
    # ... and by Van Loan's matrix exponential
    M = scipy.linalg.expm(np.array([[-a, b * b * q], [0.0, a]]) * dt)
    assert sigma**2 == pytest.approx(M[0, 1] * M[0, 0], rel=1e-10)
    # stationary variance q b^2 / (2 a) is kept by the recursion
    assert road.height_std**2 == pytest.approx(q * b * b / (2 * a), rel=1e-14)
    assert phi**2 * road.height_std**2 + sigma**2 == pytest.approx(road.height_std**2,
                                                                    rel=1e-14)


def test_profile_variance_and_correlation_match_the_ou_process():
    """Sample variance and lags of a long profile vs the OU's e^{-a tau}, within 5 s.e."""
    road = RandomRoad("C", 35.0, f0=1.0)  # faster pole: many correlation times per sample
    dt = 0.01
    n = 400_000
    z = road.profile(dt, n, np.random.default_rng(7))
    var = road.height_std**2
    phi = math.exp(-road.pole * dt)
    # variance of the sample variance of an AR(1): 2 var^2 (1 + phi^2) / (1 - phi^2) / n
    se_var = var * math.sqrt(2 * (1 + phi**2) / (1 - phi**2) / n)
    assert abs(np.mean(z * z) - var) < 5 * se_var
    for lag in (1, 10, 50):
        rho = np.mean(z[:-lag] * z[lag:]) / np.mean(z * z)
        expected = math.exp(-road.pole * lag * dt)
        # Bartlett's variance of the sample autocorrelation of an AR(1) at lag k
        p2k = phi ** (2 * lag)
        se = math.sqrt(((1 + phi**2) * (1 - p2k) / (1 - phi**2) - 2 * lag * p2k) / n)
        assert abs(rho - expected) < 5 * se, (lag, rho, expected, se)


def test_profile_starts_stationary_and_is_reproducible():
    road = RandomRoad("B", 50.0)
    starts = np.array([road.profile(1e-3, 1, np.random.default_rng(s))[0] for s in range(4000)])
    se = road.height_std**2 * math.sqrt(2 / 4000)
    assert abs(np.mean(starts**2) - road.height_std**2) < 5 * se
    a = road.profile(1e-3, 100, np.random.default_rng(3))
    b = road.profile(1e-3, 100, np.random.default_rng(3))
    assert a.shape == (101,)
    np.testing.assert_array_equal(a, b)


def test_gain_uses_the_square_root_over_speed():
    road = RandomRoad("C", 35.0)
    assert road.gain == pytest.approx(2 * math.pi * 0.1 * math.sqrt(256e-6 * 35 / 3.6), rel=1e-15)
    assert RandomRoad("C", 35.0, gq=1e-3).roughness == 1e-3


def test_bump_values_of_eq23():
    bump = Bump(height=0.05, length=6.0, speed_kmh=35.0)
    v = 35.0 / 3.6
    assert bump.duration == pytest.approx(6.0 / v, rel=1e-15)
    assert bump.duration == pytest.approx(0.6171428571428571)
    t = np.array([-0.1, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0 + 1e-9, 2.0]) * bump.duration
    expected = [0.0, 0.0, 0.025, 0.05, 0.025, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(bump.profile(t), expected, atol=1e-15)
    tt = np.linspace(0, bump.duration, 101)
    np.testing.assert_allclose(bump.profile(tt),
                               0.025 * (1 - np.cos(2 * np.pi * v / 6.0 * tt)), rtol=1e-14)


def test_bump_start_and_velocity_input():
    bump = Bump(height=0.05, length=6.0, speed_kmh=35.0, start=0.2)
    dt = 1e-3
    assert bump.profile(np.array([0.19]))[0] == 0.0
    assert bump.profile(np.array([0.2 + bump.duration / 2]))[0] == pytest.approx(0.05)
    w = bump.velocity_input(dt, 1500)
    # piecewise linear road: the integral of zr' over the steps is the sampled profile
    z = np.concatenate([[0.0], np.cumsum(w) * dt])
    np.testing.assert_allclose(z, bump.profile(dt * np.arange(1501)), atol=1e-15)
    assert np.max(np.abs(w)) == pytest.approx(0.025 * 2 * np.pi * (35 / 3.6) / 6, rel=1e-3)


def test_measured_profile_is_linear_between_points():
    prof = MeasuredProfile((0.0, 10.0, 20.0), (0.0, 0.1, -0.1), speed_kmh=36.0)
    t = np.array([-1.0, 0.0, 0.5, 1.0, 1.5, 2.0, 5.0])  # 10 m/s
    np.testing.assert_allclose(prof.profile(t), [0.0, 0.0, 0.05, 0.1, 0.0, -0.1, -0.1])


@pytest.mark.parametrize("factory, message", [
    (lambda: Bump(length=0.0), "length must be within"),
    (lambda: Bump(speed_kmh=-35.0), "speed_kmh must be within"),
    (lambda: Bump(height=math.nan), "height must be finite"),
    (lambda: Bump(start=-1.0), "start must be within"),
    (lambda: RandomRoad("Z"), "road_class must be one of A, B, C, D, E, F, G, H; got 'Z'"),
    (lambda: RandomRoad("C", -35.0), "speed_kmh must be within"),
    (lambda: RandomRoad("C", 0.0), "speed_kmh must be within"),
    (lambda: RandomRoad("C", math.nan), "speed_kmh must be finite"),
    (lambda: RandomRoad("C", f0=0.0), "f0 must be within"),
    (lambda: RandomRoad("C", n0=-0.1), "n0 must be within"),
    (lambda: RandomRoad("C", gq=0.0), "gq must be within"),
    (lambda: MeasuredProfile((0.0, 1.0), (0.0,)), "must be 1-D of one length >= 2"),
    (lambda: MeasuredProfile((0.0, 0.0), (0.0, 1.0)), "distance must be strictly increasing"),
    (lambda: MeasuredProfile((0.0, 1.0), (0.0, math.nan)), "must be finite"),
    (lambda: MeasuredProfile((0.0, 1.0), (0.0, 1.0), speed_kmh=0), "speed_kmh must be within"),
    (lambda: iso8608_psd(0.1, "X"), "road_class must be one of"),
])
def test_bad_road_input(factory, message):
    with pytest.raises(SuspensionError, match=message):
        factory()


def test_old_field_names_still_work_for_one_release_and_say_so():
    from suspensim._checks import SuspensimDeprecationWarning

    with pytest.warns(SuspensimDeprecationWarning) as said:
        old = Bump(height_m=0.08, length_m=5.0, start_s=0.1)
    assert [str(w.message) for w in said] == [
        f"Bump: {o!r} is deprecated and will be removed in the next release; use {n!r}"
        for o, n in (("height_m", "height"), ("length_m", "length"), ("start_s", "start"))]
    assert old == Bump(height=0.08, length=5.0, start=0.1)
    with pytest.warns(SuspensimDeprecationWarning, match="'length_m'"):
        assert old.length_m == 5.0
    with pytest.warns(SuspensimDeprecationWarning, match="'duration_s'"):
        assert old.duration_s == old.duration
    with pytest.raises(SuspensionError, match="give height or its old name height_m, not both"):
        Bump(height=0.1, height_m=0.1)
    with pytest.warns(SuspensimDeprecationWarning, match="'distance_m'|'height_values_m'"):
        prof = MeasuredProfile(distance_m=(0.0, 1.0), height_values_m=(0.0, 0.1))
    assert prof.heights == (0.0, 0.1)


def test_bump_side_is_checked_and_defaults_to_both():
    from suspensim.roads import BUMP_SIDES

    assert Bump().side == "both" and BUMP_SIDES == ("left", "right", "both")
    assert Bump(side="left").side == "left"
    with pytest.raises(SuspensionError, match="side must be one of left, right, both; "
                                              "got 'up'") as exc:
        Bump(side="up")
    assert exc.value.argument == "side"
