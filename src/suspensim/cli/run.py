"""``suspensim analyze`` (exact statistics) and ``suspensim simulate`` (time domain)."""

from __future__ import annotations

import click

from ..bodies import BodyMassRanges
from ..bodyloop import TRACKS
from ..controllers import CONTROLLER_NAMES, SEMI_ACTIVE_NAMES, make_controller
from ..dampers import BumpStops, SemiActiveDamper
from ..roads import BUMP_SIDES, ROAD_CLASSES, WAVINESS_RANGE, Bump, RandomRoad
from ..sensors import DEFAULT_NOISE
from ..signals import INSTANTS, METRICS
from ..simulation import STARTS, simulate
from ..summaries import (
    analysis_summary,
    body_analysis_summary,
    body_simulation_summary,
    simulation_summary,
)
from . import cli
from ._common import (
    OutputFile,
    body_from_options,
    emit,
    ranges_from_options,
    ranges_given,
    setting_option,
    stdout_is_terminal,
    vehicle_from_options,
    vehicle_options,
    write_output,
)

__all__ = ["analyze", "simulate_cmd"]


def controller_options(func):
    func = setting_option("gains")(func)
    func = setting_option("weights")(func)
    func = click.option("--controller", type=click.Choice(CONTROLLER_NAMES + SEMI_ACTIVE_NAMES),
                        required=True, help="Controller to run (the semi-active laws "
                        f"{', '.join(SEMI_ACTIVE_NAMES)} need --damper semi-active).")(func)
    return func


DAMPERS = ("passive", "semi-active")
_DEFAULT_DAMPER = SemiActiveDamper()


def damper_options(func):
    """--damper and the semi-active damper's range and bandwidth."""
    func = click.option("--damper-bandwidth", type=float, default=_DEFAULT_DAMPER.bandwidth_hz,
                        show_default=True, metavar="HZ",
                        help="Bandwidth of the damping command, Hz.")(func)
    func = click.option("--c-max", type=float, default=_DEFAULT_DAMPER.c_max, show_default=True,
                        metavar="N_S_PER_M", help="Hardest damping of the semi-active "
                        "damper, N s/m.")(func)
    func = click.option("--c-min", type=float, default=_DEFAULT_DAMPER.c_min, show_default=True,
                        metavar="N_S_PER_M", help="Softest damping of the semi-active "
                        "damper, N s/m.")(func)
    func = click.option("--damper", type=click.Choice(DAMPERS), default=None,
                        help="The car's damper: passive (cs, with an actuator beside it) or "
                             "semi-active (in place of cs; every active law by the "
                             "clipped-optimal rule). Default semi-active for a semi-active "
                             "law, passive otherwise.")(func)
    return func


def _from_file(opts):
    from ..dampers import load_damper_toml

    return load_damper_toml(opts["vehicle_file"]) if opts.get("vehicle_file") else (None, None)


def _damper(controller, damper, c_min, c_max, bandwidth, in_file=None):
    """The damper of the options; a vehicle file's [damper] unless --damper says otherwise."""
    if damper is None:
        if in_file is not None:
            return in_file
        damper = "semi-active" if controller in SEMI_ACTIVE_NAMES else "passive"
    if damper == "passive":
        return None
    return SemiActiveDamper(c_min=c_min, c_max=c_max, bandwidth_hz=bandwidth)


_DEFAULT_STOPS = BumpStops()


def limit_options(func):
    """Bump and rebound stops, tyre lift-off, the actuator's rate limit."""
    func = click.option("--rate-limit", type=float, default=None, metavar="N_PER_S",
                        help="Actuator rate limit, N/s (default none).")(func)
    func = click.option("--no-lift-off", is_flag=True,
                        help="Linear tyre: it may pull the wheel down (by default the wheel "
                             "leaves the road instead, DTLc <= 1).")(func)
    func = click.option("--bump-stop-stiffness", type=float, default=_DEFAULT_STOPS.stiffness,
                        show_default=True, metavar="N_PER_M",
                        help="The stops' rate at contact, N/m (progressive).")(func)
    func = click.option("--rebound-clearance", type=float, default=None, metavar="M",
                        help="Free travel in extension before the rebound stop, m (gives "
                             "stops; default that of --bump-clearance).")(func)
    func = click.option("--bump-clearance", type=float, default=None, metavar="M",
                        help="Free travel in compression before the bump stop, m (gives "
                             f"stops; default {_DEFAULT_STOPS.bump_clearance:g} with "
                             "--bump-stops).")(func)
    func = click.option("--bump-stops", is_flag=True,
                        help="Bump and rebound stops at the ends of the travel.")(func)
    return func


