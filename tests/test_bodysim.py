"""The half and the full car in the compiled simulator, against the exact statistics."""

import numpy as np
import pytest

from suspensim import RandomRoad
from suspensim._checks import SuspensionError
from suspensim.bodies import BodyMassRanges, FullCar, HalfCar
from suspensim.bodyloop import WheelbaseDelay
from suspensim.bodysim import body_lqr_weights, exact_body_rms
from suspensim.controllers import make_controller
from suspensim.roads import Bump, Profile
from suspensim.simulation import simulate
from suspensim.vehicle import PAPER_VEHICLE, QuarterCar

OTHER = FullCar(ms=900.0, iy=1300.0, ix=320.0, a=1.0, b=1.6, track=1.45,
                mu=(30.0, 30.0, 45.0, 45.0), ks=(26000.0, 26000.0, 21000.0, 21000.0),
                cs=1000.0, kt=190000.0)


def _ratio_within_sampling_error(result, road, tracks="independent", names=None):
    """Each car's Monte Carlo RMS over its exact one: their mean is 1 within 4 standard
    errors of the mean over the independent cars."""
    s = result.settings
    names = names or [k for k in result.rms if not k.startswith("road_height")]
    for name in names:
        ratios = []
        for i, car in enumerate(s["cars"]):
            exact = exact_body_rms([car], s["law"], road, dt=s["dt"], tracks=tracks,
                                   noise=s["noise"], instant=result.instant)[name]
            if exact == 0.0:  # the passive car's forces
                assert result.rms[name][i] == 0.0
                continue
            ratios.append(result.rms[name][i] / exact)
        if not ratios:
            continue
        ratios = np.array(ratios)
        se = ratios.std(ddof=1) / np.sqrt(len(ratios))
        assert abs(ratios.mean() - 1.0) < 4 * se + 2e-3, (name, ratios.mean(), se)


@pytest.mark.parametrize("car,name", [(HalfCar(), "passive"), (OTHER, "lqr")],
                         ids=["half-passive", "full-lqr"])
def test_whole_car_monte_carlo_agrees_with_the_exact_rms(car, name):
    road = RandomRoad("C", 90.0)
    r = simulate(make_controller(name, PAPER_VEHICLE), road, car=car, duration=12.0,
                 samples=10, seed=4, record="stats")
    assert r.instant == "continuous" and (r.status == "ok").all()
    assert "pitch_acc" in r.rms and f"swsc_{car.corners[0]}" in r.rms
    _ratio_within_sampling_error(r, road, names=["acc", "pitch_acc",
                                                 f"swsc_{car.corners[0]}",
                                                 f"dtlc_{car.corners[-1]}",
                                                 f"force_{car.corners[0]}"])


def test_sampled_masses_follow_the_body_ranges():
    r = simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad("C", 60.0),
                 car=HalfCar(), duration=0.2, samples=6, seed=1, record="stats")
    nominal = HalfCar()
    assert np.all(np.abs(r.ms / nominal.ms - 1) <= BodyMassRanges().ms_spread + 1e-12)
    assert len(set(r.ms)) == 6
    fixed = simulate(make_controller("passive", PAPER_VEHICLE), RandomRoad("C", 60.0),
                     car=HalfCar(), duration=0.2, samples=3, seed=1, ranges=None,
                     record="stats")
    assert np.all(fixed.ms == nominal.ms)


def test_rear_wheels_meet_the_front_road_one_wheelbase_later():
    car, road = FullCar(), RandomRoad("D", 97.2)  # 2.7 m at 27 m/s: 100 steps exactly
    delay = WheelbaseDelay.of(car.wheelbase, road.speed, 1e-3)
    assert delay.fraction == 0.0
    r = simulate(make_controller("passive", PAPER_VEHICLE), road, car=car, duration=0.5,
                 samples=2, seed=3, ranges=None)
    for side in "lr":
        front, rear = r.signals[f"road_height_f{side}"], r.signals[f"road_height_r{side}"]
        np.testing.assert_array_equal(rear[:, delay.steps:], front[:, :-delay.steps])
    assert not np.array_equal(r.signals["road_height_fl"], r.signals["road_height_fr"])


