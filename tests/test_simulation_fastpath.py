"""The compiled fast path: NumPy-identical streams, python-control-equal responses, chunking."""

import numpy as np
import pytest

from suspensim import _kernel
from suspensim._checks import SuspensionError
from suspensim.closedloop import closed_loop
from suspensim.signals import COMFORT_OUTPUTS, OUTPUTS
from suspensim.controllers import CONTROLLER_NAMES, make_controller
from suspensim.roads import Bump, RandomRoad
from suspensim.sensors import DEFAULT_NOISE, NO_NOISE
from suspensim.sampling import sample_batch, stationary_states, vehicle_streams
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_RANGES, PAPER_VEHICLE

control = pytest.importorskip("control")

DT = 1e-3


def _idx(*values):
    return np.array(values, dtype=np.uint64)


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**32 + 5, 2**70 + 3])
def test_stream_states_equal_numpy_seedsequence(seed):
    words = _kernel.seed_words(seed)
    indices = _idx(0, 3, 2**32 - 1, 2**33 + 7)
    for stream in (0, 1, 2):
        states = _kernel.stream_states(words, indices, stream)
        for i, st in zip(indices, states):
            ref = np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(int(i), stream)))
            s = ref.state["state"]
            expected = [s["state"] >> 64, s["state"] & (2**64 - 1), s["inc"] >> 64,
                        s["inc"] & (2**64 - 1)]
            assert [int(v) for v in st] == expected


def test_compiled_draws_equal_numpy_generator():
    # 40 x 50,000 normals: about 14,000 go through the ziggurat's slow branches
    indices = np.arange(40, dtype=np.uint64)
    z = _kernel.normals(_kernel.seed_words(7), indices, 1, 50_000)
    u = _kernel.uniforms(_kernel.seed_words(7), indices, 0, 3)
    for i in range(40):
        mass, road, _ = vehicle_streams(7, i)
        np.testing.assert_array_equal(z[i], road.standard_normal(50_000))
        np.testing.assert_array_equal(u[i], mass.random(3))
    assert np.abs(z).max() > _kernel._ZIG_R  # the tail branch was exercised


@pytest.mark.parametrize("nl", [_kernel.LANES, 21])
def test_the_lanes_vector_draws_equal_numpy_generator(nl):
    """A group's draws (the lanes' states side by side, a rejected lane finished alone)
    are each lane's NumPy stream, draw for draw, inputs interleaved as the kernel takes
    them; the lanes past the batch draw zeros, and a deterministic input is w[k]."""
    words, first, nk = _kernel.seed_words(11), 5, 2000
    sources = np.array([0, _kernel.DETERMINISTIC, 1, 1, 1, _kernel.ZERO, 0], dtype=np.int64)
    streams = (0, 1)
    sv = np.zeros((2, 4, _kernel.LANES), dtype=np.uint64)
    for slot, stream in enumerate(streams):
        sv[slot, :, :nl] = _kernel.stream_states(
            words, np.arange(first, first + nl, dtype=np.uint64), stream).T
    w = np.linspace(-1.0, 1.0, nk)
    buf = np.zeros((nk, sources.shape[0], _kernel.LANES))
    _kernel._draw_lanes(sv, sources, w, 0, nk, buf, nl)
    for lane in range(nl):
        gens = [np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            11, spawn_key=(first + lane, s)))) for s in streams]
        road = gens[0].standard_normal(2 * nk).reshape(nk, 2)
        noise = gens[1].standard_normal(3 * nk).reshape(nk, 3)
        np.testing.assert_array_equal(buf[:, [0, 6], lane], road)
        np.testing.assert_array_equal(buf[:, 2:5, lane], noise)
        np.testing.assert_array_equal(buf[:, 1, lane], w)
        np.testing.assert_array_equal(buf[:, 5, lane], 0.0)
    assert not buf[:, :, nl:].any()
    assert np.abs(buf[:, :, :nl]).max() > _kernel._ZIG_R  # the tail branch was exercised