def _stops(bump_stops, bump_clearance, rebound_clearance, stiffness, in_file=None):
    """The stops of the options; a vehicle file's [bump_stops] unless the options give some."""
    if not (bump_stops or bump_clearance is not None or rebound_clearance is not None):
        return in_file
    bump = _DEFAULT_STOPS.bump_clearance if bump_clearance is None else bump_clearance
    rebound = bump if rebound_clearance is None else rebound_clearance
    return BumpStops(bump_clearance=bump, rebound_clearance=rebound, stiffness=stiffness)


def noise_options(func):
    travel, acc = DEFAULT_NOISE.std
    func = click.option("--sensor-bandwidth", type=float, default=DEFAULT_NOISE.bandwidth_hz,
                        show_default=True, metavar="HZ",
                        help="Corner of each sensor's first-order low-pass, Hz.")(func)
    func = click.option("--acc-noise-density", type=float, default=None, metavar="DENSITY",
                        help="Accelerometer noise density, (m/s^2)/sqrt(Hz) (instead of "
                             f"--acc-noise; default {DEFAULT_NOISE.acc_density:.4g}).")(func)
    func = click.option("--travel-noise-density", type=float, default=None, metavar="DENSITY",
                        help="Travel sensor noise density, m/sqrt(Hz) (instead of "
                             f"--travel-noise; default {DEFAULT_NOISE.travel_density:.4g}).")(func)
    func = click.option("--acc-noise", type=float, default=None, metavar="RMS",
                        help=f"Accelerometer noise RMS over the sensor bandwidth (the std of "
                             f"every sample, at any --dt), m/s^2 [default: {acc:g}].")(func)
    func = click.option("--travel-noise", type=float, default=None, metavar="RMS",
                        help=f"Travel sensor noise RMS over the sensor bandwidth (the std of "
                             f"every sample, at any --dt), m [default: {travel:g}].")(func)
    func = click.option("--no-noise", is_flag=True, help="Ideal sensors.")(func)
    return func


def tracks_option(func):
    return click.option("--tracks", type=click.Choice(TRACKS), default="independent",
                        show_default=True,
                        help="A full car's left and right tracks (a --vehicle file with "
                             "model = \"full\").")(func)


def _body_controller(controller, weights, gains):
    """The controller of a whole car: passive or LQR (its weights at every corner)."""
    from ..bodysim import BODY_CONTROLLERS
    from ..vehicle import PAPER_VEHICLE

    if controller not in BODY_CONTROLLERS:
        raise click.BadParameter(f"{controller!r} does not run on a half or full car yet; "
                                 f"give one of {', '.join(BODY_CONTROLLERS)}",
                                 param_hint="--controller")
    # only the LQR's weights are used: the gain is designed on the whole car
    return make_controller(controller, PAPER_VEHICLE, weights=weights, gains=gains)


def _body_lines(payload, names, extra):
    width = max(len(k) for k in names)
    return [f"  {k:{width}s} {payload['rms'][k]:.6g}{extra(k)}" for k in names]


def bandwidth_option(func):
    return click.option("--actuator-bandwidth", "actuator_bandwidth", type=float,
                        default=None, metavar="HZ",
                        help="First-order actuator bandwidth, Hz (default ideal).")(func)


def _actuator(force_limit=None, bandwidth=None, rate_limit=None):
    from ..actuator import Actuator

    return Actuator(force_limit=force_limit, bandwidth_hz=bandwidth, rate_limit=rate_limit)


def _noise(opts):
    from ..sensors import SensorNoise

    return SensorNoise.of(travel_noise=opts["travel_noise"], acc_noise=opts["acc_noise"],
                          travel_density=opts["travel_noise_density"],
                          acc_density=opts["acc_noise_density"],
                          bandwidth_hz=opts["sensor_bandwidth"], enabled=not opts["no_noise"])


@cli.command()
@controller_options
@click.option("--road-class", type=click.Choice(tuple(ROAD_CLASSES)), default="C",
              show_default=True, help="ISO 8608 road class.")
@click.option("--speed-kmh", type=float, default=35.0, show_default=True, help="Speed, km/h.")
@click.option("--dt", type=float, default=1e-3, show_default=True, help="Time step, s.")
@noise_options
@bandwidth_option
@click.option("--damper", type=click.Choice(DAMPERS), default="passive", show_default=True,
              help="semi-active is nonlinear: refused here, with the reason (simulate it).")