def test_identical_tracks_never_roll_in_the_simulator():
    r = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 80.0), car=FullCar(),
                 duration=1.0, samples=2, seed=5, tracks="identical", start="rest")
    np.testing.assert_array_equal(r.signals["road_height_fl"], r.signals["road_height_fr"])
    # round-off only: the gain and the geometry are symmetric to the last few digits
    assert np.abs(r.signals["roll_acc"]).max() <= 1e-9 * np.abs(r.signals["acc"]).max()


def test_same_numbers_whatever_the_chunking():
    opts = dict(car=HalfCar(), duration=0.4, samples=11, seed=9)
    c = make_controller("lqr", PAPER_VEHICLE)
    one = simulate(c, RandomRoad("C", 70.0), chunk_size=256, **opts)
    split = simulate(c, RandomRoad("C", 70.0), chunk_size=3, **opts)
    for k in one.signals:
        np.testing.assert_array_equal(one.signals[k], split.signals[k])


@pytest.mark.parametrize("samples, chunk", [(70, 256), (40, 256), (5, 2)])
def test_progress_counts_every_car_once(samples, chunk):
    """The progress callback hears of each block once, the last one too (whose RMS is
    computed group by group): 70 cars are blocks of 64 and 6, 40 one block of two
    groups, 5 in chunks of 2 the narrow kernel's."""
    done = []
    simulate(make_controller("fslqr", PAPER_VEHICLE), RandomRoad("C", 70.0), car=FullCar(),
             duration=0.05, samples=samples, seed=3, chunk_size=chunk, start="rest",
             progress=done.append, record="stats")
    assert sum(done) == samples and all(d > 0 for d in done)


def test_last_block_by_groups_is_the_whole_blocks_rms():
    """The last block's RMS, group by group as the groups finish, is the RMS of the same
    cars in a block of their own, bit for bit (40 cars: one block of two groups; 70
    cars: blocks of 64 and 6)."""
    c, road = make_controller("fslqr", PAPER_VEHICLE), RandomRoad("C", 70.0)
    opts = dict(car=FullCar(), duration=0.2, seed=5, start="rest", record="stats")
    both = simulate(c, road, samples=70, **opts)
    first = simulate(c, road, samples=40, **opts)
    for k in both.rms:
        np.testing.assert_array_equal(both.rms[k][:40], first.rms[k])
        np.testing.assert_array_equal(both.rms_samples[k][:40], first.rms_samples[k])


def test_lqr_weights_map_every_corner():
    assert body_lqr_weights((2.0, 1.0, 5.0, 0.0)) == {"swsc": 2.0, "dtlc": 1.0,
                                                      "acc_corners": 5.0, "force": 1e-8}


@pytest.mark.parametrize("name", ["pid", "lqg"])
def test_other_controllers_are_refused_naming_what_works(name):
    car = QuarterCar(ms=300, mu=60, cs=1000, ks=16000, kt=190000, ct=0)
    with pytest.raises(SuspensionError, match="passive, lqr") as info:
        simulate(make_controller(name, car), RandomRoad("C", 60.0), car=HalfCar(),
                 duration=0.1)
    assert info.value.argument == "controller"


def test_whole_car_refusals_name_their_argument():
    p = make_controller("passive", PAPER_VEHICLE)
    cases = [(dict(road=Profile((0.0, 100.0), (0.0, 0.01))), "road"),
             (dict(comfort=1), "comfort"),
             (dict(tracks="coherent-ish"), "tracks")]
    for change, argument in cases:
        kwargs = dict(road=RandomRoad("C", 60.0), car=FullCar(), duration=0.1) | change
        with pytest.raises(SuspensionError) as info:
            simulate(p, **kwargs)
        assert info.value.argument == argument


