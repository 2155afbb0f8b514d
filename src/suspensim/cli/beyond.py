"""``suspensim design h2``, ``design robust`` and ``frequency``: the methods beyond the paper."""

from __future__ import annotations

import click

from .._checks import warn_renamed
from ..controllers import CONTROLLER_NAMES, PAPER_LQR_WEIGHTS
from ..controllers.h2 import h2_design
from ..controllers.robust import robust_design
from ..frequency import frequency_grid
from ..roads import ROAD_CLASSES, RandomRoad
from ..sensors import DEFAULT_NOISE, NO_NOISE
from ..signals import IDEAL_SIGNALS, INSTANTS
from ..summaries import (
    body_frequency_summary,
    frequency_responses,
    frequency_summary,
    h2_controller,
    h2_design_summary,
    robust_margins,
)
from . import cli
from ._common import (
    body_from_options,
    FloatList,
    OutputFile,
    emit,
    ranges_from_options,
    vehicle_from_options,
    vehicle_options,
    write_output,
)
from .design import design

__all__ = ["design_h2", "design_robust", "frequency_cmd"]


def _h2_options(func):
    opts = [
        click.option("--weights", type=FloatList(4),
                     default=",".join(map(str, PAPER_LQR_WEIGHTS)), show_default=True,
                     help="q1,q2,q3,q4 of the cost (eq. 10): SWSc, DTLc, acceleration, force."),
        click.option("--structure", type=click.Choice(("fslqr", "output")), default="fslqr",
                     show_default=True, help="fslqr: K1, K3 of the eq. 22 law on the noisy "
                     "sensors; output: static feedback on ideal --outputs."),
        click.option("--outputs", default="suspension_travel,travel_rate", show_default=True,
                     help=f"Signals of --structure output, comma-separated: {', '.join(IDEAL_SIGNALS)}."),
        click.option("--road-class", type=click.Choice(tuple(ROAD_CLASSES)), default="C",
                     show_default=True, help="ISO 8608 class of the design road."),
        click.option("--speed-kmh", type=float, default=35.0, show_default=True,
                     help="Design speed, km/h."),
        click.option("--min-damping", type=float, default=None,
                     help="Smallest damping ratio allowed for any pole (default none)."),
        click.option("--no-noise", is_flag=True, help="Design for ideal sensors."),
        click.option("--dt", type=float, default=1e-3, show_default=True, help="Time step, s."),
        click.option("--json", "as_json", is_flag=True, help="Print JSON."),
    ]
    for opt in reversed(opts):
        func = opt(func)
    return vehicle_options(func)


def _text(title, d):
    lines = [title,
             f"gains {', '.join(f'{n} = {g:.6g}' for n, g in zip(d.gain_names, d.gains))}",
             f"cost (eq. 10, {d.aggregate} over {len(d.costs)} car(s)) = {d.cost:.6g}"]
    lines += [f"  {k:8s} {v:.6g}" for k, v in d.baselines.items()]
    lines.append(f"smallest damping ratio {d.damping:.4g}, spectral radius {d.spectral_radius:.8g}")
    return "\n".join(lines)


@design.command("h2")
@_h2_options
def design_h2(weights, structure, outputs, road_class, speed_kmh, min_damping, no_noise, dt,
              as_json, **opts):
    """H2-optimal gains of a law structure: the paper's cost minimised directly.

    \b
    Example:
      suspensim design h2 --json
      suspensim design h2 --structure output --outputs suspension_travel,sprung_velocity
      suspensim design h2 --vehicle examples/vehicles/half.toml --json
    """
    body = body_from_options(opts)
    if body is not None:
        from .design import body_design

        body_design("h2", body, dt, as_json, weights=weights,
                    quarter_only=("structure", "outputs", "road_class", "speed_kmh",
                                  "min_damping", "no_noise"))
        return
    car = vehicle_from_options(opts)
    d = h2_design(car, structure=structure, outputs=[s.strip() for s in outputs.split(",")],
                  weights=weights, road=RandomRoad(road_class, speed_kmh),
                  noise=NO_NOISE if no_noise else DEFAULT_NOISE, dt=dt,
                  min_damping=min_damping)
    emit(h2_design_summary("h2", d, car), as_json, _text(f"H2 design, structure {structure}", d))