def _reference(controller, road, noise, n, steps, seed, start="rest"):
    """python-control forced_response on each car's closed loop, inputs from NumPy streams.

    A stationary start takes the initial states of :func:`stationary_states` (checked
    against SciPy's Lyapunov solution in tests/test_sampling.py).
    """
    batch = sample_batch(PAPER_VEHICLE, PAPER_RANGES, seed, range(n))
    loop = closed_loop(batch, controller.law(DT), road, noise, DT)
    random_road = isinstance(road, RandomRoad)
    w = None if random_road else road.velocity_input(DT, steps)
    out = np.empty((n, len(OUTPUTS), steps))
    starts = None
    if random_road and start == "stationary":
        starts = stationary_states(loop.stationary_covariance(), seed, range(n), 4,
                                   road.height_std)
    for b in range(n):
        _, g_road, g_noise = vehicle_streams(seed, b)
        x0 = np.zeros(loop.n_states)
        if random_road:
            e = g_road.standard_normal(steps + 1)
            x0[4] = road.height_std * e[0]
            if starts is not None:
                assert starts[b, 4] == x0[4]  # the road is the same whatever the start
                x0 = starts[b]
            d0 = e[1:]
        else:
            x0[4] = road.profile(np.array([0.0]))[0]
            d0 = w
        nz = g_noise.standard_normal((steps, 2)) if any(noise.std) else np.zeros((steps, 2))
        d = np.vstack([d0, nz.T])
        sys = control.ss(loop.F[b], loop.G[b], loop.H[b], loop.J[b], DT)
        out[b] = control.forced_response(sys, T=DT * np.arange(steps), U=d, X0=x0).outputs
    return out


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
@pytest.mark.parametrize("road, start", [(RandomRoad("C", 35.0), "stationary"),
                                         (RandomRoad("C", 35.0), "rest"), (Bump(), "rest")],
                         ids=["random", "random-rest", "bump"])
def test_responses_equal_python_control(name, road, start):
    controller = make_controller(name, PAPER_VEHICLE)
    n, steps = 3, 1500
    ref = _reference(controller, road, DEFAULT_NOISE, n, steps, seed=11, start=start)
    res = simulate(controller, road, duration=steps * DT, samples=n, seed=11, start=start)
    for i, key in enumerate(OUTPUTS):
        scale = np.max(np.abs(ref[:, i]), axis=1, keepdims=True)
        scale[scale == 0] = 1.0  # the passive car's force is exactly zero
        err = np.max(np.abs(res.signals[key] - ref[:, i]) / scale)
        assert err < 1e-9, (key, err)


def test_noise_free_random_road_equals_python_control():
    controller = make_controller("fslqr", PAPER_VEHICLE)
    ref = _reference(controller, RandomRoad("E", 60.0), NO_NOISE, 2, 800, seed=4)
    res = simulate(controller, RandomRoad("E", 60.0), duration=0.8, samples=2, seed=4,
                   noise=NO_NOISE, start="rest")
    got = np.stack([res.signals[k] for k in OUTPUTS], axis=1)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_same_numbers_whatever_the_chunking(name):
    controller = make_controller(name, PAPER_VEHICLE)
    road = RandomRoad("C", 35.0)
    opts = dict(duration=0.5, seed=3)
    whole = simulate(controller, road, samples=21, chunk_size=256, **opts)
    pieces = simulate(controller, road, samples=21, chunk_size=5, **opts)
    ones = simulate(controller, road, samples=21, chunk_size=1, **opts)
    stats = simulate(controller, road, samples=21, chunk_size=7, record="stats", **opts)
    tail = simulate(controller, road, samples=9, first_vehicle=12, chunk_size=4, **opts)
    for k in OUTPUTS:
        np.testing.assert_array_equal(whole.signals[k], pieces.signals[k])
        np.testing.assert_array_equal(whole.signals[k], ones.signals[k])
        np.testing.assert_array_equal(whole.signals[k][12:], tail.signals[k])
        np.testing.assert_array_equal(whole.peak[k], stats.peak[k])
        np.testing.assert_allclose(whole.rms[k], stats.rms[k], rtol=1e-13, atol=0)
    np.testing.assert_array_equal(whole.ms[12:], tail.ms)


