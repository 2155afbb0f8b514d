"""Half and full car: state space against Newton's law at every corner, files, bad input."""

import dataclasses

import numpy as np
import pytest

from suspensim import QuarterCar, SuspensionError
from suspensim.bodies import BodyMassRanges, FullCar, HalfCar, load_vehicle, state_space
from suspensim.signals import corner_signals, model_outputs, model_states, signal
from suspensim.vehicle import load_vehicle_toml

# a car whose every corner differs, with anti-roll bars and tyre damping
UNEVEN = FullCar(ms=1350.0, iy=2100.0, ix=520.0, a=1.1, b=1.6, track=(1.58, 1.52),
                 mu=(38.0, 36.0, 44.0, 42.0), ks=(32000.0, 31000.0, 27000.0, 28000.0),
                 cs=(1500.0, 1400.0, 1100.0, 1200.0), kt=(210000.0, 205000.0, 190000.0, 195000.0),
                 ct=(20.0, 15.0, 10.0, 5.0), z_max=(0.09, 0.09, 0.11, 0.11),
                 anti_roll_front=25000.0, anti_roll_rear=8000.0)
OTHER = QuarterCar(ms=300, mu=60, cs=1000, ks=16000, kt=190000, ct=0)


def _newton(car: FullCar, x, u, w):
    """x' of the full car from the forces at each corner, written out corner by corner.

    Heights are relative to the road at each wheel taken as 0 with velocity w; the body
    is rigid: its height at corner i is z + x_i theta + y_i phi.
    """
    d, e, (vz, vth, vph), vu = x[0:4], x[4:8], x[8:11], x[11:15]
    tf, tr = car.track
    xs = [car.a, car.a, -car.b, -car.b]
    ys = [tf / 2, -tf / 2, tr / 2, -tr / 2]
    width = [tf, tf, tr, tr]
    bar = [car.anti_roll_front, car.anti_roll_front, car.anti_roll_rear, car.anti_roll_rear]
    other = [1, 0, 3, 2]
    body_vel = [vz + xs[i] * vth + ys[i] * vph for i in range(4)]
    heave = pitch = roll = 0.0
    wheel_acc = []
    travel_rate = []
    for i in range(4):
        rate = body_vel[i] - vu[i]
        # the bar twists with the difference of its two sides' travels
        bar_force = bar[i] / width[i] ** 2 * (d[i] - d[other[i]])
        f = car.ks[i] * d[i] + car.cs[i] * rate + bar_force  # compresses body and wheel
        up = u[i] - f  # on the body at the corner
        heave += up
        pitch += xs[i] * up
        roll += ys[i] * up
        tyre = car.kt[i] * e[i] + car.ct[i] * (vu[i] - w[i])
        wheel_acc.append((f - u[i] - tyre) / car.mu[i])
        travel_rate.append(rate)
    tyre_rate = [vu[i] - w[i] for i in range(4)]
    return np.array(travel_rate + tyre_rate + [heave / car.ms, pitch / car.iy, roll / car.ix]
                    + wheel_acc)


def test_full_car_state_space_is_newtons_law_at_every_corner():
    ss = state_space(UNEVEN)
    rng = np.random.default_rng(7)
    for _ in range(5):
        x, u, w = rng.normal(size=15), rng.normal(size=4) * 500, rng.normal(size=4)
        want = _newton(UNEVEN, x, u, w)
        got = ss.A @ x + ss.B @ u + ss.E @ w
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)


def test_full_car_outputs_by_name():
    car = UNEVEN
    ss = state_space(car)
    rng = np.random.default_rng(3)
    x, u = rng.normal(size=15), rng.normal(size=4) * 500
    y = dict(zip(ss.outputs, ss.C @ x + ss.D @ u))
    rates = _newton(car, x, u, np.zeros(4))
    acc, pitch, roll = rates[8:11]
    tf, tr = car.track
    geometry = {"fl": (car.a, tf / 2), "fr": (car.a, -tf / 2), "rl": (-car.b, tr / 2),
                "rr": (-car.b, -tr / 2)}
    share = {"f": car.b / (car.a + car.b) / 2, "r": car.a / (car.a + car.b) / 2}
    assert y["acc"] == pytest.approx(acc) and y["pitch_acc"] == pytest.approx(pitch)
    assert y["roll_acc"] == pytest.approx(roll)
    for i, c in enumerate(("fl", "fr", "rl", "rr")):
        xc, yc = geometry[c]
        assert y[f"acc_{c}"] == pytest.approx(acc + xc * pitch + yc * roll)
        assert y[f"acc_measured_{c}"] == pytest.approx(y[f"acc_{c}"], rel=1e-14)
        assert y[f"swsc_{c}"] == pytest.approx(x[i] / car.z_max[i])
        load = car.ms * 9.81 * share[c[0]] + car.mu[i] * 9.81
        assert y[f"dtlc_{c}"] == pytest.approx(car.kt[i] * x[4 + i] / load)
        assert y[f"force_{c}"] == pytest.approx(u[i])
        assert y[f"travel_measured_{c}"] == pytest.approx(x[i], rel=1e-14)
    # the static loads carry the whole car
    assert car.static_tyre_load.sum() == pytest.approx((car.ms + sum(car.mu)) * 9.81)


