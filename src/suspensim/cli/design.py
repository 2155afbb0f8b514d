"""``suspensim design``: weights -> gain (LQR) and the FSLQR weight optimisation."""

from __future__ import annotations

import click

from ..controllers import (
    DEFAULT_LOWER,
    DEFAULT_UPPER,
    PAPER_LQR_WEIGHTS,
    fslqr_design,
    lqr_design,
)
from ..summaries import body_lqr_design_summary, fslqr_design_summary, lqr_design_summary
from . import cli
from ._common import FloatList, body_from_options, emit, vehicle_from_options, vehicle_options


def _pole_lines(records) -> list[str]:
    """One line per discrete pole (a conjugate pair once, as +-): z, |z|, angle and the mode."""
    lines = []
    for r in records:
        re, im = r["z"]
        if im < 0:
            continue
        z = f"{re:.6g} +- {im:.4g}j" if im > 0 else f"{re:.6g}"
        line = f"  z = {z:24s} |z| {r['magnitude']:.6g}, angle {r['angle_deg']:.4g} deg"
        if r["kind"] in ("oscillatory", "real"):
            damping = "-" if r["damping"] is None else f"{r['damping']:.3g}"
            line += f": {r['frequency_hz']:.4g} Hz, damping ratio {damping}"
        else:
            line += f": {r['note']}"
        lines.append(line)
    return lines


def body_design(name: str, body, dt: float, as_json: bool, *, weights=None,
                quarter_only: tuple[str, ...] = ()) -> None:
    """``design fslqr|h2 --vehicle FILE``: the whole car's finite-state law as ``analyze``
    and ``simulate`` run it (:func:`~suspensim.bodysim.body_description`), after refusing
    the quarter car's design options given on the command line."""
    from ..bodysim import body_description
    from ..controllers import make_controller
    from ..vehicle import PAPER_VEHICLE

    ctx = click.get_current_context()
    for param in quarter_only:
        if ctx.get_parameter_source(param) is not click.core.ParameterSource.DEFAULT:
            raise click.BadParameter(
                f"applies to a quarter car's design; a {body.model} car's {name} is designed "
                "on its own loop (docs/vehicle.md)",
                param_hint=f"--{param.replace('_', '-')}")
    ctrl = make_controller(name, PAPER_VEHICLE, weights=weights)
    payload = {"model": body.model, "dt": dt, **body_description(ctrl, body, dt)}
    text = (f"{name} of the {body.model} car ({payload['method']}), reading "
            f"{', '.join(payload['reads'])} and its last forces\n"
            f"cost {payload['cost']:.6g}: {payload['cost_vs_lqr']:.4g} x full-state LQR's, "
            f"{payload['cost_vs_passive']:.4g} x passive's (at the samples, design loop "
            f"class {payload['design_loop']['road_class']} at "
            f"{payload['design_loop']['speed_kmh']:g} km/h)")
    emit(payload, as_json, text)


@cli.group()
def design():
    """Design a controller and print its gain."""


@design.command("lqr")
@click.option("--weights", type=FloatList(4), default=",".join(map(str, PAPER_LQR_WEIGHTS)),
              show_default=True, help="q1,q2,q3,q4: weights of SWSc, DTLc, acceleration, force.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def design_lqr(weights, as_json, **opts):
    """Full-state LQR with the cross term (eq. 10-14).

    \b
    Example:
      suspensim design lqr --weights 2,1,5,0 --json
      suspensim design lqr --vehicle examples/vehicles/full.toml --json
    """
    body = body_from_options(opts)
    if body is not None:
        from ..bodysim import body_lqr_weights
        from ..controllers.body_lqr import body_lqr_design

        d = body_lqr_design(body, body_lqr_weights(weights))
        payload = body_lqr_design_summary(d, body)
        rows = [f"  {force}: " + ", ".join(f"{state} {k:.6g}" for state, k in gains.items()
                                           if k != 0.0)
                for force, gains in payload["gain"].items()]
        emit(payload, as_json, f"LQR of the {body.model} car, weights {d.weights}\n"
             "gain K (u = -K x), N per unit of each state:\n" + "\n".join(rows))
        return
    car = vehicle_from_options(opts)
    d = lqr_design(car, weights)
    payload = lqr_design_summary(d)
    text = (f"LQR weights {list(d.weights)}\n"
            f"gain K = [{', '.join(f'{k:.6g}' for k in d.gain)}]\n"
            f"closed-loop poles: {', '.join(f'{p:.4g}' for p in d.poles)}")
    emit(payload, as_json, text)


@design.command("fslqr")
@click.option("--lower", type=FloatList(4), default=",".join(map(str, DEFAULT_LOWER)),
              show_default=True, help="Lower bounds of q1..q4 (eq. 18).")
@click.option("--upper", type=FloatList(4), default=",".join(map(str, DEFAULT_UPPER)),
              show_default=True, help="Upper bounds of q1..q4 (eq. 18).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the random starting points.")
@click.option("--starts", type=click.IntRange(min=1), default=16, show_default=True,
              help="Random starting points (the 16 corners of the box are always tried).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@vehicle_options
def design_fslqr(lower, upper, seed, starts, as_json, **opts):
    """Optimise the LQR weights so that the gain needs only the sensors (eq. 15-18).

    \b
    Example:
      suspensim design fslqr --lower 1,1,1,0 --upper 1e4,1e4,1e4,1e4 --seed 0 --json
      suspensim design fslqr --vehicle examples/vehicles/half.toml --json
    """
    body = body_from_options(opts)
    if body is not None:
        body_design("fslqr", body, 1e-3, as_json,
                    quarter_only=("lower", "upper", "seed", "starts"))
        return
    car = vehicle_from_options(opts)
    d = fslqr_design(car, lower=lower, upper=upper, seed=seed, starts=starts)
    payload = fslqr_design_summary(d, car)
    text = (f"FSLQR weights {[float(f'{w:.6g}') for w in d.weights]}\n"
            f"gain K = [{', '.join(f'{k:.6g}' for k in d.gain)}]\n"
            f"objective |K2|/min(|K1|,|K3|,|K4|) = {d.objective:.6g}\n"
            f"constraint K3 + K4 = {d.constraint_residual:.3g}\n"
            f"poles of the full-state design: {', '.join(f'{p:.4g}' for p in d.poles)}\n"
            "poles of the eq. 22 law at 1 ms (discrete, z):\n"
            + "\n".join(_pole_lines(payload["discrete_poles"])))
    emit(payload, as_json, text)


__all__ = ["design"]
