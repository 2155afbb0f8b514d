"""``suspensim export``: the designed law as C99 code for an ECU, an FMI 2.0 FMU, or JSON."""

from __future__ import annotations

from pathlib import Path

import click

from .._checks import SuspensionError
from ..controllers import DEFAULT_LOWER, DEFAULT_UPPER, FSLQR, PAPER_LQR_WEIGHTS, make_controller
from . import cli
from ._common import (
    FloatList,
    OutputFile,
    body_from_options,
    emit,
    to_jsonable,
    vehicle_from_options,
    vehicle_options,
)
from .run import controller_options

__all__ = ["export"]


def design_options(func):
    """The options of ``suspensim design`` / ``simulate`` that pick and design the law."""
    func = click.option("--dt", type=float, default=1e-3, show_default=True,
                        help="Sample time of the law, s.")(func)
    func = click.option("--starts", type=click.IntRange(min=1), default=16, show_default=True,
                        help="Random starting points of --optimise.")(func)
    func = click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
                        help="Seed of the starting points of --optimise.")(func)
    func = click.option("--upper", type=FloatList(4), default=",".join(map(str, DEFAULT_UPPER)),
                        show_default=True, help="Upper bounds of q1..q4 for --optimise.")(func)
    func = click.option("--lower", type=FloatList(4), default=",".join(map(str, DEFAULT_LOWER)),
                        show_default=True, help="Lower bounds of q1..q4 for --optimise.")(func)
    func = click.option("--optimise", is_flag=True,
                        help="FSLQR: optimise the weights (eq. 15-18) instead of --weights.")(func)
    return controller_options(func)


def _controller(car, controller, weights, gains, optimise, lower, upper, seed, starts):
    if optimise and controller != "fslqr":
        raise SuspensionError(f"--optimise applies to fslqr, not to {controller!r}")
    if optimise and weights is not None:
        raise SuspensionError("give --weights or --optimise, not both")
    if optimise:
        return FSLQR.optimised(car, lower=lower, upper=upper, seed=seed, starts=starts)
    return make_controller(controller, car, weights=weights, gains=gains)


def _named(ctx, param, value):
    """An output directory that is named: ``--out ''`` would mean the current directory."""
    if value is not None and not value.strip():
        raise click.BadParameter("must name a directory; got ''")
    return value


@cli.group()
def export():
    """Export a designed law: C99 code for a controller, an FMU, or JSON for other tools."""


@export.command("c")
@design_options
@click.option("--out", "out_dir", type=click.Path(file_okay=False), required=True,
              callback=_named, help="Directory for <prefix>.h and <prefix>.c (created if "
              "missing).")
@click.option("--float32", "float32", is_flag=True,
              help="Single-precision arithmetic (default double).")
@click.option("--prefix", default="controller", show_default=True,
              help="Prefix of the file names and of every C name.")
@click.option("--date", default=None, metavar="YYYY-MM-DD",
              help="Date for the header comment (default today).")
@click.option("--full-state", "full_state", is_flag=True,
              help="Write a full-state law (lqr) too: step then reads the plant state, "
                   "which a car's sensors do not measure (for a simulation tool).")
@click.option("--json", "as_json", is_flag=True, help="Print what was written as JSON.")
@vehicle_options
def export_c(controller, weights, gains, optimise, lower, upper, seed, starts, dt, out_dir,
             float32, prefix, date, full_state, as_json, **opts):
    """Write the law as C99 controller.h / controller.c: a state struct, init, output and
    step(travel, acceleration) -> force, with no dynamic memory and no includes. With a
    half or full car (--vehicle FILE, model = "half" or "full"): step(state, m, u) on
    fixed-size arrays, the signals m holds and the corners u holds named in the header
    (passive, lqr with --full-state, skyhook at every corner; docs/export.md).

    \b
    Examples:
      suspensim export c --controller fslqr --out ecu
      suspensim export c --controller fslqr --optimise --float32 --out ecu32
      suspensim export c --controller pid --gains 0,80000,0 --out ecu_pid
      suspensim export c --vehicle examples/vehicles/full.toml --controller skyhook --out car
      suspensim export c --vehicle full.toml --controller lqr --full-state --out car_lqr
    """
    from ..export import exportable_law, write_c

    measures = ("sensors", "state") if full_state else ("sensors",)
    precision = "float32" if float32 else "double"
    body = body_from_options(opts)
    if body is not None:
        _export_body_c(body, controller, weights, gains, optimise, dt, out_dir, precision,
                       prefix, date, measures, as_json)
        return
    car = vehicle_from_options(opts)
    ctrl = _controller(car, controller, weights, gains, optimise, lower, upper, seed, starts)
    paths = write_c(ctrl, Path(out_dir), car=car, dt=dt, precision=precision, prefix=prefix,
                    date=date, measures=measures)
    _, rho = exportable_law(ctrl, car=car, dt=dt, precision=precision, measures=measures)
    payload = {"files": [str(p) for p in paths], "precision": precision, "dt": dt,
               "spectral_radius": rho, **ctrl.describe()}
    emit(payload, as_json, "\n".join(f"wrote {p}" for p in paths)
         + f"\n{controller} law at {dt:g} s in {precision}, closed-loop spectral radius "
         f"{rho:.9g} on the nominal car")