@design.command("robust")
@_h2_options
@click.option("--design-set", type=click.Choice(("corners", "sampled")), default=None,
              show_default="corners",
              help="Design set: nominal + corners of the ranges, or samples.")
@click.option("--vehicles", type=click.Choice(("corners", "sampled")), default=None,
              hidden=True, help="Old spelling of --design-set.")
@click.option("--samples", type=click.IntRange(min=1), default=16, show_default=True,
              help="Cars of a sampled design set.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of a sampled design set.")
@click.option("--aggregate", type=click.Choice(("max", "mean")), default="max",
              show_default=True, help="Worst-case or average cost over the set.")
@click.option("--grid", type=click.IntRange(min=2), default=5, show_default=True,
              help="Grid per mass range of the worst-case stability margin.")
def design_robust(weights, structure, outputs, road_class, speed_kmh, min_damping, no_noise,
                  dt, as_json, design_set, vehicles, samples, seed, aggregate, grid, **opts):
    """Gains that minimise the worst-case (or mean) cost over the mass uncertainty.

    Also prints the worst-case stability margin over the ranges of every controller.

    \b
    Example:
      suspensim design robust --json
      suspensim design robust --design-set sampled --samples 32 --aggregate mean --min-damping 0.1
    """
    if vehicles is not None:
        warn_renamed("--vehicles", "--design-set", "design robust")
        if design_set not in (None, vehicles):
            raise click.BadParameter(f"--design-set {design_set} and --vehicles {vehicles} "
                                     "disagree; give --design-set only", param_hint="--design-set")
    design_set = design_set or vehicles or "corners"
    car = vehicle_from_options(opts, ranges=True)
    ranges = ranges_from_options(opts, car)
    d = robust_design(car, ranges, design_set=design_set, samples=samples, seed=seed,
                      aggregate=aggregate, structure=structure,
                      outputs=[s.strip() for s in outputs.split(",")], weights=weights,
                      road=RandomRoad(road_class, speed_kmh),
                      noise=NO_NOISE if no_noise else DEFAULT_NOISE, dt=dt,
                      min_damping=min_damping)
    margins = robust_margins(h2_controller(d, car, robust=True), car, ranges, grid=grid, dt=dt)
    payload = {**h2_design_summary("robust", d, car, robust=True), "margins": margins}
    lines = [_text(f"robust H2 design ({aggregate} over {design_set}), structure {structure}",
                   d),
             "worst case over the ranges: spectral radius, smallest damping ratio, decay 1/s"]
    lines += [f"  {k:8s} {m['spectral_radius']:.8f}  {m['damping']:.4f}  {m['decay_rate']:.4g}"
              for k, m in margins.items()]
    emit(payload, as_json, "\n".join(lines))


@cli.command("frequency")
@click.option("--controller", "controllers", type=click.Choice(CONTROLLER_NAMES), multiple=True,
              help="Controller(s) to compare (repeat; default passive, lqr, fslqr).")
@click.option("--road-input", type=click.Choice(("height", "velocity")), default="height",
              show_default=True, help="Road height (m) or velocity (m/s) as the input.")
@click.option("--fmin", type=float, default=0.1, show_default=True, help="Lowest frequency, Hz.")
@click.option("--fmax", type=float, default=50.0, show_default=True, help="Highest frequency, Hz.")
@click.option("--points", type=click.IntRange(min=2), default=200, show_default=True,
              help="Log-spaced frequencies.")
@click.option("--dt", type=float, default=1e-3, show_default=True, help="Time step, s.")
@click.option("--instant", type=click.Choice(INSTANTS), default="continuous",
              show_default=True,
              help="The fundamental of the continuous outputs, or the samples' response.")
@click.option("--speed-kmh", type=float, default=None,
              help="Speed of a half or full car (--vehicle), km/h: the wheelbase delay "
                   "(default 100).")
@click.option("--tracks", type=click.Choice(("independent", "identical")),
              default="independent", show_default=True,
              help="A full car's right track: flat (independent) or the left's (identical).")
@click.option("--csv", "csv_path", type=OutputFile(), default=None,
              help="Write magnitude and phase of every output to this CSV file.")