def test_force_sign_and_corner_directions():
    """A force at FL pushes the body up there: heave up, front up (pitch +), left up (roll +)."""
    ss = state_space(FullCar())
    _, D = ss.output("acc")
    assert D[0] > 0
    assert ss.output("pitch_acc")[1][0] > 0 > ss.output("pitch_acc")[1][2]
    assert ss.output("roll_acc")[1][0] > 0 > ss.output("roll_acc")[1][1]
    i = ss.states.index("unsprung_velocity_fl")
    assert ss.B[i, 0] < 0  # and the wheel down


@pytest.mark.parametrize("car", [QuarterCar(), OTHER], ids=["paper", "other"])
def test_quarter_car_keeps_eq3_eq5_eq7_and_its_names(car):
    ss = state_space(car)
    m = car.matrices()
    np.testing.assert_allclose(ss.A, m.A, rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(ss.B, m.B)
    np.testing.assert_allclose(ss.E, m.E, rtol=1e-14, atol=1e-17)
    np.testing.assert_allclose(ss.C[:3], m.Cr, rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(ss.D[:3], m.Dr)
    np.testing.assert_allclose(ss.C[4:], m.Cs, rtol=1e-14, atol=1e-12)
    assert ss.outputs == ("swsc", "dtlc", "acc", "force", "travel_measured", "acc_measured")
    assert ss.states == ("suspension_travel", "tyre_deflection", "sprung_velocity",
                         "unsprung_velocity")


def test_half_car_is_the_full_cars_side_when_the_sides_move_together():
    """Left = right: the full car's heave-pitch state space is the half car's with the
    body's mass and pitch inertia halved."""
    full = FullCar(mu=(35, 35, 40, 40))
    half = HalfCar(ms=full.ms / 2, iy=full.iy / 2, a=full.a, b=full.b, mu=(35, 40))
    fs, hs = state_space(full), state_space(half)
    rng = np.random.default_rng(1)
    xh = rng.normal(size=8)
    # the half car's state on both sides of the full car, no roll
    d, e, v, vu = xh[0:2], xh[2:4], xh[4:6], xh[6:8]
    xf = np.r_[np.repeat(d, 2), np.repeat(e, 2), v, 0.0, np.repeat(vu, 2)]
    rf, rh = fs.A @ xf, hs.A @ xh
    np.testing.assert_allclose(rf[[0, 2, 4, 6, 8, 9, 11, 13]], rh, rtol=1e-12, atol=1e-9)
    assert rf[10] == pytest.approx(0.0, abs=1e-9)


def test_signals_of_every_corner_come_from_signals():
    assert corner_signals("dtlc", "full") == ("dtlc_fl", "dtlc_fr", "dtlc_rl", "dtlc_rr")
    assert model_states("full")[8:11] == ("sprung_velocity", "pitch_rate", "roll_rate")
    assert len(model_states("full")) == 15 and len(model_states("half")) == 8
    assert "acc_r" in model_outputs("half") and "roll_acc" not in model_outputs("half")
    assert signal("pitch_acc").unit == "rad/s^2" and signal("roll_rate").unit == "rad/s"
    assert signal("acc_fl").unit == "m/s^2" and signal("road_velocity_rr").unit == "m/s"
    assert state_space(HalfCar()).inputs == ("force_f", "force_r")
    assert state_space(FullCar()).disturbances[0] == "road_velocity_fl"


def test_anti_roll_bar_is_a_roll_stiffness_in_n_m_per_rad():
    """Body rolled by phi with the wheels held: the moment is -(ks t^2 + K_front + K_rear) phi."""
    car = FullCar(anti_roll_front=20000.0, anti_roll_rear=5000.0, track=1.5)
    ss = state_space(car)
    phi = 0.01
    x = np.zeros(15)
    x[0:4] = np.array([1, -1, 1, -1]) * 0.75 * phi  # travel = y_i phi, wheels at the road
    moment = (ss.A @ x)[10] * car.ix
    assert moment == pytest.approx(-(30000.0 * 1.5**2 + 25000.0) * phi)


def test_scalars_broadcast_and_lists_keep_corner_order():
    car = FullCar(ks=[1, 2, 3, 4], cs=900)
    assert car.ks == (1.0, 2.0, 3.0, 4.0) and car.cs == (900.0,) * 4
    assert FullCar(track=1.5).track == (1.5, 1.5)
    assert HalfCar(mu=50).mu == (50.0, 50.0)


@pytest.mark.parametrize("make, message, argument", [
    (lambda: FullCar(mu=[35, 35, 40]), r"mu must be one number or 4 \(FL, FR, RL, RR\); got 3",
     "mu"),
    (lambda: HalfCar(ks=[1, 2, 3]), r"ks must be one number or 2 \(F, R\); got 3", "ks"),
    (lambda: FullCar(kt=[1, 1, -1, 1]), "kt RL must be > 0; got -1", "kt"),
    (lambda: FullCar(ct=[0, 0, 0, -2]), "ct RR must be >= 0; got -2", "ct"),
    (lambda: FullCar(ix=0), "ix must be > 0; got 0", "ix"),
    (lambda: HalfCar(a=float("nan")), "a must be finite", "a"),
    (lambda: FullCar(track=[1, 2, 3]), r"track must be one number or 2 \(FRONT, REAR\)", "track"),
    (lambda: FullCar(anti_roll_rear=-1), "anti_roll_rear must be >= 0; got -1",
     "anti_roll_rear"),
    (lambda: FullCar(ms=True), "ms must be a number; got True", "ms"),
    (lambda: FullCar().replace(iz=3), r"unknown vehicle parameter\(s\) \['iz'\] of a full car",
     "iz"),
])
def test_bad_parameters_name_the_argument(make, message, argument):
    with pytest.raises(SuspensionError, match=message) as info:
        make()
    assert info.value.argument == argument


def test_mass_ranges_scale_the_inertias_with_the_body():
    car = UNEVEN
    low, high = BodyMassRanges(ms_spread=0.1, mu_spread=0.2).cars(car, [[0.0, 0.0], [1.0, 1.0]])
    assert low.ms == pytest.approx(0.9 * car.ms) and high.ms == pytest.approx(1.1 * car.ms)
    assert low.iy / low.ms == pytest.approx(car.iy / car.ms)
    assert high.ix / high.ms == pytest.approx(car.ix / car.ms)
    np.testing.assert_allclose(low.mu, np.array(car.mu) * 0.8)
    assert (low.a, low.track, low.ks) == (car.a, car.track, car.ks)
    assert len(BodyMassRanges().corners(HalfCar())) == 4
    # Table 1's relative spread by default, as the quarter car's ranges
    assert BodyMassRanges().ms_spread == pytest.approx(12 / 962)
    fixed = BodyMassRanges(ms_spread=0, mu_spread=0).cars(car, [[0.3, 0.9]])[0]
    assert fixed == car
    with pytest.raises(SuspensionError, match="ms_spread must be < 1"):
        BodyMassRanges(ms_spread=1.5)


def test_vehicle_files_of_every_model(tmp_path):
    full = tmp_path / "full.toml"
    full.write_text('model = "full"\nms = 1300.0\nmu = [35, 35, 40, 40]\ntrack = [1.6, 1.5]\n')
    car = load_vehicle(full)
    assert isinstance(car, FullCar) and car.ms == 1300.0 and car.track == (1.6, 1.5)
    assert car.ks == FullCar().ks
    half = tmp_path / "half.toml"
    half.write_text('[vehicle]\nmodel = "half"\nmu = [30, 45]\nks = 25000\n')
    car = load_vehicle(half)
    assert isinstance(car, HalfCar) and car.mu == (30.0, 45.0) and car.ks == (25000.0,) * 2
    quarter = tmp_path / "quarter.toml"
    quarter.write_text('model = "quarter"\nms = 900.0\n')
    assert load_vehicle(quarter) == load_vehicle_toml(quarter) == QuarterCar(ms=900.0)
    old = tmp_path / "old.toml"
    old.write_text("ms = 900.0\n")
    assert load_vehicle(old) == QuarterCar(ms=900.0)


def test_example_vehicle_files_load():
    from pathlib import Path

    examples = Path(__file__).parent.parent / "examples" / "vehicles"
    assert isinstance(load_vehicle(examples / "full.toml"), FullCar)
    assert isinstance(load_vehicle(examples / "half.toml"), HalfCar)


@pytest.mark.parametrize("text, message, argument", [
    ('model = "bus"\n', "vehicle.model must be one of quarter, half, full; got 'bus'", "model"),
    ('model = "full"\nmu = [35, 35, 40]\n', r"mu must be one number or 4 \(FL, FR, RL, RR\)", "mu"),
    ('model = "full"\niz = 3\n', r"unknown vehicle parameter\(s\) \['iz'\] of a full car", "iz"),
    ('model = "half"\nix = 3\n', r"unknown vehicle parameter\(s\) \['ix'\] of a half car", "ix"),
    ('model = "full"\nms = "heavy"\n', "vehicle.ms: must be a number or a list of numbers", "ms"),
    ('model = "full"\nmu = [35, true, 40, 40]\n', "vehicle.mu: must be a number or a list", "mu"),
    ('model = "full"\nks = nan\n', "vehicle.ks must be finite", "vehicle.ks"),
    ('model = "quarter"\niy = 3\n', r"unknown vehicle parameter\(s\) \['iy'\]", "iy"),
])
def test_bad_vehicle_files_are_one_line_naming_the_key(tmp_path, text, message, argument):
    path = tmp_path / "car.toml"
    path.write_text(text)
    with pytest.raises(SuspensionError, match=message) as info:
        load_vehicle(path)
    assert "\n" not in str(info.value) and info.value.argument == argument


def test_a_quarter_car_reader_refuses_a_whole_car_file(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text('model = "full"\n')
    with pytest.raises(SuspensionError, match="is a full car .* a quarter car only") as info:
        load_vehicle_toml(path)
    assert info.value.argument == "model"



def test_state_spaces_of_a_batch_are_each_cars_own():
    """:func:`state_space_arrays` stacks each car's :func:`state_space`, bit for bit, for
    cars that differ in every parameter a Monte Carlo or a user changes; cars of two
    models are refused, naming the argument."""
    from suspensim._checks import SuspensionError
    from suspensim.bodies import state_space, state_space_arrays

    cars = [FullCar(), FullCar(ms=1310.0, mu=(33.0, 36.0, 41.0, 44.0), anti_roll_front=8000.0,
                               ks=(31000.0, 30000.0, 27000.0, 26000.0), ct=(0, 0, 20, 20))]
    for group in (cars, [HalfCar(), HalfCar(iy=2000.0, cs=(900.0, 1300.0))]):
        stacked = state_space_arrays(group)
        for i, car in enumerate(group):
            one = state_space(car)
            for m, arr in zip("ABECD", stacked):
                np.testing.assert_array_equal(getattr(one, m), arr[i], err_msg=m)
    with pytest.raises(SuspensionError) as e:
        state_space_arrays([FullCar(), HalfCar()])
    assert e.value.argument == "cars"


@pytest.mark.parametrize("car", [FullCar(), HalfCar(),
                                 FullCar(mu=[35, 36, 40, 41], anti_roll_front=900.0)])
def test_scaled_is_the_checked_replace(car):
    """scaled() copies the checked car and changes ms, the inertias and mu only: the same
    car, field for field and type for type, as replace() with those changes."""
    for ms, factor in ((1100.0, 0.9), (np.float64(1234.5), np.float64(1.07))):
        fast = car.scaled(ms, factor)
        ratio = float(ms) / car.ms
        slow = car.replace(ms=ms, mu=tuple(m * factor for m in car.mu),
                           **{n: getattr(car, n) * ratio for n in car._INERTIAS})
        assert fast == slow
        for f in dataclasses.fields(car):
            assert type(getattr(fast, f.name)) is type(getattr(slow, f.name)), f.name
    assert car.scaled(car.ms) == car


@pytest.mark.parametrize("car", [FullCar(), HalfCar(mu=[33, 41])])
def test_scaled_cars_are_each_scaled(car):
    """scaled_cars() makes a block's cars at once: each the car scaled() makes, field for
    field, bit for bit and type for type; a bad value is refused as scaled() refuses it."""
    rng = np.random.default_rng(2)
    ms, factors = car.ms * (0.9 + 0.2 * rng.random(9)), 0.95 + 0.1 * rng.random(9)
    for fast, m, f in zip(car.scaled_cars(ms, factors), ms, factors, strict=True):
        slow = car.scaled(m, f)
        assert fast == slow
        for field in dataclasses.fields(car):
            assert type(getattr(fast, field.name)) is type(getattr(slow, field.name))
    with pytest.raises(SuspensionError) as info:
        car.scaled_cars([car.ms, -1.0], [1.0, 1.0])
    assert info.value.argument == "ms"
    with pytest.raises(SuspensionError) as info:
        car.scaled_cars([car.ms], [float("nan")])
    assert info.value.argument == "mu"


@pytest.mark.parametrize("ms, factor, argument", [(0.0, 1.0, "ms"), (float("nan"), 1.0, "ms"),
                                                  (1000.0, -0.5, "mu")])
def test_scaled_refuses_a_mass_that_is_not_positive(ms, factor, argument):
    with pytest.raises(SuspensionError) as info:
        FullCar().scaled(ms, factor)
    assert info.value.argument == argument


def test_parts_are_the_hand_written_matrices():
    """The body's mass, corner geometry, stiffness (springs and anti-roll bars) and static
    tyre loads, built for a batch at once, against each written out for one car."""
    car = FullCar(ms=1250.0, iy=1900.0, ix=420.0, a=1.1, b=1.6, track=(1.52, 1.58),
                  ks=(31000.0, 30000.0, 27000.0, 26000.0), anti_roll_front=9000.0,
                  anti_roll_rear=4000.0, mu=(34.0, 35.0, 41.0, 42.0))
    np.testing.assert_array_equal(car.body_mass, np.diag([1250.0, 1900.0, 420.0]))
    np.testing.assert_array_equal(car.corner_geometry, [[1, 1.1, 0.76], [1, 1.1, -0.76],
                                                        [1, -1.6, 0.79], [1, -1.6, -0.79]])
    K = np.diag(car.ks)
    for i, (bar, width) in enumerate(((9000.0, 1.52), (4000.0, 1.58))):
        K[2 * i:2 * i + 2, 2 * i:2 * i + 2] += bar / width**2 * np.array([[1, -1], [-1, 1]])
    np.testing.assert_array_equal(car.suspension_stiffness, K)
    share = np.array([1.6, 1.6, 1.1, 1.1]) / 2.7 / 2
    np.testing.assert_allclose(car.static_tyre_load, 9.81 * (1250.0 * share + car.mu),
                               rtol=1e-15)
    half = HalfCar(ms=610.0, iy=950.0, a=1.25, b=1.45, ks=(29000.0, 31000.0))
    np.testing.assert_array_equal(half.body_mass, np.diag([610.0, 950.0]))
    np.testing.assert_array_equal(half.corner_geometry, [[1, 1.25], [1, -1.45]])
    np.testing.assert_array_equal(half.suspension_stiffness, np.diag([29000.0, 31000.0]))
    np.testing.assert_allclose(half.static_tyre_load,
                               9.81 * (610.0 * np.array([1.45, 1.25]) / 2.7 + half.mu),
                               rtol=1e-15)


@pytest.mark.parametrize("car", [
    FullCar(),
    FullCar(track=(1.45, 1.62), a=0.9, b=1.9, anti_roll_front=12000.0, ct=[0, 30, 5, 0],
            mu=[31, 36, 44, 39], cs=[900, 1500, 1100, 1300])])
def test_the_full_cars_warp_is_the_null_space_of_its_state_space(car):
    """FullCar.warp, from the geometry alone, against the left null space of ``[A B]``
    (SciPy, from the matrices): the same row up to sign, and the only one; the half car
    has none."""
    import scipy.linalg

    ss = state_space(car)
    null = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    assert null.shape[1] == 1
    assert abs(abs(null[:, 0] @ car.warp) - 1.0) < 1e-12
    assert np.abs(car.warp @ np.hstack([ss.A, ss.B])).max() < 1e-12 * np.abs(ss.A).max()
    half = state_space(HalfCar())
    assert scipy.linalg.null_space(np.hstack([half.A, half.B]).T).shape[1] == 0