def _body_law(car, controller, weights, gains, optimise, dt):
    """The controller of a half or full car to export, and what its record says of it
    (None: the core's own description)."""
    from ..controllers.body_skyhook import (
        DEFAULT_ACCELEROMETERS,
        body_skyhook_law,
        corner_skyhook_c_sky,
    )
    from ..export import BODY_EXPORT_CONTROLLERS
    from ..vehicle import PAPER_VEHICLE

    if controller not in BODY_EXPORT_CONTROLLERS:
        raise click.BadParameter(f"{controller!r} is not exported for a {car.model} car yet; "
                                 f"give one of {', '.join(BODY_EXPORT_CONTROLLERS)}",
                                 param_hint="--controller")
    if optimise:
        raise click.BadParameter(f"applies to fslqr on a quarter car, not to {controller!r} "
                                 f"on a {car.model} car", param_hint="--optimise")
    if controller == "skyhook":
        # a design for the car it runs on: each corner's quarter car's H2 optimum
        chosen = weights if weights is not None else PAPER_LQR_WEIGHTS
        c_sky = corner_skyhook_c_sky(car, weights=chosen)
        return body_skyhook_law(car, c_sky, dt), {
            "controller": "skyhook", "c_sky": list(c_sky), "leak_hz": 0.05,
            "measures": "sensors", "weights": list(chosen),
            "accelerometers": list(DEFAULT_ACCELEROMETERS[car.model])}
    # only the LQR's weights are used: the gain is designed on the whole car
    return make_controller(controller, PAPER_VEHICLE, weights=weights, gains=gains), None


def _export_body_c(car, controller, weights, gains, optimise, dt, out_dir, precision, prefix,
                   date, measures, as_json):
    """``export c`` of a half or full car: the law of every corner in one step."""
    from ..export import exportable_law, write_c
    from ..signals import model_forces

    ctrl, description = _body_law(car, controller, weights, gains, optimise, dt)
    options = {"car": car, "dt": dt, "precision": precision, "measures": measures, "name": controller}
    paths = write_c(ctrl, Path(out_dir), prefix=prefix, date=date, description=description,
                    **options)
    law, rho = exportable_law(ctrl, **options)
    payload = {"files": [str(p) for p in paths], "precision": precision, "dt": dt,
               "spectral_radius": rho, "model": car.model, "reads": list(law.reads),
               "forces": list(model_forces(car.model)),
               **(description or {"controller": controller})}
    emit(payload, as_json, "\n".join(f"wrote {p}" for p in paths)
         + f"\n{controller} law of the {car.model} car at {dt:g} s in {precision}, "
         f"{len(law.reads)} reads, {len(car.corners)} forces, closed-loop spectral radius "
         f"{rho:.9g} on the nominal car")


def _fmu_file_options(func):
    """The options of an FMU file (where, its C name, sources only, date, JSON) and the car."""
    func = vehicle_options(func)
    func = click.option("--json", "as_json", is_flag=True,
                        help="Print what was written as JSON.")(func)
    func = click.option("--date", default=None, metavar="YYYY-MM-DD",
                        help="Date for the sources' comments and modelDescription.xml "
                             "(default today).")(func)
    func = click.option("--no-binary", "no_binary", is_flag=True,
                        help="A source FMU only: no binary compiled for this platform.")(func)
    func = click.option("--model-identifier", default=None,
                        help="The FMU's C name (default: the file name without .fmu).")(func)
    return click.option("--out", "out_path", type=click.Path(dir_okay=False), required=True,
                        help="The FMU file, NAME.fmu (its folder must exist).")(func)


@export.command("fmu")
@design_options
@_fmu_file_options
@click.option("--float32", "float32", is_flag=True,
              help="Single-precision arithmetic inside the law (default double).")