@click.option("--plot", "plot_path", type=OutputFile(image=True), default=None,
              help="Write a figure (SWSc, DTLc, acceleration) to this PNG file.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def frequency_cmd(controllers, road_input, fmin, fmax, points, dt, instant, speed_kmh, tracks,
                  csv_path, plot_path, as_json, **opts):
    """Closed-loop frequency responses from the road to SWSc, DTLc and acceleration.

    \b
    Example:
      suspensim frequency --controller passive --controller fslqr --controller h2 --plot f.png
      suspensim frequency --controller passive --controller lqr --vehicle full.toml --json
    """
    import numpy as np

    f = frequency_grid(fmin, fmax, points)
    body = body_from_options(opts)
    if body is not None:
        _frequency_body(body, controllers or ("passive", "lqr", "fslqr"), f,
                        road_input=road_input,
                        speed_kmh=100.0 if speed_kmh is None else speed_kmh, tracks=tracks,
                        dt=dt, instant=instant, refused=(csv_path, plot_path),
                        as_json=as_json)
        return
    if speed_kmh is not None:
        raise click.BadParameter("a quarter car has no wheelbase: --speed-kmh is for a half "
                                 "or full car (--vehicle)", param_hint="--speed-kmh")
    car = vehicle_from_options(opts)
    responses = frequency_responses(controllers or ("passive", "lqr", "fslqr"), f, car=car,
                                    dt=dt, road_input=road_input, instant=instant)
    if csv_path:
        import pandas as pd

        frames = [r.to_pandas().assign(controller=n) for n, r in responses.items()]
        write_output(csv_path, lambda tmp: pd.concat(frames).to_csv(tmp, index=False))
    if plot_path:
        from ..plots.frequency import save_frequency_figure

        write_output(plot_path, lambda tmp: save_frequency_figure(responses, tmp), image=True)
    payload = frequency_summary(responses, car)
    peaks = [f"  {n:8s} peak |acc| {np.max(r.magnitude('acc')):.4g} at "
             f"{f[np.argmax(r.magnitude('acc'))]:.3g} Hz" for n, r in responses.items()]
    for path in (csv_path, plot_path):
        if path:
            peaks.append(f"  wrote {path}")
    emit(payload, as_json, "\n".join([f"frequency response from road {road_input}"] + peaks))


def _frequency_body(car, controllers, f, *, road_input, speed_kmh, tracks, dt, instant,
                    refused, as_json):
    """``frequency`` of a half or full car: magnitudes per m of road height, by signal."""
    import numpy as np

    from ..bodysim import BODY_CONTROLLERS
    from ..controllers import make_controller
    from ..vehicle import PAPER_VEHICLE

    if road_input != "height":
        raise click.BadParameter(f"a {car.model} car's response is per m of road height",
                                 param_hint="--road-input")
    for value, flag in zip(refused, ("--csv", "--plot")):
        if value is not None:
            raise click.BadParameter(f"not on a {car.model} car yet", param_hint=flag)
    if not speed_kmh > 0:
        raise click.BadParameter(f"must be > 0; got {speed_kmh!r}", param_hint="--speed-kmh")
    other = [c for c in controllers if c not in BODY_CONTROLLERS]
    if other:
        raise click.BadParameter(f"{other[0]!r} does not run on a half or full car yet; give "
                                 f"one of {', '.join(BODY_CONTROLLERS)}",
                                 param_hint="--controller")
    # only the LQR's weights are used: the gain is designed on the whole car
    ctrls = {c: make_controller(c, PAPER_VEHICLE) for c in controllers}
    payload = body_frequency_summary(ctrls, f, car=car, speed_kmh=speed_kmh, tracks=tracks,
                                     dt=dt, instant=instant)
    at = "" if instant == "continuous" else ", at the samples"
    lines = [f"frequency response of the {car.model} car at {speed_kmh:g} km/h, per m of "
             f"road height under the front wheel of the left track{at}"]
    for name, mags in payload["magnitude"].items():
        for k in ("acc", "pitch_acc") + (("roll_acc",) if car.model == "full" else ()):
            lines.append(f"  {name:8s} peak |{k}| {np.max(mags[k]):.4g} at "
                         f"{f[np.argmax(mags[k])]:.3g} Hz")
    emit(payload, as_json, "\n".join(lines))