@tracks_option
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def analyze(controller, weights, gains, road_class, speed_kmh, dt, actuator_bandwidth,
            damper, tracks, as_json, **opts):
    """Exact stationary RMS on a random road (Lyapunov equation, no sampling error).

    With --ms-range/--mu-range, also the exact RMS of each corner car of the ranges
    (the law designed on the nominal car) and the worst corner of each metric.

    \b
    Example:
      suspensim analyze --controller fslqr --road-class C --speed-kmh 35 --json
      suspensim analyze --controller fslqr --actuator-bandwidth 10
      suspensim analyze --controller lqr --vehicle full.toml --speed-kmh 100 --json
    """
    body = body_from_options(opts)
    if body is not None:
        if damper != "passive":
            raise click.BadParameter(f"not on a {body.model} car yet", param_hint="--damper")
        road = RandomRoad(road_class, speed_kmh)
        noise = _noise(opts)
        payload = body_analysis_summary(controller, _body_controller(controller, weights, gains),
                                        road, car=body, dt=dt, tracks=tracks, noise=noise,
                                        actuator=_actuator(bandwidth=actuator_bandwidth))
        better = payload["improvement_over_passive"]
        lines = [f"{controller} on the {body.model} car, class {road_class} at "
                 f"{speed_kmh:g} km/h ({tracks} tracks, sensor noise "
                 f"{'on' if noise.enabled else 'off'}): stationary RMS over all time"]
        lines += _body_lines(payload, payload["rms"], lambda k: f"   ({better[k]:+.2f} % vs "
                             "passive)" if k in better and controller != "passive" else "")
        emit(payload, as_json, "\n".join(lines))
        return
    car = vehicle_from_options(opts, ranges=True)
    ranges = ranges_from_options(opts, car) if ranges_given(opts) else None
    ctrl = make_controller(controller, car, weights=weights, gains=gains)
    noise = _noise(opts)
    payload = analysis_summary(controller, ctrl, RandomRoad(road_class, speed_kmh), car=car,
                               noise=noise, dt=dt,
                               actuator=_actuator(bandwidth=actuator_bandwidth), ranges=ranges,
                               damper=None if damper == "passive" else SemiActiveDamper())
    rms = payload["rms"]
    lines = [f"{controller} on class {road_class} at {speed_kmh:g} km/h "
             f"(sensor noise {'on' if noise.enabled else 'off'}): stationary RMS"]
    for k in METRICS:
        extra = "" if k == "force" else f"   ({payload['improvement_over_passive'][k]:+.2f} % vs passive)"
        lines.append(f"  {k:6s} {rms[k]:.6g}{extra}")
    if ranges is not None:
        lines.append("worst corner of the mass ranges (the law designed on the nominal car):")
        lines += [f"  {k:6s} {w['rms']:.6g}   at ms {w['ms']:.6g} kg, mu {w['mu']:.6g} kg"
                  for k, w in payload["worst_corner"].items()]
    emit(payload, as_json, "\n".join(lines))


@cli.command("simulate")
@controller_options
@click.option("--road", type=click.Choice(("bump", "random", "profile")), default="random",
              show_default=True, help="Road excitation (profile: a measured road, --profile).")
@click.option("--road-class", type=click.Choice(tuple(ROAD_CLASSES)), default="C",
              show_default=True, help="ISO 8608 class of the random road.")
@click.option("--waviness", type=float, default=2.0, show_default=True, metavar="W",
              help=f"ISO 8608 waviness of the random road, {WAVINESS_RANGE[0]:g}-"
                   f"{WAVINESS_RANGE[1]:g} (other than 2: one synthesised profile for all "
                   "cars, no exact RMS).")
@click.option("--profile", "profile_path", type=click.Path(dir_okay=False), default=None,
              help="Road profile file for --road profile: CSV (distance, one or two tracks, "
                   "units in the header) or OpenCRG .crg.")
@click.option("--track", default=None,
              help="The CSV profile's track (column name, e.g. left; default the first).")
@click.option("--offset", type=float, default=None, metavar="M",
              help="OpenCRG profile: lateral position, m left of the reference line "
                   "(default 0).")
@click.option("--repeat", is_flag=True,
              help="Drive the profile again when the run is longer than it (else refused).")