def test_stats_mode_streams_rms_and_peak():
    controller = make_controller("pid", PAPER_VEHICLE)
    road = RandomRoad("D", 50.0)
    series = simulate(controller, road, duration=1.0, warmup=0.3, samples=10, seed=2)
    stats = simulate(controller, road, duration=1.0, warmup=0.3, samples=10, seed=2,
                     record="stats")
    for k in OUTPUTS:
        sig = series.signals[k]
        np.testing.assert_allclose(stats.rms_samples[k], np.sqrt(np.mean(sig**2, axis=1)),
                                   rtol=1e-12)
        np.testing.assert_allclose(stats.rms[k], series.rms[k], rtol=1e-12)
        np.testing.assert_array_equal(stats.peak[k], np.max(np.abs(sig), axis=1))
    assert stats.signals is None


def test_diverging_cars_are_flagged_in_both_modes():
    # Ki < 0: spectral radius about 6, so the loop overflows within a few hundred steps
    unstable = make_controller("pid", PAPER_VEHICLE, gains=(0.0, -5e6, 0.0))
    mixed = {"pid": unstable, "passive": make_controller("passive", PAPER_VEHICLE)}
    for name, ctrl in mixed.items():
        opts = dict(duration=1.0, samples=9, seed=1, allow_unstable=True)
        a = simulate(ctrl, RandomRoad("C", 35.0), **opts)
        b = simulate(ctrl, RandomRoad("C", 35.0), record="stats", **opts)
        expected = "diverged" if name == "pid" else "ok"
        assert (a.status == expected).all() and (b.status == expected).all()


def test_progress_counts_every_car_once():
    calls = []
    simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad(), duration=0.1,
             samples=23, chunk_size=5, record="stats", progress=calls.append)
    assert calls == [5, 5, 5, 5, 3]


def test_bad_chunk_size_is_refused():
    with pytest.raises(SuspensionError, match="chunk_size must be an integer >= 1; got 0"):
        simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad(), chunk_size=0)


def test_negative_seed_is_refused():
    with pytest.raises(SuspensionError, match="seed must be an integer >= 0; got -1"):
        simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad(), seed=-1)


def test_negative_first_vehicle_is_refused():
    with pytest.raises(SuspensionError, match="first_vehicle must be an integer >= 0; got -2"):
        simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad(), first_vehicle=-2)


def _run_cli(args, monkeypatch, terminal):
    from click.testing import CliRunner

    from suspensim.cli import cli
    from suspensim.cli import run as run_module

    monkeypatch.setattr(run_module, "stdout_is_terminal", lambda: terminal)
    return CliRunner().invoke(cli, ["simulate", "--controller", "passive", "--samples", "300",
                                    "--duration", "0.05", *args])


def test_cli_progress_bar_only_on_a_terminal_without_json(monkeypatch):
    shown = _run_cli([], monkeypatch, terminal=True)
    assert shown.exit_code == 0, shown.output
    assert "300/300" in shown.stderr
    for args, terminal in (([], False), (["--json"], True)):
        quiet = _run_cli(args, monkeypatch, terminal)
        assert quiet.exit_code == 0, quiet.output
        assert "car/s" not in quiet.stderr and "300/300" not in quiet.stderr


def test_finite_values_with_an_overflowing_rms_are_diverged_in_both_modes():
    # after 0.5 s every value is still finite (~1e226) but their squares overflow
    unstable = make_controller("pid", PAPER_VEHICLE, gains=(0.0, -5e6, 0.0))
    opts = dict(duration=0.5, samples=5, seed=1, allow_unstable=True)
    series = simulate(unstable, RandomRoad("C", 35.0), **opts)
    stats = simulate(unstable, RandomRoad("C", 35.0), record="stats", **opts)
    assert all(np.isfinite(v).all() for v in series.signals.values())
    assert not np.isfinite(series.rms["force"]).any()
    assert (series.status == "diverged").all() and (stats.status == "diverged").all()
    for k in OUTPUTS:
        np.testing.assert_array_equal(series.rms[k], stats.rms[k])
        np.testing.assert_array_equal(series.peak[k], stats.peak[k])


