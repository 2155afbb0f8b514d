"""``suspensim design h2``, ``design robust`` and ``frequency``: the methods beyond the paper."""

from __future__ import annotations

import click

from ..analysis import closed_loop_poles
from ..controllers import CONTROLLER_NAMES, PAPER_LQR_WEIGHTS, make_controller
from ..controllers.h2 import H2FSLQR, StaticOutputFeedback, h2_design
from ..controllers.robust import RobustFSLQR, robust_design, worst_case_margin
from ..roads import ROAD_CLASSES, RandomRoad
from ..sensors import DEFAULT_NOISE, NO_NOISE
from ..signals import IDEAL_SIGNALS, PERFORMANCE
from . import cli
from ._common import (
    FloatList,
    emit,
    ranges_from_options,
    vehicle_from_options,
    vehicle_options,
)
from .design import _poles, design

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


def _controller(d, car, robust=False):
    if d.structure == "output":
        return StaticOutputFeedback(d.gains, d.gain_names, d)
    return (RobustFSLQR if robust else H2FSLQR)(d.gain, car, d)


def _payload(name, d, ctrl):
    return {"controller": name, "weights": list(d.weights), "gain": d.gain.tolist(),
            "closed_loop_poles": _poles(closed_loop_poles(ctrl, car=ctrl.car)
                                        if hasattr(ctrl, "car") else closed_loop_poles(ctrl)),
            **d.to_dict()}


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
    """
    car = vehicle_from_options(opts)
    d = h2_design(car, structure=structure, outputs=[s.strip() for s in outputs.split(",")],
                  weights=weights, road=RandomRoad(road_class, speed_kmh),
                  noise=NO_NOISE if no_noise else DEFAULT_NOISE, dt=dt,
                  min_damping=min_damping)
    ctrl = _controller(d, car)
    emit(_payload("h2", d, ctrl), as_json, _text(f"H2 design, structure {structure}", d))


@design.command("robust")
@_h2_options
@click.option("--vehicles", type=click.Choice(("corners", "sampled")), default="corners",
              show_default=True, help="Design set: nominal + corners of the ranges, or samples.")
@click.option("--samples", type=click.IntRange(min=1), default=16, show_default=True,
              help="Cars of a sampled design set.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of a sampled design set.")
@click.option("--aggregate", type=click.Choice(("max", "mean")), default="max",
              show_default=True, help="Worst-case or average cost over the set.")
@click.option("--grid", type=click.IntRange(min=2), default=5, show_default=True,
              help="Grid per mass range of the worst-case stability margin.")
def design_robust(weights, structure, outputs, road_class, speed_kmh, min_damping, no_noise,
                  dt, as_json, vehicles, samples, seed, aggregate, grid, **opts):
    """Gains that minimise the worst-case (or mean) cost over the mass uncertainty.

    Also prints the worst-case stability margin over the ranges of every controller.

    \b
    Example:
      suspensim design robust --json
      suspensim design robust --vehicles sampled --samples 32 --aggregate mean --min-damping 0.1
    """
    car = vehicle_from_options(opts)
    ranges = ranges_from_options(opts)
    d = robust_design(car, ranges, vehicles=vehicles, samples=samples, seed=seed,
                      aggregate=aggregate, structure=structure,
                      outputs=[s.strip() for s in outputs.split(",")], weights=weights,
                      road=RandomRoad(road_class, speed_kmh),
                      noise=NO_NOISE if no_noise else DEFAULT_NOISE, dt=dt,
                      min_damping=min_damping)
    ctrl = _controller(d, car, robust=True)
    margins = {"robust": worst_case_margin(ctrl, car, ranges, grid=grid, dt=dt).to_dict()}
    for name in CONTROLLER_NAMES:
        if name != "robust":
            margins[name] = worst_case_margin(make_controller(name, car), car, ranges,
                                              grid=grid, dt=dt).to_dict()
    payload = {**_payload("robust", d, ctrl), "margins": margins}
    lines = [_text(f"robust H2 design ({aggregate} over {vehicles}), structure {structure}", d),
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
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False), default=None,
              help="Write magnitude and phase of every output to this CSV file.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="Write a figure (SWSc, DTLc, acceleration) to this PNG file.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def frequency_cmd(controllers, road_input, fmin, fmax, points, dt, csv_path, plot_path,
                  as_json, **opts):
    """Closed-loop frequency responses from the road to SWSc, DTLc and acceleration.

    \b
    Example:
      suspensim frequency --controller passive --controller fslqr --controller h2 --plot f.png
    """
    import numpy as np

    from ..frequency import frequency_response, invariant_frequencies

    car = vehicle_from_options(opts)
    if not 0 < fmin < fmax:
        raise click.BadParameter(f"need 0 < fmin < fmax; got {fmin!r}, {fmax!r}")
    f = np.logspace(np.log10(fmin), np.log10(fmax), points)
    names = controllers or ("passive", "lqr", "fslqr")
    responses = {n: frequency_response(make_controller(n, car), f, car=car, dt=dt,
                                       road_input=road_input) for n in names}
    if csv_path:
        import pandas as pd

        frames = [r.to_pandas().assign(controller=n) for n, r in responses.items()]
        pd.concat(frames).to_csv(csv_path, index=False)
    if plot_path:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
        for ax, out in zip(axes, PERFORMANCE):
            for r in responses.values():
                r.plot(out, ax=ax)
            ax.set_title(out)
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend()
        fig.savefig(plot_path, dpi=120)
        plt.close(fig)
    payload = {"frequency_hz": f, "road_input": road_input,
               "invariant_frequencies_hz": invariant_frequencies(car),
               "magnitude": {n: {k: np.abs(v) for k, v in r.response.items()}
                             for n, r in responses.items()}}
    peaks = [f"  {n:8s} peak |acc| {np.max(r.magnitude('acc')):.4g} at "
             f"{f[np.argmax(r.magnitude('acc'))]:.3g} Hz" for n, r in responses.items()]
    for path in (csv_path, plot_path):
        if path:
            peaks.append(f"  wrote {path}")
    emit(payload, as_json, "\n".join([f"frequency response from road {road_input}"] + peaks))
