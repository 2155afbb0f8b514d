"""Coherent left and right tracks: the simulated pair's coherence and spectra against the model."""

import numpy as np
import pytest
import scipy.signal

from suspensim import RandomRoad
from suspensim._checks import SuspensionError
from suspensim.bodies import FullCar
from suspensim.bodyloop import (CoherentTracks, body_closed_loop, continuous_response,
                                stationary_rms, track_coherence)
from suspensim.controllers import make_controller
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_VEHICLE

DT = 0.01  # the road's band of interest is below 10 Hz at 60 km/h


def _pair(tracks, seconds=600.0, samples=2):
    road = RandomRoad("D", 60.0)
    r = simulate(make_controller("passive", PAPER_VEHICLE), road, car=FullCar(), dt=DT,
                 duration=seconds, samples=samples, seed=11, ranges=None, tracks=tracks)
    return road, r.signals["road_height_fl"], r.signals["road_height_fr"]


@pytest.mark.parametrize("n_c", [None, 0.25])
def test_simulated_tracks_have_the_model_coherence_and_the_class_psd(n_c):
    tracks = CoherentTracks(n_c) if n_c else "coherent"
    road, left, right = _pair(tracks)
    n_c = n_c or CoherentTracks().cutoff(FullCar())
    f, coh = scipy.signal.coherence(left, right, fs=1 / DT, nperseg=2048, axis=-1)
    _, psd = scipy.signal.welch(left, fs=1 / DT, nperseg=2048, axis=-1)
    coh, psd = coh.mean(axis=0), psd.mean(axis=0)
    n = f / road.speed
    # bands of wavenumber, each averaged over its bins: 2 cars x ~580 segments each;
    # below 8 Hz, where the sampled spectrum's aliases are under 1 %
    edges = np.geomspace(0.3 * n_c, min(8 * n_c, 8.0 / road.speed), 9)
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (n >= lo) & (n < hi)
        assert band.sum() >= 2
        model = track_coherence(n[band], n_c).mean()
        assert abs(coh[band].mean() - model) < 0.04, (lo, coh[band].mean(), model)
        # the temporal PSD of a track, G(n) / V, is the class's (eq. 24)
        ratio = psd[band].mean() / (road.spatial_psd(n[band]) / road.speed).mean()
        assert abs(ratio - 1) < 0.1, (lo, ratio)


def test_exact_statistics_of_a_coherent_pair():
    # each track keeps the class's height variance; the pair's covariance is the common
    # part's, int |L|^2 G dn; the loop's Lyapunov solution gives both
    road, car = RandomRoad("C", 80.0), FullCar()
    loop = body_closed_loop(car, road, dt=1e-3, tracks=CoherentTracks(0.2))
    assert loop.G.shape[2] == 6
    rms = stationary_rms(loop, "samples")
    for corner in ("fl", "fr"):  # the rear's is interpolated half a step (its error)
        assert rms[f"road_height_{corner}"] == pytest.approx(road.height_std, rel=1e-9)
    n = np.linspace(0.0, 2000.0, 2_000_001)
    common = np.trapezoid(road.spatial_psd(n) / (1 + (n / 0.2) ** 2), n)
    # the covariance of FL and FR from the loop's stationary state
    import scipy.linalg
    S = scipy.linalg.solve_discrete_lyapunov(loop.F[0], loop.G[0] @ loop.G[0].T)
    H = loop.H[0]
    i, j = loop.outputs.index("road_height_fl"), loop.outputs.index("road_height_fr")
    assert H[i] @ S @ H[j] == pytest.approx(common, rel=2e-3)
    # a car on coherent tracks rolls less than on independent ones
    independent = stationary_rms(body_closed_loop(car, road, dt=1e-3), "samples")
    assert rms["roll_acc"] < independent["roll_acc"]
    assert rms["acc"] == pytest.approx(independent["acc"], rel=0.3)


def test_coherent_tracks_refusals():
    with pytest.raises(SuspensionError, match="coherence_wavenumber must be > 0") as info:
        CoherentTracks(-1.0)
    assert info.value.argument == "coherence_wavenumber"
    with pytest.raises(SuspensionError, match="not a response to one road") as info:
        continuous_response(FullCar(), 20.0, [1.0], tracks="coherent")
    assert info.value.argument == "tracks"