@click.option("--speed-kmh", type=float, default=35.0, show_default=True, help="Speed, km/h.")
@click.option("--bump-height", type=float, default=0.05, show_default=True,
              help="Bump height A_b, m.")
@click.option("--bump-length", type=float, default=6.0, show_default=True,
              help="Bump length L, m (the paper prints 6 mm; read as 6 m).")
@click.option("--bump-side", type=click.Choice(BUMP_SIDES), default="both", show_default=True,
              help="Under which track of a full car the bump lies (a quarter car's wheel "
                   "and a half car's track meet it on any side).")
@click.option("--duration", type=float, default=None,
              help="Simulated time, s (default 3 for the bump, 10 for the random road).")
@click.option("--warmup", type=float, default=0.0, show_default=True,
              help="Time simulated before recording, s.")
@click.option("--start", type=click.Choice(STARTS), default="stationary", show_default=True,
              help="Each car starts in its loop's stationary state on a random road (no "
                   "warm-up bias), or at rest.")
@click.option("--dt", type=float, default=1e-3, show_default=True, help="Time step, s.")
@click.option("--instant", type=click.Choice(INSTANTS), default="continuous",
              show_default=True,
              help="What a half or full car's (--vehicle) RMS is: over all time, or at the "
                   "samples alone (rms_at_samples is given either way).")
@click.option("--samples", type=int, default=1, show_default=True,
              help="Number of sampled cars.")
@click.option("--seed", type=int, default=0, show_default=True, help="Monte Carlo seed.")
@noise_options
@click.option("--no-uncertainty", is_flag=True, help="Every car at the nominal masses.")
@click.option("--allow-unstable", is_flag=True, help="Simulate a non-stabilising design.")
@click.option("--force-limit", type=float, default=None, metavar="N",
              help="Actuator force limit (saturation), N (default none).")
@bandwidth_option
@damper_options
@limit_options
@click.option("--comfort/--no-comfort", default=True, show_default=True,
              help="ISO 2631-1 aw, VDV, crest factor and category (needs dt <= 2.5 ms).")
@click.option("--csv", "csv_path", type=OutputFile(), default=None,
              help="Write the time series to this CSV file.")
@click.option("--plot", "plot_path", type=OutputFile(image=True), default=None,
              help="Write a figure of the time series to this image file (.png, .svg, .pdf, ...).")
