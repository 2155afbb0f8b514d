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
    _close(r.json(), cli)
    assert "series" not in r.json() and "time" not in r.json()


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
        _close(out["results"][name], cli)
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
    assert status["done"] == status["total"] == 2
    assert "pitch_acc" in status["result"]["results"]["passive"]["rms"]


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
    ({"road": "bump"}, ("road",)),
    ({"rate_limit": 1e5}, ("rate_limit",)),
    ({"series": True}, ("series",)),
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