def _kernel_both_ways(loop, n, steps, x0, kernel):
    """The kernel on ``loop`` (n copies) with every state dense, and with its delay
    lines as ring buffers: sums of squares, peaks and the series of both."""
    from suspensim._kernel import seed_words
    from suspensim.bodysim import compact_delay, compacted
    from suspensim.sampling import ROAD_STREAM

    F, G, H, J = (np.repeat(m, n, axis=0) for m in (loop.F, loop.G, loop.H, loop.J))
    runs = []
    for ring in (False, True):
        delay = compact_delay(F, G, loop.states["delay"], H) if ring else None
        Fk, Gk, Hk = compacted(delay, F, G, H)
        start = x0 if delay is None or not x0.shape[0] else x0[:, delay.keep]
        nd, ny = Gk.shape[2], Hk.shape[1]
        sq, peak, out = np.empty((n, ny)), np.empty((n, ny)), np.empty((n, ny, steps))
        kernel(Fk, Gk, Hk, J, seed_words(4), 0, np.array([ROAD_STREAM], dtype=np.uint64),
               np.zeros(nd, dtype=np.int64), True, -1, 0.0, 0.0, start, np.zeros(0), 3,
               steps, np.inf, np.zeros((0, 1, 1)), np.zeros((0, 1, 1)), np.zeros((0, 1, 1)),
               -1, -1, np.zeros((n, 0, Fk.shape[1] + nd)), np.zeros((n, 0, 1)), out, sq,
               peak, np.zeros(0), np.empty((n, 0)), np.ones(n, dtype=bool),
               delay=None if delay is None else delay.kernel_args(x0, n))
        runs.append((sq, peak, out))
    return runs


@pytest.mark.parametrize("kernel_name", ["run_lanes", "run_narrow"])
@pytest.mark.parametrize("tracks", ["independent", "coherent"])
def test_delay_lines_as_ring_buffers_are_the_dense_loop_bit_for_bit(kernel_name, tracks):
    from suspensim import _kernel
    from suspensim.bodyloop import body_closed_loop, body_closed_loops
    from suspensim.bodysim import body_gain, compact_delay, compacted

    car = OTHER
    loop = body_closed_loop(car, RandomRoad("C", 83.0), gain=body_gain(
        make_controller("lqr", PAPER_VEHICLE), car), tracks=tracks)
    steps = WheelbaseDelay.of(car.wheelbase, 83.0 / 3.6, 1e-3).steps
    # the delay line is one chain per track; only its last states are read
    delay = compact_delay(loop.F, loop.G, loop.states["delay"], loop.H)
    assert len(delay.links) == 2 and delay.size > steps + 1 >= delay.size // 2
    links = sum(len(chain) for chain in delay.links)
    assert links >= 2 * steps and loop.n_states - len(delay.keep) == links - len(delay.tap_state)
    assert len(delay.keep) <= 36  # the car, its held forces, the roads and the taps
    for chain, lag in zip(delay.tap_chain, delay.tap_lag):
        assert len(delay.links[chain]) - 2 <= lag <= len(delay.links[chain])
    # a matrix over [xi; d] (a hold's P) keeps its inputs' columns
    P = np.concatenate([loop.H, loop.J], axis=2)
    *_, Hc, Pc = compacted(delay, loop.F, loop.G, loop.H, P)
    np.testing.assert_array_equal(Pc, np.concatenate([Hc, loop.J], axis=2))
    n = 9 if kernel_name == "run_lanes" else 2
    # a start in the stationary state's neighbourhood fills the rings' history
    x0 = np.random.default_rng(2).standard_normal((n, loop.n_states)) * 1e-3
    for start in (np.empty((0, 0)), x0):
        dense, ring = _kernel_both_ways(loop, n, 4 * steps, start, getattr(_kernel, kernel_name))
        for a, b in zip(dense, ring):
            np.testing.assert_array_equal(a, b)


def test_rear_wheels_meet_the_bump_one_wheelbase_later():
    car = FullCar()
    for speed_kmh in (97.2, 100.0):  # 100 steps exactly; 97.2 steps, interpolated
        bump = Bump(speed_kmh=speed_kmh, start=0.05, side="left")
        delay = WheelbaseDelay.of(car.wheelbase, bump.speed, 1e-3)
        r = simulate(make_controller("passive", PAPER_VEHICLE), bump, car=car,
                     duration=0.6, samples=1, ranges=None)
        t = r.time
        front = bump.profile(t)
        np.testing.assert_allclose(r.signals["road_height_fl"][0], front, atol=1e-15)
        c = delay.weights
        rear = sum(c[j] * np.concatenate([np.zeros(j), front[:len(t) - j]])
                   for j in range(len(c)))
        np.testing.assert_allclose(r.signals["road_height_rl"][0], rear, atol=1e-15)
        # the delay is the wheelbase's: the interpolation is within (w dt)^2 / 8 of it
        ahead = bump.profile(t - car.wheelbase / bump.speed)
        w = 2 * np.pi * bump.speed / bump.length
        assert np.abs(rear - ahead).max() <= bump.height * (w * 1e-3) ** 2 / 8 + 1e-15
        for right in ("road_height_fr", "road_height_rr"):
            assert not r.signals[right].any()