@tracks_option
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def simulate_cmd(controller, weights, gains, road, road_class, waviness, profile_path, track,
                 offset, repeat, speed_kmh, bump_height,
                 bump_length, bump_side, duration, warmup, start, dt, instant, samples, seed,
                 no_uncertainty,
                 allow_unstable, force_limit, actuator_bandwidth, damper, c_min, c_max,
                 damper_bandwidth, bump_stops, bump_clearance, rebound_clearance,
                 bump_stop_stiffness, no_lift_off, rate_limit, comfort, csv_path,
                 plot_path, tracks, as_json, **opts):
    """Simulate a batch of sampled cars and print mean RMS and peaks.

    \b
    Example:
      suspensim simulate --controller fslqr --road random --road-class C --samples 100 --json
      suspensim simulate --controller lqr --road bump --csv bump.csv --plot bump.png
      suspensim simulate --controller fslqr --force-limit 1500 --actuator-bandwidth 10
      suspensim simulate --controller fslqr --road profile --profile road.csv --repeat
      suspensim simulate --controller sh-onoff --damper semi-active --c-min 300 --c-max 4000
      suspensim simulate --controller lqr --damper semi-active --road-class H --bump-stops
      suspensim simulate --controller lqr --vehicle full.toml --speed-kmh 100 --samples 8
      suspensim simulate --controller lqr --vehicle full.toml --road bump --bump-side left
      suspensim simulate --controller lqr --vehicle full.toml --road bump --csv full.csv
    """
    body = body_from_options(opts)
    if body is not None:
        not_yet = ((damper not in (None, "passive"), "--damper"), (bump_stops, "--bump-stops"),
                   (rate_limit is not None, "--rate-limit"),
                   (profile_path is not None, "--profile"), (waviness != 2.0, "--waviness"))
        for given, flag in not_yet:
            if given:
                raise click.BadParameter(f"not on a {body.model} car yet ("
                                         "no force or rate limit, the linear tyre)",
                                         param_hint=flag)
        _simulate_body(controller, _body_controller(controller, weights, gains), body,
                       road=road, road_class=road_class, speed_kmh=speed_kmh,
                       bump=(bump_height, bump_length, bump_side),
                       duration=duration, warmup=warmup, start=start, dt=dt, instant=instant,
                       samples=samples, seed=seed, no_uncertainty=no_uncertainty,
                       allow_unstable=allow_unstable,
                       force_limit=force_limit, actuator_bandwidth=actuator_bandwidth,
                       csv_path=csv_path, plot_path=plot_path, tracks=tracks, as_json=as_json,
                       noise=_noise(opts), comfort=comfort)
        return
    if instant != "continuous":
        raise click.BadParameter(f"{instant!r} is for a half or full car (--vehicle FILE); a "
                                 "quarter car's RMS is over all time ('continuous') and its "
                                 "rms_at_samples the RMS at the samples",
                                 param_hint="--instant")
    car = vehicle_from_options(opts, ranges=True)
    ranges = None if no_uncertainty else ranges_from_options(opts, car)
    ctrl = make_controller(controller, car, weights=weights, gains=gains)
    actuator = _actuator(force_limit, actuator_bandwidth, rate_limit)
    file_damper, file_stops = _from_file(opts)
    damper_obj = _damper(controller, damper, c_min, c_max, damper_bandwidth, file_damper)
    stops = _stops(bump_stops, bump_clearance, rebound_clearance, bump_stop_stiffness,
                   file_stops)
    if (profile_path is None) == (road == "profile"):
        raise click.BadParameter("--road profile reads the road from --profile FILE, and "
                                 "--profile needs --road profile", param_hint="'--profile'")
    if road != "profile" and (track, offset, repeat) != (None, None, False):
        raise click.BadParameter("--track, --offset and --repeat choose the part of a "
                                 "profile file: they need --road profile",
                                 param_hint="'--road'")
    if road == "bump":
        road_obj = Bump(height=bump_height, length=bump_length, speed_kmh=speed_kmh,
                        side=bump_side)
    elif road == "profile":
        from ..profiles import read_profile

        road_obj = read_profile(profile_path, speed_kmh=speed_kmh, track=track, offset=offset,
                                repeat=repeat)
    else:
        road_obj = RandomRoad(road_class, speed_kmh, waviness=waviness)
    if duration is None:
        duration = {"bump": 3.0, "random": 10.0}.get(road)
    if duration is None:
        # the whole profile, in whole steps (the last one inside it), or 10 s repeated
        duration = 10.0 if repeat else dt * int((road_obj.length / road_obj.speed) / dt)
    record = "series" if (csv_path or plot_path) else "stats"
    bar = None
    if samples >= 100 and not as_json and stdout_is_terminal():
        from tqdm import tqdm

        bar = tqdm(total=samples, unit="car", desc=f"simulate {controller}")
    try:
        result = simulate(
            ctrl, road_obj, car=car, duration=duration, dt=dt, samples=samples, seed=seed,
            noise=_noise(opts), ranges=ranges, warmup=warmup, record=record,
            allow_unstable=allow_unstable, progress=None if bar is None else bar.update,
            actuator=actuator, comfort=comfort, start=start, damper=damper_obj,
            bump_stops=stops, lift_off=not no_lift_off,
        )
    finally:
        if bar is not None:
            bar.close()
    _write_series(result, csv_path, plot_path)
    payload = simulation_summary(controller, ctrl, result, road=road_obj, samples=samples,
                                 seed=seed, duration=duration, dt=dt, actuator=actuator,
                                 comfort=comfort)
    rms, peak = payload["rms"], payload["peak"]
    where = {"bump": "the bump", "profile": f"profile {profile_path}"}.get(
        road, f"class {road_class}" + (f" (w {waviness:g})" if waviness != 2 else ""))
    lines = [f"{controller} on {where} at "
             f"{speed_kmh:g} km/h, {samples} car(s), {duration:g} s, started "
             f"{'stationary' if payload['start'] == 'stationary' else 'at rest'}:"]
    exact = payload.get("exact_rms")
    for k in METRICS:
        line = f"  {k:6s} RMS {rms[k]:.6g}   peak {peak[k]:.6g}"
        if exact is not None and exact[k] > 0:
            line += (f"   exact RMS {exact[k]:.6g} "
                     f"({100 * payload['relative_error'][k]:+.1f} %)")
        lines.append(line)
    if exact is None and isinstance(road_obj, RandomRoad) and road_obj.rational:
        lines.append("  (no exact RMS: the loop is not linear, or not stable for every car)")
    lines.append(f"  SWSc and DTLc below 1: {'yes' if payload['within_limits'] else 'NO'}")
    if "damper" in payload:
        d = payload["damper_rms"]
        lines.append(f"  semi-active damper {c_min:g}-{c_max:g} N s/m: force RMS "
                     f"{d['damper_force']:.6g} N, mean absorbed power {d['damper_power']:.6g} W"
                     f" (RMS)")
    if "lift_off_fraction" in payload:
        lines.append(f"  wheel off the road {100 * payload['lift_off_fraction']:.3g} % of the "
                     f"time (longest flight {payload['longest_flight']:.3g} s); bump-stop "
                     f"hits {payload['bump_stop_hits']}, peak stop force "
                     f"{payload['peak_stop_force']:.6g} N")
    if comfort:
        c = payload["comfort"]
        lines.append(f"  ISO 2631-1: aw {c['aw']:.4g} m/s^2, VDV {c['vdv']:.4g} m/s^1.75, "
                     f"crest factor {c['crest_factor']:.3g} ({', '.join(c['category'])})")
    if payload["diverged"]:
        lines.append(f"  {payload['diverged']} car(s) diverged")
    lines += _wrote(csv_path, plot_path)
    emit(payload, as_json, "\n".join(lines))


