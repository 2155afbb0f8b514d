"""End to end in headless Chromium: the page's model selector and per-corner fields run a whole car."""

from __future__ import annotations

import pytest

from suspensim.bodysim import BODY_CONTROLLERS
from test_web_browser import _watch, browser, server  # noqa: F401  (the fixtures)

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def _cells(page, selector):
    return page.eval_on_selector_all(
        f"{selector} td[data-key]",
        "tds => tds.map(td => [td.dataset.controller, td.dataset.key, td.dataset.value])")


def test_page_selects_the_full_car_and_shows_the_apis_numbers(browser, server):  # noqa: F811
    url, api = server
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    problems = _watch(page, url)
    page.goto(url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.select_option("#f-model", "full")
    # the example full car in the body fields and the per-corner table
    assert page.input_value("#f-vehicle-ms") == "1200"
    assert [page.input_value(f"#f-vehicle-track-{j}") for j in range(2)] == ["1.55", "1.55"]
    assert [page.input_value(f"#f-vehicle-mu-{j}") for j in range(4)] == ["35", "35", "40", "40"]
    assert page.inner_text("#corner-table thead").split() == ["FL", "FR", "RL", "RR"]
    assert page.locator("#vehicle-fields").is_hidden()
    # what a whole car does not run yet is not offered
    for hidden in ("#f-force_limit", "#f-damper", "#f-comfort", "#f-ms_range-0"):
        assert page.locator(hidden).is_hidden(), hidden
    # controllers that do not run on a whole car are greyed out
    for name in ("fslqr", "pid"):
        if name not in BODY_CONTROLLERS:
            assert page.is_disabled(f"#c-{name}")
    page.uncheck("#c-passive")
    page.check("#c-lqr")
    # a car of our own: heavier rear wheels, one corner's spring changed
    page.fill("#f-vehicle-mu-2", "45")
    page.fill("#f-vehicle-ks-0", "33000")
    page.fill("#f-speed_kmh", "90")
    with page.expect_response("**/api/analyze") as answered:
        page.click("#exact")
    assert answered.value.status == 200
    page.wait_for_selector("#body-table tbody tr")

    expected = api.post("/api/analyze", json={
        "controller": "lqr", "road_class": "C", "speed_kmh": 90.0, "dt": 0.001,
        "tracks": "independent",
        "vehicle": {"model": "full", "ms": 1200.0, "iy": 1800.0, "ix": 400.0, "a": 1.2,
                    "b": 1.5, "track": 1.55, "anti_roll_front": 0.0, "anti_roll_rear": 0.0,
                    "mu": [35, 35, 45, 40], "ks": [33000, 30000, 30000, 30000],
                    "cs": 1200.0, "kt": 200000.0, "ct": 0.0, "z_max": 0.1}}).json()
    cells = {(c, k): float(v) for c, k, v in _cells(page, "#body-table") if v}
    for signal in ("acc", "pitch_acc", "roll_acc", "swsc_rl", "dtlc_fl"):
        assert cells[("lqr", f"body.rms.{signal}")] == expected["rms"][signal], signal
    assert cells[("lqr", "body.improvement.acc")] == expected["improvement_over_passive"]["acc"]
    assert "pitch_acc" in page.inner_text("#body-table")

    # the frequency response per signal: the API's magnitudes, one trace per controller
    with page.expect_response("**/api/frequency") as answered:
        page.click("#frequency")
    assert answered.value.status == 200
    traced = answered.value.json()["magnitude"]
    page.wait_for_selector("#freq-body path.trace")
    page.select_option("#f-freq-signal", "pitch_acc")
    assert "pitch_acc" in page.inner_text("#freq-body")
    assert page.locator("#freq-body path.trace").count() == len(traced)

    # a bad per-corner value from the server goes beside its row's first corner
    page.fill("#f-vehicle-mu-1", "0")
    page.click("#exact")
    page.wait_for_function("document.getElementById('err-f-vehicle-mu-0').textContent !== ''"
                           " || document.getElementById('err-f-vehicle-mu-1').textContent !== ''")
    assert not problems, problems


def test_page_runs_a_half_car_job_and_shows_the_apis_means(browser, server):  # noqa: F811
    url, api = server
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    problems = _watch(page, url)
    page.goto(url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.select_option("#f-model", "half")
    assert page.inner_text("#corner-table thead").split() == ["F", "R"]
    # the road chosen for the quarter car (the page's bump) is kept: it runs on a whole car
    assert page.input_value("#f-road") == "bump"
    page.select_option("#f-road", "random")
    page.check("#c-lqr")
    page.fill("#f-duration", "0.5")
    page.fill("#f-samples", "2")
    page.fill("#f-speed_kmh", "100")
    page.fill("#f-dt", "0.002")
    with page.expect_response("**/api/jobs") as posted:
        page.click("#run")
    assert posted.value.status == 202
    page.wait_for_selector("#body-table tbody tr", timeout=120_000)
    expected = api.post("/api/compare", json={
        "controllers": [{"controller": "passive"}, {"controller": "lqr"}],
        "vehicle": {"model": "half", "ms": 600.0, "iy": 900.0, "a": 1.2, "b": 1.5,
                    "mu": [35, 40], "ks": [30000, 30000], "cs": [1200, 1200],
                    "kt": [200000, 200000], "ct": [0, 0], "z_max": [0.1, 0.1]},
        "speed_kmh": 100.0, "duration": 0.5, "samples": 2, "dt": 0.002, "seed": 0}).json()
    cells = {(c, k): float(v) for c, k, v in _cells(page, "#body-table") if v}
    for name in ("passive", "lqr"):
        for signal in ("acc", "pitch_acc", "swsc_r"):
            assert cells[(name, f"body.rms.{signal}")] == \
                expected["results"][name]["rms"][signal], (name, signal)
    assert cells[("lqr", "body.improvement.pitch_acc")] == \
        expected["improvement_over_passive"]["lqr"]["pitch_acc"]
    assert not problems, problems


def test_page_draws_a_full_cars_series_by_signal_as_the_api_returns_them(  # noqa: F811
        browser, server, tmp_path):
    import csv

    url, api = server
    page = browser.new_page(viewport={"width": 1280, "height": 900}, accept_downloads=True)
    problems = _watch(page, url)
    page.goto(url + "/")
    page.wait_for_selector("body[data-ready=true]")
    page.select_option("#f-model", "full")
    page.select_option("#f-road", "random")
    page.check("#c-lqr")
    for name in ("fslqr", "pid"):
        if page.is_enabled(f"#c-{name}"):
            page.uncheck(f"#c-{name}")
    page.fill("#f-duration", "0.4")
    page.fill("#f-samples", "1")
    page.fill("#f-speed_kmh", "100")
    page.fill("#f-dt", "0.002")
    # the choices of each plot: the metric's signals at every corner, the body's motions
    assert page.eval_on_selector_all("#f-series-acc option", "os => os.map(o => o.value)")[:3] \
        == ["acc", "pitch_acc", "roll_acc"]
    assert page.input_value("#f-series-swsc") == "swsc_fl"
    with page.expect_response("**/api/jobs") as posted:
        page.click("#run")
    assert posted.value.status == 202
    page.wait_for_selector("#chart-acc path.trace", timeout=120_000)
    expected = api.post("/api/compare", json={
        "controllers": [{"controller": "passive"}, {"controller": "lqr"}],
        "vehicle": {"model": "full"}, "speed_kmh": 100.0, "duration": 0.4, "samples": 1,
        "dt": 0.002, "seed": 0}).json()
    shown = page.evaluate("state.result")
    for name in ("passive", "lqr"):
        for k in ("swsc_fl", "roll_acc", "force_rr"):
            assert shown["results"][name]["series"][k] == \
                expected["results"][name]["series"][k], (name, k)
    # one trace per controller, the chosen signal in the title
    assert page.locator("#chart-swsc path.trace").count() == 2
    assert "swsc_fl" in page.inner_text("#chart-swsc")
    page.select_option("#f-series-acc", "roll_acc")
    page.wait_for_selector("#chart-acc:has-text('roll_acc')")
    assert "rad/s²" in page.inner_text("#chart-acc")
    assert page.locator("#chart-acc path.trace").count() == 2

    with page.expect_download() as dl:
        page.click("#download-csv")
    path = tmp_path / "full.csv"
    dl.value.save_as(path)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 200
    lqr = [r for r in rows if r["controller"] == "lqr"]
    assert float(lqr[100]["roll_acc"]) == expected["results"]["lqr"]["series"]["roll_acc"][100]

    # another model: the plots of this car are not left to be read as that one's
    page.select_option("#f-model", "half")
    assert page.locator("#chart-acc path.trace").count() == 0
    assert page.is_disabled("#download-csv")
    assert not problems, problems


def test_page_runs_a_full_car_over_a_one_side_bump_and_shows_its_roll(  # noqa: F811
        browser, server):
    url, api = server
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    problems = _watch(page, url)
    page.goto(url + "/")
    page.wait_for_selector("body[data-ready=true]")
    config = api.get("/api/config").json()
    page.select_option("#f-model", "full")
    # the hint is the server's: every controller and road that runs on a whole car
    hint = page.inner_text("#body-hint")
    assert all(name in hint for name in config["body_controllers"]), hint
    assert all(road in hint for road in config["body_roads"]), hint
    assert page.is_disabled("#f-road option[value=profile]")
    # no quarter-car tables with empty headings on a whole car
    assert page.locator("#quarter-tables").is_hidden()
    page.select_option("#f-road", "bump")
    assert page.input_value("#f-duration") == "3"
    assert page.locator("#f-bump_side").is_visible()
    page.select_option("#f-bump_side", "left")
    page.select_option("#f-instant", "samples")
    for name in config["controllers"]:
        if page.is_enabled(f"#c-{name}") and name != "passive":
            page.uncheck(f"#c-{name}")
    page.check("#c-passive")
    page.fill("#f-duration", "1.5")
    page.fill("#f-speed_kmh", "50")
    page.fill("#f-dt", "0.002")
    with page.expect_response("**/api/jobs") as posted:
        page.click("#run")
    assert posted.value.status == 202
    sent = posted.value.request.post_data_json
    assert (sent["road"], sent["bump_side"], sent["instant"]) == ("bump", "left", "samples")
    page.wait_for_selector("#body-runs-table tbody tr", timeout=120_000)
    expected = api.post("/api/compare", json={
        "controllers": [{"controller": "passive"}], "vehicle": {"model": "full"},
        "road": "bump", "bump_side": "left", "instant": "samples", "speed_kmh": 50.0,
        "duration": 1.5, "samples": 1, "dt": 0.002, "seed": 0}).json()
    want = expected["results"]["passive"]
    cells = {(c, k): float(v) for c, k, v in _cells(page, "#body-table") if v}
    # the roll of a bump under one track: the API's RMS at the samples and peak
    assert cells[("passive", "body.rms.roll_acc")] == want["rms"]["roll_acc"]
    assert cells[("passive", "body.peak.roll_acc")] == want["peak"]["roll_acc"]
    assert want["rms"]["roll_acc"] > 0.2 * want["rms"]["pitch_acc"]
    runs = {(c, k): v for c, k, v in _cells(page, "#body-runs-table")}
    assert float(runs[("passive", "comfort.aw")]) == want["comfort"]["aw"]
    assert float(runs[("passive", "diverged")]) == want["diverged"] == 0
    summary = page.inner_text("#summary")
    assert "left track" in summary and "at the samples" in summary, summary
    assert page.locator("#quarter-tables").is_hidden()
    # and in the plot: the roll acceleration of the first car, the API's series
    page.select_option("#f-series-acc", "roll_acc")
    page.wait_for_selector("#chart-acc:has-text('roll_acc')")
    assert page.locator("#chart-acc path.trace").count() == 1
    assert page.evaluate("state.result")["results"]["passive"]["series"]["roll_acc"] == \
        want["series"]["roll_acc"]
    # the side is a full car's only: a half car's track meets the bump on any side
    page.select_option("#f-model", "half")
    assert page.input_value("#f-road") == "bump"
    assert page.locator("#f-bump_side").is_hidden()
    assert not problems, problems