def test_a_bump_on_one_side_rolls_a_symmetric_car_on_both_it_does_not():
    car, lqr = FullCar(), make_controller("lqr", PAPER_VEHICLE)
    runs = {side: simulate(lqr, Bump(speed_kmh=50.0, side=side), car=car, duration=1.5,
                           samples=1, ranges=None)
            for side in ("left", "right", "both")}
    left, right, both = (runs[s].signals for s in ("left", "right", "both"))
    scale = np.abs(left["roll_acc"]).max()
    assert scale > 0.1 * np.abs(left["pitch_acc"]).max()
    # round-off only: the gain and the geometry are symmetric to the last few digits
    assert np.abs(both["roll_acc"]).max() <= 1e-9 * scale
    np.testing.assert_allclose(right["roll_acc"], -left["roll_acc"], atol=1e-9 * scale)
    np.testing.assert_allclose(right["swsc_fr"], left["swsc_fl"], atol=1e-9)
    # a linear car: the two sides' responses add up to the bump under both
    np.testing.assert_allclose(left["acc"] + right["acc"], both["acc"],
                               atol=1e-9 * np.abs(both["acc"]).max())


@pytest.mark.parametrize("car", [
    HalfCar(),
    HalfCar(ms=450.0, iy=700.0, a=1.1, b=1.4, mu=(28.0, 36.0), ks=(17000.0, 14000.0),
            cs=(1100.0, 900.0), kt=180000.0, ct=50.0),
], ids=["example", "other"])
def test_half_car_on_a_bump_against_the_continuous_car(car):
    from scipy.integrate import solve_ivp

    from suspensim.bodies import state_space

    bump = Bump(height=0.04, length=3.0, speed_kmh=54.0, start=0.02)
    tau = car.wheelbase / bump.speed
    wn = 2 * np.pi * bump.speed / bump.length

    def velocity(t):  # d/dt of eq. 23, the cosine bump
        s = t - bump.start
        return np.where((s >= 0) & (s <= bump.duration),
                        0.5 * bump.height * wn * np.sin(wn * s), 0.0)

    ss = state_space(car)
    dt, duration = 1e-3, 1.2
    t = dt * np.arange(int(round(duration / dt)))
    sol = solve_ivp(lambda s, x: ss.A @ x + ss.E @ np.array([velocity(s), velocity(s - tau)]),
                    (0.0, t[-1]), np.zeros(ss.A.shape[0]), t_eval=t, rtol=1e-10,
                    atol=1e-13, max_step=dt / 4)
    y = ss.C @ sol.y
    r = simulate(make_controller("passive", PAPER_VEHICLE), bump, car=car, duration=duration,
                 dt=dt, samples=1, ranges=None)
    for name in ("swsc_f", "swsc_r", "dtlc_f", "dtlc_r", "acc", "pitch_acc", "acc_r"):
        ours, theirs = r.signals[name][0], y[ss.outputs.index(name)]
        # the simulator's road is linear between the samples: O((w dt)^2) of the bump
        assert np.abs(ours - theirs).max() <= 2e-3 * np.abs(theirs).max(), name