def _simulate_body(name, ctrl, car, *, road, road_class, speed_kmh, bump, duration, warmup,
                   start, dt, instant, samples, seed, no_uncertainty, allow_unstable, force_limit,
                   actuator_bandwidth, csv_path, plot_path, tracks, as_json, noise, comfort):
    """``simulate`` of a half or full car: no force limit; the series by signal name in
    ``--csv`` and ``--plot``, as the quarter car's."""
    if force_limit is not None:
        raise click.BadParameter(f"not on a {car.model} car yet (an actuator without a "
                                 "force limit)", param_hint="--force-limit")
    if road == "profile":
        raise click.BadParameter(f"a {car.model} car runs on a random road or a bump so far",
                                 param_hint="--road")
    if road == "bump":
        height, length, side = bump
        road_obj = Bump(height=height, length=length, speed_kmh=speed_kmh, side=side)
        where = f"a bump ({side} side{'s' if side == 'both' else ''})"
    else:
        road_obj = RandomRoad(road_class, speed_kmh)
        where = f"class {road_class}"
    duration = {"bump": 3.0, "random": 10.0}[road] if duration is None else duration
    result = simulate(ctrl, road_obj, car=car, duration=duration, dt=dt, samples=samples,
                      seed=seed, ranges=None if no_uncertainty else BodyMassRanges(),
                      warmup=warmup, record="series" if (csv_path or plot_path) else "stats",
                      allow_unstable=allow_unstable, start=start, tracks=tracks, noise=noise,
                      comfort=comfort, actuator=_actuator(bandwidth=actuator_bandwidth),
                      instant=instant)
    _write_series(result, csv_path, plot_path)
    payload = body_simulation_summary(name, ctrl, result, road=road_obj, samples=samples,
                                      seed=seed, duration=duration, dt=dt)
    exact = payload.get("exact_rms")
    lines = [f"{name} on the {car.model} car, {where} at {speed_kmh:g} km/h "
             f"({tracks} tracks), {samples} car(s), {duration:g} s: RMS "
             f"{'over all time' if instant == 'continuous' else 'at the samples'}"]
    width = max(len(k) for k in payload["rms"])
    for k in payload["rms"]:
        line = f"  {k:{width}s} RMS {payload['rms'][k]:.6g}   peak {payload['peak'][k]:.6g}"
        if exact is not None and exact[k] > 0:
            line += f"   exact {exact[k]:.6g} ({100 * payload['relative_error'][k]:+.1f} %)"
        lines.append(line)
    lines.append(f"  SWSc and DTLc below 1 at every corner: "
                 f"{'yes' if payload['within_limits'] else 'NO'}")
    lines += _wrote(csv_path, plot_path)
    emit(payload, as_json, "\n".join(lines))


def _write_series(result, csv_path, plot_path):
    """The ``--csv`` and ``--plot`` files of a result with series, any model."""
    if csv_path:
        write_output(csv_path, result.to_csv)
    if plot_path:
        from ..plots import save_time_series_figure

        write_output(plot_path, lambda tmp: save_time_series_figure(result, tmp), image=True)


def _wrote(*paths):
    return [f"  wrote {path}" for path in paths if path]