def _kernel_args(name, road, n, steps, seed=5):
    controller = make_controller(name, PAPER_VEHICLE)
    batch = sample_batch(PAPER_VEHICLE, PAPER_RANGES, seed, range(n))
    loop = closed_loop(batch, controller.law(DT), road, DEFAULT_NOISE, DT, comfort=True)
    random_road = isinstance(road, RandomRoad)
    w = np.zeros(0) if random_road else road.velocity_input(DT, steps)
    zr0 = 0.0 if random_road else float(road.profile(np.array([0.0]))[0])
    std = road.height_std if random_road else 0.0
    sources = np.array([0 if random_road else _kernel.DETERMINISTIC, 1, 1], dtype=np.int64)
    return (loop.F, loop.G, loop.H, loop.J, _kernel.seed_words(seed), 0,
            np.array([1, 2], dtype=np.uint64), sources, random_road, loop.states["road"].start,
            zr0, std, np.zeros((0, 0)), w, 0, steps), loop.hold


def _run(kernel, args, n, steps, series):
    from suspensim.simulation import _NO_LIMIT

    args, hold = args
    ny = len(COMFORT_OUTPUTS)
    out = np.empty((n, ny, steps)) if series else np.empty((0, 0, 0))
    sq, pk, fin = np.empty((n, ny)), np.empty((n, ny)), np.empty(n, dtype=np.bool_)
    s4 = np.empty(n)
    outer = np.empty((n, hold.size * (hold.size + 1) // 2))
    kernel(*args, *_NO_LIMIT, ny - 1, hold.P, hold.clip_input, out, sq, pk, s4, outer, fin)
    return out, sq, pk, s4, fin, outer


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
@pytest.mark.parametrize("road", [RandomRoad("C", 35.0), Bump()], ids=["random", "bump"])
def test_narrow_kernel_is_bit_identical_to_the_lanes(name, road):
    n, steps = 3, 700  # three cars: the lane kernel pads them to a group of eight
    args = _kernel_args(name, road, n, steps)
    for series in (True, False):
        narrow = _run(_kernel.run_narrow, args, n, steps, series)
        lanes = _run(_kernel.run_lanes, args, n, steps, series)
        for a, b in zip(narrow, lanes):
            np.testing.assert_array_equal(a, b)
    assert narrow[4].all() and np.all(narrow[1][:, OUTPUTS.index("acc")] > 0)
    assert np.all(narrow[3] > 0)


def test_single_car_run_uses_the_narrow_path_and_matches_a_batch():
    from suspensim import simulation

    assert simulation.NARROW >= 1
    controller = make_controller("fslqr", PAPER_VEHICLE)
    one = simulate(controller, RandomRoad("C", 35.0), duration=0.6, samples=1, seed=8)
    batch = simulate(controller, RandomRoad("C", 35.0), duration=0.6, samples=12, seed=8)
    for k in OUTPUTS:
        np.testing.assert_array_equal(one.signals[k][0], batch.signals[k][0])
        np.testing.assert_array_equal(one.rms[k][0], batch.rms[k][0])


_SCALAR_BUILD = """
import sys
import numpy as np
from numba.core import config
config.SLP_VECTORIZE = 0
from suspensim import _kernel, simulation
# the plain dispatcher: no SLP vectoriser (and no staged forces, chosen pairs or delay
# line: the quarter car has none)
simulation.run_lanes = lambda *args: _kernel._run_lanes(*args, _kernel._NO_STAGE,
                                                    _kernel._NO_PAIRS, *_kernel._NO_DELAY)
from suspensim.controllers import make_controller
from suspensim.roads import RandomRoad
from suspensim.vehicle import PAPER_VEHICLE
r = simulation.simulate(make_controller("fslqr", PAPER_VEHICLE), RandomRoad("C", 35.0),
                        duration=0.5, samples=21, seed=7, record="stats", comfort=True)
np.save(sys.argv[1], np.concatenate([r.rms[k] for k in r.rms] + [r.peak[k] for k in r.peak]
                                    + [r.vdv]))
"""


@pytest.mark.slow
def test_vectorised_kernel_is_bit_identical_to_the_scalar_build(tmp_path):
    """The SLP-vectorised lanes against a fresh build of the same kernel without SLP."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_SLP_VECTORIZE="0")
    subprocess.run([sys.executable, "-c", _SCALAR_BUILD, str(tmp_path / "scalar.npy")],
                   env=env, check=True, timeout=300)
    r = simulate(make_controller("fslqr", PAPER_VEHICLE), RandomRoad("C", 35.0), duration=0.5,
                 samples=21, seed=7, record="stats", comfort=True)
    mine = np.concatenate([r.rms[k] for k in r.rms] + [r.peak[k] for k in r.peak] + [r.vdv])
    np.testing.assert_array_equal(mine, np.load(tmp_path / "scalar.npy"))


def test_every_signature_compiles_with_the_slp_vectoriser():
    """A second signature of a kernel (other argument types: a read-only array here, a
    whole car after a quarter car in use) is compiled with the vectoriser on too, not
    only the first one; each call with compiled types goes straight to the kernel."""
    import re

    from numba import njit

    @njit
    def four(a, out, S, pairs, heads, tap_state, tap_chain, tap_lag, ring0):
        v0, v1, v2, v3 = a[0] * 3.0, a[1] * 3.0, a[2] * 3.0, a[3] * 3.0
        out[0], out[1], out[2], out[3] = v0, v1, v2, v3

    call = _kernel._slp_vectorised(four)
    read_only = np.arange(4.0)
    read_only.flags.writeable = False
    for a in (np.arange(4.0), read_only, np.arange(4.0)):
        out = np.zeros(4)
        call(a, out)
        np.testing.assert_array_equal(out, 3.0 * np.arange(4.0))
    assert len(four.overloads) == 2
    for sig in four.overloads:
        assert re.search(r"\bv?mulpd\s", four.inspect_asm(sig)), sig
        assert _kernel.compiled_for(four, (np.zeros(4) if "readonly" not in str(sig[0])
                                           else read_only, out, _kernel._NO_STAGE,
                                           _kernel._NO_PAIRS, *_kernel._NO_DELAY))
    assert not _kernel.compiled_for(four, (np.zeros(4, dtype=np.float32), out,
                                           _kernel._NO_STAGE, _kernel._NO_PAIRS,
                                           *_kernel._NO_DELAY))


def test_a_call_of_known_argument_types_skips_typeof(monkeypatch):
    """Once a call's argument types were found compiled, the next call of the same types
    goes to the kernel by their fingerprints, without ``typeof`` (``compiled_for``); other
    types (a read-only array) are still looked up, and compiled with the vectoriser."""
    from numba import njit

    @njit
    def twice(a, out, S, pairs, heads, tap_state, tap_chain, tap_lag, ring0):
        out[0] = 2.0 * a[0]

    call = _kernel._slp_vectorised(twice)
    looked_up = []
    compiled_for = _kernel.compiled_for
    monkeypatch.setattr(_kernel, "compiled_for",
                        lambda k, args: looked_up.append(1) or compiled_for(k, args))
    out = np.zeros(1)
    for _ in range(3):
        call(np.ones(1), out)
    # compiled by the first call, found compiled by the second, known by the third
    assert len(looked_up) == 2 and out[0] == 2.0
    read_only = np.ones(1)
    read_only.flags.writeable = False
    call(read_only, out)
    assert len(looked_up) == 3 and len(twice.overloads) == 2