@pytest.mark.parametrize("car,name,tracks", [
    (HalfCar(), "passive", "independent"),
    (OTHER, "lqr", "independent"),
    (FullCar(), "lqr", "coherent"),
])
def test_block_stationary_covariance_is_bartels_stewarts(car, name, tracks):
    import scipy.linalg

    from suspensim.bodyloop import body_closed_loop, body_closed_loops
    from suspensim.bodyloop import block_stationary_covariance as stationary_covariance
    from suspensim.bodysim import body_gain

    loop = body_closed_loop(car, RandomRoad("C", 90.0), tracks=tracks,
                            gain=body_gain(make_controller(name, PAPER_VEHICLE), car))
    F, G = loop.F[0], loop.G[0]
    S, road_part = stationary_covariance(F, G, loop.states["road"])
    assert road_part is not None  # the block solve, not the fallback
    # Bartels and Stewart on the whole loop, refined twice on its residual (alone it is
    # off by up to 4e-4 of the scale here: the shift chain makes the whole solve
    # ill-conditioned; refined once its residual is still 1e-9 on the full car)
    whole = scipy.linalg.solve_discrete_lyapunov(F, G @ G.T)
    for _ in range(2):
        whole = whole + scipy.linalg.solve_discrete_lyapunov(
            F, F @ whole @ F.T + G @ G.T - whole)
    scale = np.sqrt(np.outer(np.diag(whole), np.diag(whole)))
    np.testing.assert_allclose(S / np.where(scale > 0, scale, 1.0),
                               whole / np.where(scale > 0, scale, 1.0), atol=1e-6)
    np.testing.assert_allclose(S, F @ S @ F.T + G @ G.T, atol=1e-12 * np.abs(S).max())
    again, _ = stationary_covariance(F, G, loop.states["road"], road_part)
    np.testing.assert_array_equal(again, S)


@pytest.mark.parametrize("car,name", [
    (FullCar(), "fslqr"),
    (FullCar(), "h2"),
    (FullCar(), "skyhook"),
    (HalfCar(), "skyhook"),
    (OTHER, "fslqr"),
])
def test_a_whole_cars_stationary_covariance_holds_in_every_entry(car, name):
    """``S = F S F' + G G'`` entry by entry, each relative to its own two variances: the
    loop of a law with its forces (newtons) beside travel (metres) and rates. Solved on
    the loop as it is, scipy's Bartels and Stewart was off by up to 1.8e-3 in these
    units (the H2 full car; a residual measured against the largest entry, a force's
    variance, did not see it); the car's block against the Kronecker product's direct
    solve of the same equation, refined."""
    import scipy.linalg

    from suspensim import bodysim
    from suspensim.bodyloop import body_closed_loop, stationary_covariance
    from suspensim.closedloop import solve_stein
    from suspensim.sensors import DEFAULT_NOISE

    law = bodysim.body_law(make_controller(name, PAPER_VEHICLE), car, 1e-3)
    loop = body_closed_loop(car, RandomRoad("C", 100.0), law=law, noise=DEFAULT_NOISE)
    S = stationary_covariance(loop)
    F, G = loop.F[0], loop.G[0]
    d = np.sqrt(np.diag(S))
    assert np.abs((S - F @ S @ F.T - G @ G.T) / np.outer(d, d)).max() < 1e-11
    r0 = loop.states["road"].start
    A, Q = F[:r0, :r0], G[:r0] @ G[:r0].T + 1e-6 * np.eye(r0)
    # the Kronecker solve is ill-conditioned too (rcond 1e-24 on H2's): refined once
    direct = scipy.linalg.solve_discrete_lyapunov(A, Q, method="direct")
    direct = direct + scipy.linalg.solve_discrete_lyapunov(A, A @ direct @ A.T + Q - direct,
                                                           method="direct")
    X = solve_stein(A, Q)
    d = np.sqrt(np.diag(direct))
    assert np.abs((X - direct) / np.outer(d, d)).max() < 1e-9


def test_identical_tracks_start_stationary():
    r = simulate(make_controller("lqr", PAPER_VEHICLE), RandomRoad("C", 80.0), car=FullCar(),
                 duration=0.3, samples=2, seed=5, tracks="identical")
    assert r.settings["start"] == "stationary" and r.ok.all()
    # the same road under both sides, drawn from its singular covariance: to round-off
    np.testing.assert_allclose(r.signals["road_height_fl"], r.signals["road_height_fr"],
                               rtol=0, atol=1e-12)
    # no roll but round-off: the held forces (N) and the body's rates share the start's
    # eigen-decomposition, whose round-off at the forces' scale leaks about 1e-7 into roll
    assert np.abs(r.signals["roll_acc"]).max() <= 1e-6 * np.abs(r.signals["acc"]).max()