def export_fmu(controller, weights, gains, optimise, lower, upper, seed, starts, dt, out_path,
               model_identifier, float32, no_binary, date, as_json, **opts):
    """Write the law as an FMI 2.0 co-simulation FMU: the measurements in by name (m,
    m/s^2; the four states for lqr), the force out (N), a fixed step of --dt, the law's
    numbers as calculated parameters; the C99 export's code inside, as sources and compiled
    for this platform with the system C compiler (see docs/interop.md).

    \b
    Examples:
      suspensim export fmu --controller fslqr --out law.fmu
      suspensim export fmu --controller lqr --dt 0.002 --out lqr.fmu
      suspensim export fmu --controller pid --gains 0,80000,0 --no-binary --out pid.fmu
    """
    from ..fmu import write_fmu

    car = vehicle_from_options(opts)
    ctrl = _controller(car, controller, weights, gains, optimise, lower, upper, seed, starts)
    precision = "float32" if float32 else "double"
    done = write_fmu(ctrl, out_path, model_identifier=model_identifier, binary=not no_binary,
                     car=car, dt=dt, precision=precision, date=date)
    payload = {"file": str(done.path), "model_identifier": done.model_identifier,
               "guid": done.guid, "inputs": list(done.inputs), "outputs": list(done.outputs),
               "binary": done.binary, "note": done.note, "precision": precision, "dt": dt,
               **ctrl.describe()}
    emit(payload, as_json, f"wrote {done.path} ({controller} law at {dt:g} s; inputs "
         f"{', '.join(done.inputs)}; output force)"
         + (f"\n{done.note}" if done.note else f" with {done.binary}"))


@export.command("plant-fmu")
@click.option("--dt", type=float, default=1e-3, show_default=True,
              help="Sample time of the car, s (the law FMU's --dt).")
@_fmu_file_options
def export_plant_fmu(out_path, dt, model_identifier, no_binary, date, as_json, **opts):
    """Write the quarter car as an FMI 2.0 co-simulation FMU, sampled at --dt as the
    simulator runs it: force (N) and road_velocity (m/s) in; the state, the body
    acceleration, SWSc and DTLc out; to check a law FMU against in any importer.

    \b
    Examples:
      suspensim export plant-fmu --out car.fmu
      suspensim export plant-fmu --ms 1200 --dt 0.002 --out heavy_car.fmu
    """
    from ..fmu import write_plant_fmu

    car = vehicle_from_options(opts)
    done = write_plant_fmu(car, out_path, model_identifier=model_identifier,
                           binary=not no_binary, dt=dt, date=date)
    payload = {"file": str(done.path), "model_identifier": done.model_identifier,
               "guid": done.guid, "inputs": list(done.inputs), "outputs": list(done.outputs),
               "binary": done.binary, "note": done.note, "dt": dt, "vehicle": car.to_dict()}
    emit(payload, as_json, f"wrote {done.path} (the car at {dt:g} s; inputs "
         f"{', '.join(done.inputs)}; outputs {', '.join(done.outputs)})"
         + (f"\n{done.note}" if done.note else f" with {done.binary}"))


@export.command("json")
@design_options
@click.option("--out", "out_path", type=OutputFile(), default=None,
              help="Write the JSON to this file (default: print it).")
@click.option("--date", default=None, metavar="YYYY-MM-DD",
              help="Date recorded in the JSON (default today).")
@vehicle_options
def export_json(controller, weights, gains, optimise, lower, upper, seed, starts, dt,
                out_path, date, **opts):
    """The design as JSON (law matrices, weights, gains, vehicle, timing) for other tools;
    a half or full car's (--vehicle FILE) with the signals it reads and its forces by name.

    \b
    Examples:
      suspensim export json --controller fslqr
      suspensim export json --controller lqr --out lqr.json
      suspensim export json --vehicle examples/vehicles/full.toml --controller skyhook
    """
    from ..export import design_record, write_json

    body = body_from_options(opts)
    if body is not None:
        car = body
        ctrl, description = _body_law(body, controller, weights, gains, optimise, dt)
        named = {"name": controller, "description": description}
    else:
        car = vehicle_from_options(opts)
        ctrl = _controller(car, controller, weights, gains, optimise, lower, upper, seed,
                           starts)
        named = {}
    if out_path:
        path = write_json(ctrl, Path(out_path), car=car, dt=dt, date=date, **named)
        click.echo(f"wrote {path}")
    else:
        emit(to_jsonable(design_record(ctrl, car=car, dt=dt, date=date, **named)), True, "")
