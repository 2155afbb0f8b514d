"""The HTTP API on a half and a full car: the CLI's payloads of --vehicle FILE, 422s at the field."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from suspensim.bodies import FullCar, HalfCar, load_vehicle
from suspensim.bodysim import BODY_CONTROLLERS
from suspensim.controllers import CONTROLLER_NAMES, make_controller
from suspensim.frequency import frequency_grid
from suspensim.roads import RandomRoad
from suspensim.summaries import body_analysis_summary, body_frequency_summary
from suspensim.sensors import DEFAULT_NOISE
from suspensim.vehicle import PAPER_VEHICLE
from suspensim._checks import to_jsonable

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "vehicles"
#: Not the example cars: unequal corners, bars, a different body, as a file gives them.
HALF = {"model": "half", "ms": 520.0, "iy": 700.0, "a": 1.1, "b": 1.4, "mu": [30, 45],
        "ks": [26000, 31000], "cs": 1500.0, "kt": 180000.0, "ct": 10.0, "z_max": 0.09}
FULL = {"model": "full", "ms": 1450.0, "iy": 2300.0, "ix": 520.0, "a": 1.3, "b": 1.45,
        "track": [1.58, 1.55], "mu": [38, 38, 44, 44], "ks": [32000, 32000, 28000, 28000],
        "cs": 1400.0, "kt": 210000.0, "ct": 0.0, "z_max": 0.1, "anti_roll_front": 9000.0,
        "anti_roll_rear": 4000.0}


def _close(web, ref, tol=1e-12):
    """The same JSON to ``tol`` relative: keys, lists and every number."""
    if isinstance(ref, dict):
        assert isinstance(web, dict) and set(web) == set(ref), (sorted(web), sorted(ref))
        for k in ref:
            _close(web[k], ref[k], tol)
    elif isinstance(ref, list):
        assert isinstance(web, list) and len(web) == len(ref)
        for w, r in zip(web, ref):
            _close(w, r, tol)
    elif isinstance(ref, float):
        assert web == pytest.approx(ref, rel=tol, abs=1e-300)
    else:
        assert web == ref


def _toml(path: Path, table: dict) -> Path:
    def value(v):
        return f"[{', '.join(str(x) for x in v)}]" if isinstance(v, list) else (
            f'"{v}"' if isinstance(v, str) else repr(v))

    path.write_text("".join(f"{k} = {value(v)}\n" for k, v in table.items()))
    return path


@pytest.mark.parametrize("vehicle", [HALF, FULL], ids=["half", "full"])
@pytest.mark.parametrize("controller", ["passive", "lqr"])
def test_analyze_is_the_cli_and_the_summary(client, capsys, tmp_path, vehicle, controller):
    body = {"controller": controller, "vehicle": vehicle, "speed_kmh": 90.0, "road_class": "D",
            "dt": 2e-3, "tracks": "identical" if vehicle is FULL else "independent"}
    r = client.post("/api/analyze", json=body)
    assert r.status_code == 200, r.text
    web = r.json()
    car = load_vehicle(_toml(tmp_path / "car.toml", vehicle))
    ref = to_jsonable(body_analysis_summary(
        controller, make_controller(controller, PAPER_VEHICLE), RandomRoad("D", 90.0),
        car=car, dt=2e-3, tracks=body["tracks"], noise=DEFAULT_NOISE))
    _close(web, ref)
    cli = cli_json_of(capsys, ["analyze", "--controller", controller, "--vehicle",
                               str(tmp_path / "car.toml"), "--speed-kmh", "90",
                               "--road-class", "D", "--dt", "0.002", "--tracks", body["tracks"]])
    _close(web, cli)
    assert {"acc", "pitch_acc", f"swsc_{car.corners[0]}"} <= set(web["rms"])
    assert ("roll_acc" in web["rms"]) == (vehicle is FULL)


def cli_json_of(capsys, argv):
    from conftest import cli_json

    return cli_json(argv, capsys)


def test_analyze_lqr_weights_reach_the_whole_car(client):
    soft = client.post("/api/analyze", json={"controller": "lqr", "vehicle": HALF,
                                              "speed_kmh": 80.0}).json()
    ref = to_jsonable(body_analysis_summary(
        "lqr", make_controller("lqr", PAPER_VEHICLE, weights=[2, 1, 50, 1e-6]),
        RandomRoad("C", 80.0), car=HalfCar(**_car_args(HALF)), dt=1e-3, noise=DEFAULT_NOISE))
    web = client.post("/api/analyze", json={"controller": "lqr", "vehicle": HALF,
                                             "speed_kmh": 80.0,
                                             "weights": [2, 1, 50, 1e-6]}).json()
    _close(web, ref)
    assert web["rms"]["acc"] != soft["rms"]["acc"]


def _car_args(table):
    return {k: tuple(v) if isinstance(v, list) else v for k, v in table.items() if k != "model"}


def test_frequency_is_the_cli_and_the_summary(client, capsys, tmp_path):
    body = {"vehicle": FULL, "controllers": [{"controller": "passive"}, {"controller": "lqr"}],
            "fmin": 0.5, "fmax": 30.0, "points": 40, "speed_kmh": 72.0, "tracks": "identical"}
    r = client.post("/api/frequency", json=body)
    assert r.status_code == 200, r.text
    car = FullCar(**_car_args(FULL))
    ctrls = {c: make_controller(c, PAPER_VEHICLE) for c in ("passive", "lqr")}
    ref = to_jsonable(body_frequency_summary(ctrls, frequency_grid(0.5, 30.0, 40), car=car,
                                             speed_kmh=72.0, tracks="identical"))
    _close(r.json(), ref)
    cli = cli_json_of(capsys, ["frequency", "--controller", "passive", "--controller", "lqr",
                               "--vehicle", str(_toml(tmp_path / "car.toml", FULL)),
                               "--fmin", "0.5", "--fmax", "30", "--points", "40",
                               "--speed-kmh", "72", "--tracks", "identical"])
    _close(r.json(), cli)
    # identical tracks never roll (an independent check of what the page plots)
    lqr = r.json()["magnitude"]["lqr"]
    assert max(lqr["roll_acc"]) < 1e-8 * max(lqr["pitch_acc"])


def test_frequency_of_a_whole_car_defaults_to_the_clis_speed_and_controllers(client, capsys):
    web = client.post("/api/frequency", json={"vehicle": {"model": "half"}, "points": 10})
    # the quarter car's default controllers, those that run on a whole car
    names = [n for n in ("passive", "lqr", "fslqr") if n in BODY_CONTROLLERS]
    cli = cli_json_of(capsys, ["frequency", "--points", "10", "--vehicle",
                               str(EXAMPLES / "half.toml"),
                               *[a for n in names for a in ("--controller", n)]])
    assert web.json()["speed_kmh"] == 100.0
    assert list(web.json()["magnitude"]) == names
    _close(web.json(), cli)


def test_simulate_is_the_cli(client, capsys, tmp_path):
    body = {"controller": "lqr", "vehicle": HALF, "speed_kmh": 100.0, "samples": 3,
            "duration": 1.0, "seed": 7, "dt": 2e-3}
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200, r.text
    cli = cli_json_of(capsys, ["simulate", "--controller", "lqr", "--vehicle",
                               str(_toml(tmp_path / "car.toml", HALF)), "--speed-kmh", "100",
                               "--samples", "3", "--duration", "1", "--seed", "7",
                               "--dt", "0.002"])
    web = r.json()
    # the CLI's JSON, plus car 0's series (the default, as the quarter car's)
    assert web.pop("series_stride") == 1
    time_axis, series = web.pop("time"), web.pop("series")
    _close(web, cli)
    assert len(time_axis) == 500 and time_axis[1] == pytest.approx(2e-3, rel=1e-12)
    assert list(series)[:4] == ["swsc_f", "swsc_r", "dtlc_f", "dtlc_r"]
    assert "pitch_acc" in series and "road_height_r" in series
    r = client.post("/api/simulate", json={**body, "series": False})
    assert r.status_code == 200, r.text
    _close(r.json(), cli)


def test_compare_runs_every_controller_on_the_same_whole_cars(client, capsys, tmp_path):
    body = {"controllers": [{"controller": "lqr"}], "vehicle": HALF, "speed_kmh": 100.0,
            "samples": 2, "duration": 1.0, "seed": 3, "dt": 2e-3}
    r = client.post("/api/compare", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["passive_baseline_added"] is True and set(out["results"]) == {"lqr", "passive"}
    path = str(_toml(tmp_path / "car.toml", HALF))
    for name in ("lqr", "passive"):
        cli = cli_json_of(capsys, ["simulate", "--controller", name, "--vehicle", path,
                                   "--speed-kmh", "100", "--samples", "2", "--duration", "1",
                                   "--seed", "3", "--dt", "0.002"])
        web = dict(out["results"][name])
        assert {web.pop(k) is not None for k in ("time", "series", "series_stride")} == {True}
        _close(web, cli)
    table = out["improvement_over_passive"]["lqr"]
    rms, base = out["results"]["lqr"]["rms"], out["results"]["passive"]["rms"]
    assert set(table) == {"swsc_f", "swsc_r", "dtlc_f", "dtlc_r", "acc", "pitch_acc",
                          "acc_f", "acc_r", "acc_weighted"}
    for k, v in table.items():
        assert v == pytest.approx(100.0 * (1.0 - rms[k] / base[k]), rel=1e-12)


def test_a_job_compares_whole_cars_too(client):
    body = {"controllers": [{"controller": "passive"}], "vehicle": {"model": "half"},
            "speed_kmh": 100.0, "samples": 2, "duration": 0.5, "dt": 2e-3}
    job = client.post("/api/jobs", json=body)
    assert job.status_code == 202, job.text
    import time

    for _ in range(600):
        status = client.get(f"/api/jobs/{job.json()['id']}").json()
        if status["status"] not in ("queued", "running"):
            break
        time.sleep(0.1)
    assert status["status"] == "done", status
    # the two cars, and car 0 again for its series
    assert status["done"] == status["total"] == 3
    result = status["result"]["results"]["passive"]
    assert "pitch_acc" in result["rms"] and "pitch_acc" in result["series"]


def _refused(client, url, body):
    r = client.post(url, json=body)
    assert r.status_code == 422, r.text
    (detail,) = r.json()["detail"]
    return tuple(detail["loc"][1:]), detail["msg"]


@pytest.mark.parametrize("vehicle, loc, words", [
    ({"model": "full", "mu": [35, 35, 40]}, ("vehicle", "mu"),
     "mu must be one number or 4 (FL, FR, RL, RR); got 3"),
    ({"model": "half", "ks": [1, 2, 3, 4]}, ("vehicle", "ks"),
     "ks must be one number or 2 (F, R); got 4"),
    ({"model": "van"}, ("vehicle", "model"), "'half' or 'full'"),
    ({"model": "quarter"}, ("vehicle", "model"), "got 'quarter'"),
    ({"model": "half", "ix": 400.0}, ("vehicle", "ix"), "unknown vehicle parameter(s) ['ix']"),
    ({"model": "full", "track": [1.5, 1.5, 1.5]}, ("vehicle", "track"),
     "track must be one number or 2"),
])
def test_a_bad_vehicle_is_refused_at_its_field_in_the_cores_words(client, vehicle, loc, words):
    for url in ("/api/analyze", "/api/simulate", "/api/frequency", "/api/compare"):
        body = {"vehicle": vehicle}
        body.update({"controllers": [{"controller": "passive"}]}
                    if url in ("/api/frequency", "/api/compare") else {"controller": "passive"})
        where, msg = _refused(client, url, body)
        assert where == loc and words in msg, (url, where, msg)


def test_a_controller_not_on_a_whole_car_is_refused_naming_the_ones_that_are(client):
    others = [n for n in CONTROLLER_NAMES if n not in BODY_CONTROLLERS]
    assert others, "every controller runs on a whole car: this test has nothing to refuse"
    name = others[0]
    loc, msg = _refused(client, "/api/analyze", {"controller": name,
                                                 "vehicle": {"model": "full"}})
    assert loc == ("controller",) and f"{name!r}" in msg
    assert all(n in msg for n in BODY_CONTROLLERS)
    loc, msg = _refused(client, "/api/frequency", {
        "vehicle": {"model": "half"}, "controllers": [{"controller": "passive"},
                                                      {"controller": name}]})
    assert loc == ("controllers", 1, "controller")
    loc, _ = _refused(client, "/api/compare", {
        "vehicle": {"model": "half"}, "controllers": [{"controller": name}]})
    assert loc == ("controllers", 0, "controller")


@pytest.mark.parametrize("extra, loc", [
    ({"ms": 300.0}, ("ms",)),
    ({"mu_range": [100.0, 120.0]}, ("mu_range",)),
    ({"force_limit": 3000.0}, ("force_limit",)),
    ({"road": "profile"}, ("road",)),
    ({"rate_limit": 1e5}, ("rate_limit",)),
    ({"damper": {"kind": "semi-active"}}, ("damper", "kind")),
    ({"speed_kmh": 5.0}, ("speed_kmh",)),
])
def test_what_a_whole_car_does_not_take_is_refused_at_its_field(client, extra, loc):
    body = {"controller": "passive", "vehicle": {"model": "full"}, **extra}
    where, msg = _refused(client, "/api/simulate", body)
    assert where == loc, msg


def test_a_quarter_car_refuses_tracks_and_a_wheelbase_speed(client):
    assert _refused(client, "/api/analyze", {"controller": "lqr", "tracks": "identical"})[0] \
        == ("tracks",)
    assert _refused(client, "/api/frequency", {"speed_kmh": 100.0})[0] == ("speed_kmh",)


def test_a_coherent_pair_has_no_frequency_response_in_the_cores_words(client):
    loc, msg = _refused(client, "/api/frequency", {"vehicle": {"model": "full"},
                                                   "tracks": "coherent", "points": 5})
    assert loc == ("tracks",) and "coherent" in msg


def test_the_quarter_cars_payloads_are_unchanged(client):
    from suspensim.summaries import analysis_summary
    from suspensim.sensors import DEFAULT_NOISE

    web = client.post("/api/analyze", json={"controller": "lqr"}).json()
    ref = to_jsonable(analysis_summary("lqr", make_controller("lqr", PAPER_VEHICLE),
                                       RandomRoad("C", 35.0), car=PAPER_VEHICLE,
                                       noise=DEFAULT_NOISE, dt=1e-3, poles=True))
    _close(web, ref)
    assert "model" not in web and "tracks" not in web


def test_config_describes_every_model_with_the_example_cars(client):
    cfg = client.get("/api/config").json()
    assert cfg["body_controllers"] == list(BODY_CONTROLLERS)
    assert set(cfg["models"]) == {"quarter", "half", "full"}
    for model, corners in (("half", ["f", "r"]), ("full", ["fl", "fr", "rl", "rr"])):
        desc = cfg["models"][model]
        assert desc["corners"] == corners
        with open(EXAMPLES / f"{model}.toml", "rb") as f:
            example = tomllib.load(f)
        body = {d["name"]: d for d in desc["body"]}
        corner = {d["name"]: d for d in desc["corner_fields"]}
        assert set(corner) == {"mu", "ks", "cs", "kt", "ct", "z_max"}
        assert {"ms", "iy", "a", "b"} <= set(body)
        assert ({"ix", "track"} <= set(body)) == (model == "full")
        for name, value in example.items():
            if name == "model":
                continue
            d = body.get(name) or corner[name]
            want = value if isinstance(value, list) or name not in corner \
                else [value] * len(corners)
            assert np.allclose(d["default"], want), name
            assert d["unit"]
        # the defaults are a car the API takes as it is
        assert load_vehicle(EXAMPLES / f"{model}.toml") == (HalfCar if model == "half"
                                                            else FullCar)()
        assert "pitch_acc" in desc["outputs"] and f"swsc_{corners[0]}" in desc["outputs"]
    assert cfg["models"]["quarter"]["corners"] == []


def test_the_api_spec_describes_the_vehicle_field(client):
    spec = client.get("/openapi.json").json()
    fields = spec["components"]["schemas"]["BodyFields"]["properties"]
    assert {f.name for f in dataclasses.fields(FullCar)} <= set(fields) | {"g"}
    assert "vehicle" in spec["components"]["schemas"]["AnalyzeRequest"]["properties"]


@pytest.mark.parametrize("car", [HalfCar(), FullCar(), FullCar(a=1.0, b=1.9)],
                         ids=["half", "full", "long"])
@pytest.mark.parametrize("speed_kmh, dt, tracks", [(100.0, 1e-3, "independent"),
                                                   (35.0, 1e-3, "coherent"),
                                                   (63.0, 2e-3, "identical")])
def test_the_loop_size_estimate_bounds_the_loop_the_core_builds(car, speed_kmh, dt, tracks):
    from suspensim.bodyloop import body_closed_loop
    from suspensim.web.models import SimulateRequest
    from suspensim.web.wholecar import loop_states

    from suspensim.bodysim import body_law
    from suspensim.controllers import make_controller
    from suspensim.sensors import DEFAULT_NOISE

    # the largest loop a request makes: noise on every sensor, the Wk filter, and a law
    # with a memory per corner (sky-hook's integrators)
    req = SimulateRequest(controller="skyhook", vehicle={"model": car.model},
                          speed_kmh=speed_kmh, dt=dt, tracks=tracks)
    law = body_law(make_controller("skyhook", PAPER_VEHICLE), car, dt)
    n = body_closed_loop(car, RandomRoad("C", speed_kmh), dt=dt, tracks=tracks, law=law,
                         noise=DEFAULT_NOISE, comfort=True).F.shape[-1]
    assert n <= loop_states(req, car) <= n + 8


def test_a_whole_car_costs_its_loop_in_the_work_cap(client):
    # one full car at 35 km/h starting stationary: a Lyapunov equation of ~570 states
    one = {"controller": "passive", "vehicle": {"model": "full"}, "speed_kmh": 35.0,
           "duration": 0.1, "samples": 1}
    from suspensim.web.models import SimulateRequest
    from suspensim.web.engine import work_of

    work = work_of(SimulateRequest(**one))
    assert 5e6 < work < 8e6
    rest = work_of(SimulateRequest(**one, start="rest"))
    assert rest < work / 10
    loc, msg = _refused(client, "/api/simulate", {**one, "samples": 4})
    assert loc == ("samples",) and "car-steps" in msg


def _library_series(controller, vehicle, *, samples, record_samples, **options):
    """Car 0's series as the library records it, with the web's defaults (noise, comfort,
    Table 1's relative spread of the masses, a stationary start)."""
    from suspensim import simulate
    from suspensim.bodies import BodyMassRanges, body_from_table

    car = body_from_table(dict(vehicle), where="vehicle")
    result = simulate(make_controller(controller, PAPER_VEHICLE), RandomRoad("C", 100.0),
                      car=car, samples=record_samples, ranges=BodyMassRanges(),
                      noise=DEFAULT_NOISE, comfort=True, record="series", **options)
    return result


@pytest.mark.parametrize("samples", [1, 3])
def test_a_full_cars_series_are_the_librarys(client, samples):
    """One car: the batch's own series; a batch: car 0 run again, the same as car 0 of
    the batch recorded whole (its masses, road and noise depend on the seed and index)."""
    body = {"controller": "lqr", "vehicle": FULL, "speed_kmh": 100.0, "samples": samples,
            "duration": 0.6, "seed": 11, "dt": 2e-3, "tracks": "coherent"}
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200, r.text
    web = r.json()
    options = dict(duration=0.6, seed=11, dt=2e-3, tracks="coherent")
    alone = _library_series("lqr", FULL, samples=samples, record_samples=1, **options)
    batch = _library_series("lqr", FULL, samples=samples, record_samples=samples, **options)
    assert list(web["series"]) == list(alone.signals)
    assert "roll_acc" in web["series"] and "acc_weighted" in web["series"]
    np.testing.assert_array_equal(web["time"], alone.time)
    for k, v in web["series"].items():
        np.testing.assert_allclose(v, alone.signals[k][0], rtol=1e-12, atol=0, err_msg=k)
        np.testing.assert_allclose(v, batch.signals[k][0], rtol=1e-12,
                                   atol=1e-12 * np.abs(batch.signals[k][0]).max(), err_msg=k)
    # the statistics are still of the whole batch
    assert web["samples"] == samples
    assert web["rms"]["roll_acc"] == pytest.approx(batch.mean_rms()["roll_acc"], rel=1e-12)


def test_a_whole_cars_series_are_decimated_to_the_bound():
    from suspensim.web.engine import simulate_one
    from suspensim.web.models import SimulateRequest

    req = SimulateRequest(controller="passive", vehicle={"model": "half"}, speed_kmh=100.0,
                          duration=1.0, samples=1, seed=2)
    out = simulate_one(req, max_series_points=300)
    full = simulate_one(req)
    assert out["series_stride"] == 4 and full["series_stride"] == 1
    assert len(out["time"]) == 250 and out["time"] == full["time"][::4]
    assert out["series"]["pitch_acc"] == full["series"]["pitch_acc"][::4]


def test_a_whole_car_compare_returns_every_controllers_series(client):
    body = {"controllers": [{"controller": "lqr"}], "vehicle": HALF, "speed_kmh": 100.0,
            "samples": 2, "duration": 0.4, "seed": 3, "dt": 2e-3}
    out = client.post("/api/compare", json=body).json()
    for name in ("lqr", "passive"):
        lib = _library_series(name, HALF, samples=2, record_samples=1, duration=0.4, seed=3,
                              dt=2e-3)
        got = out["results"][name]["series"]
        for k in ("swsc_f", "acc", "pitch_acc", "force_r"):
            np.testing.assert_allclose(got[k], lib.signals[k][0], rtol=1e-12, atol=0)
    passive = out["results"]["passive"]["series"]
    assert not any(passive["force_f"]) and not any(passive["force_r"])


def test_a_whole_cars_series_are_counted_in_the_work_and_the_memory():
    from suspensim.web.engine import bytes_of, cars_of, work_of
    from suspensim.web.models import SimulateRequest

    base = dict(controller="passive", vehicle={"model": "full"}, speed_kmh=100.0,
                duration=2.0, samples=4, start="rest")
    with_series, without = SimulateRequest(**base), SimulateRequest(**base, series=False)
    # car 0 again for its series: a fifth car
    assert cars_of(with_series) == 5 and cars_of(without) == 4
    assert work_of(with_series) == pytest.approx(5 / 4 * work_of(without), rel=1e-6)
    # its series recorded (about 32 outputs x 2000 steps x 8 bytes) and returned
    extra = bytes_of(with_series, max_series_points=20_000) - bytes_of(
        without, max_series_points=20_000)
    assert 32 * 2000 * 8 < extra < 32 * 2000 * (8 + 96 + 8)


def test_config_gives_each_time_plots_signals_with_their_units(client):
    models = client.get("/api/config").json()["models"]
    full = models["full"]["series"]
    assert list(full) == ["swsc", "dtlc", "acc", "force"]
    assert [s["name"] for s in full["swsc"]] == ["swsc_fl", "swsc_fr", "swsc_rl", "swsc_rr"]
    assert [s["name"] for s in full["acc"]] == ["acc", "pitch_acc", "roll_acc", "acc_fl",
                                                "acc_fr", "acc_rl", "acc_rr"]
    units = {s["name"]: s["unit"] for group in full.values() for s in group}
    assert (units["swsc_fl"], units["roll_acc"], units["acc_rr"], units["force_fl"]) == \
        ("1", "rad/s^2", "m/s^2", "N")
    assert [s["name"] for s in models["half"]["series"]["force"]] == ["force_f", "force_r"]
    assert "series" not in models["quarter"]


# ---- a bump road and the RMS instant ----------------------------------------------------

def _cli_simulate(capsys, tmp_path, vehicle, controller, args):
    return cli_json_of(capsys, ["simulate", "--controller", controller, "--vehicle",
                                str(_toml(tmp_path / "car.toml", vehicle)), *args])


@pytest.mark.parametrize("vehicle, road, instant", [
    (FULL, {"road": "bump", "bump_side": "left", "bump_height": 0.04, "bump_length": 3.0},
     "samples"),
    (FULL, {"road": "bump", "bump_side": "right"}, "continuous"),
    (HALF, {"road": "bump"}, "samples"),
    (FULL, {"road": "random", "road_class": "D"}, "samples"),
], ids=["full-left-samples", "full-right", "half-bump-samples", "full-random-samples"])
def test_simulate_on_a_bump_and_at_an_instant_is_the_cli(client, capsys, tmp_path, vehicle,
                                                          road, instant):
    body = {"controller": "lqr", "vehicle": vehicle, "speed_kmh": 100.0, "samples": 2,
            "duration": 0.8, "seed": 5, "dt": 2e-3, "instant": instant, "series": False,
            **road}
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200, r.text
    flags = {"road": "--road", "bump_side": "--bump-side", "bump_height": "--bump-height",
             "bump_length": "--bump-length", "road_class": "--road-class"}
    args = ["--speed-kmh", "100", "--samples", "2", "--duration", "0.8", "--seed", "5",
            "--dt", "0.002", "--instant", instant]
    for k, v in road.items():
        args += [flags[k], str(v)]
    cli = _cli_simulate(capsys, tmp_path, vehicle, "lqr", args)
    _close(r.json(), cli)
    assert cli["rms_instant"] == instant and cli["road"] == road["road"]
    if road["road"] == "bump":
        assert cli["bump_side"] == road.get("bump_side", "both")


def test_compare_on_a_one_side_bump_is_the_cli_for_every_controller(client, capsys,
                                                                     tmp_path):
    body = {"controllers": [{"controller": "fslqr"}, {"controller": "lqr"}],
            "vehicle": FULL, "road": "bump", "bump_side": "left", "speed_kmh": 60.0,
            "samples": 1, "duration": 1.0, "seed": 2, "dt": 2e-3, "instant": "samples"}
    r = client.post("/api/compare", json=body)
    assert r.status_code == 200, r.text
    out = r.json()
    for name in ("fslqr", "lqr", "passive"):
        cli = _cli_simulate(capsys, tmp_path, FULL, name, [
            "--road", "bump", "--bump-side", "left", "--speed-kmh", "60", "--samples", "1",
            "--duration", "1", "--seed", "2", "--dt", "0.002", "--instant", "samples"])
        web = dict(out["results"][name])
        assert len(web.pop("time")) == 500 and web.pop("series_stride") == 1
        series = web.pop("series")
        _close(web, cli)
        # the recorded series is what the RMS at the samples was taken of
        for k in ("roll_acc", "swsc_fl"):
            assert np.sqrt(np.mean(np.square(series[k]))) == pytest.approx(cli["rms"][k],
                                                                           rel=1e-9)
    # 3 s default on a bump, as the CLI's
    r = client.post("/api/simulate", json={"controller": "passive", "vehicle": FULL,
                                           "road": "bump", "dt": 2e-3, "speed_kmh": 100.0,
                                           "series": False})
    assert r.status_code == 200 and r.json()["duration"] == 3.0


def test_the_instant_samples_is_the_continuous_runs_rms_at_the_samples(client):
    """The same cars, roads and noise: the RMS at the samples of one run is the other's
    ``rms_at_samples``; over all time it differs where the held force steps (the body's
    accelerations), by a few per cent at 2 ms."""
    body = {"controller": "lqr", "vehicle": {"model": "full"}, "speed_kmh": 100.0,
            "samples": 2, "duration": 1.0, "seed": 9, "dt": 2e-3, "series": False}
    over = client.post("/api/simulate", json=body).json()
    at = client.post("/api/simulate", json={**body, "instant": "samples"}).json()
    assert over["rms_instant"] == "continuous" and at["rms_instant"] == "samples"
    for k, v in at["rms"].items():
        assert v == pytest.approx(over["rms_at_samples"][k], rel=1e-12), k
        assert at["rms_at_samples"][k] == pytest.approx(v, rel=1e-12), k
    assert abs(at["rms"]["acc"] / over["rms"]["acc"] - 1) > 1e-3
    # the exact RMS beside it is at the same instant: the Monte Carlo within its error
    for k in ("acc", "swsc_fl", "roll_acc"):
        assert abs(at["relative_error"][k]) < 0.5, k


def test_a_symmetric_full_car_mirrors_a_one_side_bump_and_does_not_roll_on_both(client):
    """An independent check of the side: the example car is symmetric left-right, so a
    bump under the right track gives the left one's numbers with the corners mirrored and
    the roll reversed (the same RMS); under both tracks it does not roll."""
    body = {"controller": "passive", "vehicle": {"model": "full"}, "road": "bump",
            "speed_kmh": 50.0, "duration": 1.5, "dt": 2e-3, "no_noise": True,
            "no_uncertainty": True}
    left = client.post("/api/simulate", json={**body, "bump_side": "left"}).json()
    right = client.post("/api/simulate", json={**body, "bump_side": "right"}).json()
    both = client.post("/api/simulate", json={**body, "bump_side": "both"}).json()
    mirror = {"fl": "fr", "fr": "fl", "rl": "rr", "rr": "rl"}
    for k in ("swsc_fl", "swsc_rr", "dtlc_fr", "acc_rl"):
        m = k[:-2] + mirror[k[-2:]]
        np.testing.assert_allclose(right["series"][m], left["series"][k], rtol=0,
                                   atol=1e-9 * np.max(np.abs(left["series"][k])), err_msg=k)
    np.testing.assert_allclose(right["series"]["roll_acc"], np.negative(left["series"]["roll_acc"]),
                               rtol=0, atol=1e-9 * np.max(np.abs(left["series"]["roll_acc"])))
    assert left["rms"]["roll_acc"] > 0.2 * left["rms"]["pitch_acc"]
    # at the samples the roll is round-off; over all time the square root of the step
    # integral's cancellation (as the CLI's and the identical tracks' tests bound it)
    assert both["rms_at_samples"]["roll_acc"] < 1e-9 * left["rms_at_samples"]["roll_acc"]
    assert both["rms"]["roll_acc"] < 1e-5 * left["rms"]["roll_acc"]


@pytest.mark.parametrize("extra, loc, words", [
    ({"instant": "sometimes"}, ("instant",),
     ["instant", "'continuous' or 'samples'", "got 'sometimes'"]),
    ({"road": "bump", "bump_side": "middle"}, ("bump_side",),
     ["bump_side", "'left', 'right' or 'both'", "got 'middle'"]),
    ({"road": "bump", "bump_side": 1}, ("bump_side",), ["bump_side", "got 1"]),
    ({"road": "profile"}, ("road",), ["road", "'random' or 'bump'", "got 'profile'"]),
])
def test_a_bad_bump_side_instant_or_road_is_refused_at_its_field(client, extra, loc, words):
    for url, ctrl in (("/api/simulate", {"controller": "passive"}),
                      ("/api/compare", {"controllers": [{"controller": "passive"}]}),
                      ("/api/jobs", {"controllers": [{"controller": "passive"}]})):
        where, msg = _refused(client, url, {**ctrl, "vehicle": {"model": "full"}, **extra})
        assert where == loc, (url, where, msg)
        assert all(w in msg for w in words), (url, msg)


def test_a_quarter_car_refuses_the_instant_samples_as_the_cli_does(client, capsys):
    from conftest import run_cli

    for url, ctrl in (("/api/simulate", {"controller": "passive"}),
                      ("/api/jobs", {"controllers": [{"controller": "passive"}]})):
        loc, msg = _refused(client, url, {**ctrl, "instant": "samples"})
        assert loc == ("instant",) and "'samples'" in msg and "half or full car" in msg
    code, _, err = run_cli(["simulate", "--controller", "passive", "--instant", "samples"],
                           capsys)
    assert code == 2 and "--instant" in err and "half or full car" in err
    # the default, given, is the quarter car's own
    r = client.post("/api/simulate", json={"controller": "passive", "instant": "continuous",
                                           "duration": 0.2, "series": False})
    assert r.status_code == 200 and r.json()["rms_instant"] == "continuous"


def test_config_gives_the_whole_cars_roads_and_choices_from_the_core(client):
    from suspensim.roads import BUMP_SIDES
    from suspensim.signals import INSTANTS
    from suspensim.web.wholecar import NOT_YET

    cfg = client.get("/api/config").json()
    assert cfg["body_roads"] == ["random", "bump"]
    assert cfg["body_not_yet"] == list(NOT_YET)
    assert cfg["bump_sides"] == list(BUMP_SIDES) and cfg["instants"] == list(INSTANTS)
    assert cfg["defaults"]["bump_side"] == "both"
    assert cfg["defaults"]["instant"] == "continuous"


def test_a_whole_car_on_a_bump_costs_no_stationary_start():
    from suspensim.web.engine import work_of
    from suspensim.web.models import SimulateRequest

    one = {"controller": "passive", "vehicle": {"model": "full"}, "speed_kmh": 35.0,
           "duration": 0.1, "road": "bump"}
    assert work_of(SimulateRequest(**one)) == work_of(SimulateRequest(**one, start="rest"))
    # its default duration is the bump's 3 s, as the CLI's
    assert work_of(SimulateRequest(**{**one, "duration": None})) == \
        work_of(SimulateRequest(**{**one, "duration": 3.0}))