@pytest.mark.parametrize("car,name,options", [
    (HalfCar(), "fslqr", {"comfort": True}),
    (OTHER, "fslqr", {}),
    (FullCar(), "lqr", {"instant": "samples"}),
    (FullCar(), "h2", {"actuator": __import__("suspensim.actuator", fromlist=["Actuator"])
                       .Actuator(bandwidth_hz=25.0)}),
])
def test_the_staged_forces_run_as_the_dense_loop(monkeypatch, car, name, options):
    """The kernel runs a whole car's loop with quantities staged (computed once per step,
    then read by the rows they move); the same loop over ``[xi; d]`` alone, every row
    reading the law's every term, gives the same numbers to rounding."""
    import dataclasses

    from suspensim import bodysim
    from suspensim.bodyloop import body_closed_loop, body_closed_loops

    ctrl = make_controller(name, PAPER_VEHICLE)
    run = dict(car=car, duration=0.4, samples=9, seed=11, record="series", **options)
    staged = simulate(ctrl, RandomRoad("D", 80.0), **run)
    loop = body_closed_loop(car, RandomRoad("D", 80.0), law=bodysim.body_law(ctrl, car, 1e-3))
    assert loop.staged is not None and loop.command.shape[1] == len(car.corners)
    ns = loop.n_states
    # the collapsed loop is the staged one with its staged quantities substituted
    K = loop.staged.command[0]
    nd = loop.G.shape[2]
    # the kernel's stage, row by row (each reading the rows before it), is the same v
    stage = loop.staged.stage[0]
    assert stage.shape == (K.shape[0], ns + nd + K.shape[0])
    assert not np.any(stage[:, ns + nd:][np.triu_indices(K.shape[0])])
    v = np.zeros_like(K)
    for i in range(K.shape[0]):
        v[i] = stage[i, :ns + nd] + stage[i, ns + nd:] @ v
    np.testing.assert_allclose(v, K, rtol=0, atol=1e-13 * np.abs(K).max())
    np.testing.assert_allclose(loop.F[0], loop.staged.F[0] + loop.staged.G[0][:, nd:] @ K[:, :ns],
                               rtol=0, atol=1e-13 * np.abs(loop.F).max())
    monkeypatch.setattr(bodysim, "body_closed_loops", lambda *a, **k: dataclasses.replace(
        body_closed_loops(*a, **k), staged=None))
    dense = simulate(ctrl, RandomRoad("D", 80.0), **run)
    for k in staged.rms:
        scale = np.abs(dense.signals[k]).max() + 1e-300
        np.testing.assert_allclose(staged.signals[k], dense.signals[k], rtol=0,
                                   atol=1e-11 * scale, err_msg=k)
        np.testing.assert_allclose(staged.rms[k], dense.rms[k], rtol=1e-11, err_msg=k)


@pytest.mark.parametrize("model,name,options", [
    ("full", "fslqr", {}),
    ("full", "lqr", {"comfort": True}),
    ("half", "h2", {"actuator": __import__("suspensim.actuator", fromlist=["Actuator"])
                    .Actuator(bandwidth_hz=25.0)}),
    ("full", "passive", {}),
])
def test_the_kernels_stage_gives_the_loop_over_xi_d(model, name, options):
    """The kernel's loop reads its staged quantities (the road under the wheels, the
    law's samples, its forces, the body's accelerations, each block from the ones
    before it): computed in that order, its next state, outputs and held quantities are
    the loop's over ``[xi; d]`` to rounding, for cars whose CG sits at different places
    (each its own corner geometry), a law of the sensors or of the state, a lag,
    comfort."""
    from suspensim import bodysim
    from suspensim.bodyloop import body_closed_loops
    from suspensim.sensors import DEFAULT_NOISE
    from suspensim.signals import corner_signals

    base = OTHER if model == "full" else HalfCar(ms=700.0, iy=1000.0, a=1.1, b=1.6)
    cars = [base, base.replace(a=base.a + 0.3, b=base.b - 0.3, ms=base.ms * 1.1)]
    law = None if name == "passive" else bodysim.body_law(
        make_controller(name, PAPER_VEHICLE), base, 1e-3)
    loop = body_closed_loops(cars, RandomRoad("C", 70.0), law=law, noise=DEFAULT_NOISE,
                             **options)
    run = loop.staged
    ns, nd = loop.n_states, loop.G.shape[2]
    nv = run.stage.shape[1]
    rng = np.random.default_rng(3)
    for b in range(len(cars)):
        xd = rng.standard_normal(ns + nd)
        z = np.concatenate([xd, np.zeros(nv)])
        for i in range(nv):
            z[ns + nd + i] = run.stage[b, i] @ z
        for staged_rows, rows in ((np.concatenate([run.F[b], run.G[b]], axis=1),
                                   np.concatenate([loop.F[b], loop.G[b]], axis=1)),
                                  (np.concatenate([run.H[b], run.J[b]], axis=1),
                                   np.concatenate([loop.H[b], loop.J[b]], axis=1)),
                                  (run.hold.P[b], loop.hold.P[b])):
            want = rows @ xd
            np.testing.assert_allclose(staged_rows @ z, want, rtol=0,
                                       atol=1e-12 * np.abs(rows).max() * np.abs(xd).max())
    # and each car's loop is its own (its geometry, not the first car's): as built alone
    for b, car in enumerate(cars):
        alone = body_closed_loops([car], RandomRoad("C", 70.0), law=law, noise=DEFAULT_NOISE,
                                  **options)
        for A, B in ((alone.F[0], loop.F[b]), (alone.G[0], loop.G[b]),
                     (alone.H[0], loop.H[b]), (alone.J[0], loop.J[b])):
            np.testing.assert_allclose(B, A, rtol=0, atol=1e-13 * np.abs(A).max())
    # the corners' accelerations read the body's: three terms each (two on a half car)
    corner = [loop.outputs.index(k) for k in corner_signals("acc", model)]
    terms = np.any(np.concatenate([run.H, run.J], axis=2)[:, corner] != 0.0, axis=0)
    assert np.all(np.count_nonzero(terms, axis=1) == (3 if model == "full" else 2))


def test_an_unstable_whole_car_is_named_by_its_monte_carlo_index():
    """The refusal names the car as the Monte Carlo counts it (``first_vehicle`` on), not
    its place in the block (sky-hook's default gain at 2 ms destabilises this full car)."""
    import re

    from suspensim._checks import UnstableDesignError

    with pytest.raises(UnstableDesignError, match="allow_unstable") as e:
        simulate(make_controller("skyhook", PAPER_VEHICLE), RandomRoad("C", 80.0),
                 car=FullCar(), dt=2e-3, duration=0.2, samples=3, first_vehicle=70)
    assert e.value.argument == "allow_unstable"
    assert 70 <= int(re.search(r"stabilise car (\d+):", str(e.value)).group(1)) <= 72


def test_a_car_alone_is_the_same_car_in_a_batch_bit_for_bit():
    """A car's numbers depend on the seed and its index only: alone or in a batch built
    at once, with its stationary start (a near-singular covariance with the Wk filter's
    states, whose draw magnifies any rounding) and sampled masses."""
    from suspensim.simulation import DEFAULT_NOISE

    ctrl = make_controller("lqr", PAPER_VEHICLE)
    run = dict(car=FullCar(), duration=0.3, seed=11, dt=2e-3, tracks="coherent",
               ranges=BodyMassRanges(), noise=DEFAULT_NOISE, comfort=True, record="series")
    alone = simulate(ctrl, RandomRoad("C", 100.0), samples=1, first_vehicle=2, **run)
    batch = simulate(ctrl, RandomRoad("C", 100.0), samples=9, **run)
    for k, v in alone.signals.items():
        np.testing.assert_array_equal(v[0], batch.signals[k][2], err_msg=k)


@pytest.mark.parametrize("car,road,options", [
    (FullCar(), RandomRoad("C", 100.0), {"tracks": "independent"}),
    (FullCar(), RandomRoad("C", 60.0), {"tracks": "coherent", "comfort": True}),
    (HalfCar(), RandomRoad("D", 45.0), {"actuator": "lag"}),
    (FullCar(), Bump(height=0.05, length=2.0, speed_kmh=40.0, side="left"), {"tracks": "independent"}),
], ids=["full", "coherent-comfort", "half-lag", "bump"])
def test_the_loop_built_on_the_kept_road_states_is_the_compacted_loop(car, road, options):
    """From rest the simulator builds a block's loop on the road states its ring buffers
    keep (:func:`bodysim.road_delay`) instead of compacting the whole loop: the kernel's
    matrices and delay lines are the same, bit for bit, and so is the Hold."""
    from suspensim import bodysim
    from suspensim.actuator import Actuator
    from suspensim.bodyloop import body_closed_loops
    from suspensim.simulation import DEFAULT_NOISE

    options = dict(options)
    if options.get("actuator") == "lag":
        options["actuator"] = Actuator(bandwidth_hz=30.0)
    tracks = options.pop("tracks", "independent")
    ctrl = make_controller("fslqr", PAPER_VEHICLE)
    law = bodysim.body_law(ctrl, car, 1e-3)
    cars = bodysim.body_cars(car, BodyMassRanges(), 5, range(6))
    build = dict(dt=1e-3, law=law, noise=DEFAULT_NOISE, tracks=tracks, **options)
    whole = body_closed_loops(cars, road, **build)
    dense = bodysim.kernel_matrices(whole)
    lines = bodysim.road_delay(car, road, 1e-3, tracks)
    assert lines is not None
    loop = body_closed_loops(cars, road, road_states=(lines.keep, lines.tap_state), **build)
    assert loop.n_states == dense[0].shape[1] < whole.n_states
    kept = bodysim.kernel_matrices(loop, lines)
    for a, b, name in zip(dense[:6], kept[:6], "FGHJPS"):
        np.testing.assert_array_equal(a, b, err_msg=name)
    for field in ("heads", "tap_state", "tap_chain", "tap_lag"):
        np.testing.assert_array_equal(getattr(dense[6], field), getattr(kept[6], field))
    assert dense[6].size == kept[6].size
    np.testing.assert_array_equal(loop.hold.M, whole.hold.M)


@pytest.mark.parametrize("options", [dict(record="stats", start="rest"),
                                     dict(record="series", start="stationary")])
def test_the_kernel_pool_gives_the_numbers_of_one_call_per_block(monkeypatch, options):
    """Each block's groups of 32 cars on a pool thread apiece (one Numba thread each) give
    the numbers of one kernel call per block over Numba's threads, bit for bit: 70 cars,
    blocks of 64 and 6, the pool's groups 32, 32 and 6."""
    from concurrent.futures import ThreadPoolExecutor

    import numba

    from suspensim import bodysim

    calls = []
    for name in ("run_lanes", "run_narrow"):
        kernel = getattr(bodysim, name)

        def counted(*args, kernel=kernel, **kw):
            calls.append(args[0].shape[0])
            return kernel(*args, **kw)

        monkeypatch.setattr(bodysim, name, counted)
    c = make_controller("fslqr", PAPER_VEHICLE)

    def run():
        calls.clear()
        r = simulate(c, RandomRoad("C", 90.0), car=FullCar(), duration=0.3, samples=70,
                     seed=4, **options)
        return r, list(calls)

    pooled, pooled_calls = run()
    monkeypatch.setattr(bodysim, "_kernel_pool",
                        lambda: (ThreadPoolExecutor(max_workers=1), False))
    whole, whole_calls = run()
    assert whole_calls == [64, 6]
    if numba.get_num_threads() > 1 and numba.threading_layer() != "workqueue":
        assert pooled_calls == [32, 32, 6]
    for k in whole.rms:
        np.testing.assert_array_equal(pooled.rms[k], whole.rms[k])
        np.testing.assert_array_equal(pooled.peak[k], whole.peak[k])
    if whole.signals is not None:
        for k in whole.signals:
            np.testing.assert_array_equal(pooled.signals[k], whole.signals[k])


def test_the_kernel_pool_keeps_the_callers_number_of_threads():
    """A caller that allows one Numba thread (``numba.set_num_threads``, a setting per
    thread) gets one: the pool's single thread runs on one Numba thread too."""
    import numba

    from suspensim import bodysim

    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        pool, grouped = bodysim._kernel_pool()
        with pool:
            assert pool.submit(numba.get_num_threads).result() == 1
        assert not grouped
    finally:
        numba.set_num_threads(before)
    pool, grouped = bodysim._kernel_pool()
    with pool:
        threads = pool.submit(numba.get_num_threads).result()
    assert threads == (1 if grouped else before)
