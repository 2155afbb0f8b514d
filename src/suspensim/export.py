"""Export a designed law for a controller: C99 source (header and body) and a JSON record."""

from __future__ import annotations

import datetime
import json
import re
from pathlib import Path
from typing import Literal

import numpy as np
import scipy.linalg

from ._blas import one_blas_thread
from ._checks import SuspensionError, UnstableDesignError, check_choice, check_time_step
from ._version import __version__
from .bodies import FullCar, HalfCar, state_space
from .bodysim import BODY_CONTROLLERS, body_description, body_law, body_lqr_weights
from .closedloop import closed_loop, vehicle_spectral_radius
from .controllers.base import Controller
from .controllers.body_skyhook import DEFAULT_ACCELEROMETERS
from .controllers.fslqr import FSLQR, FSLQRDesign
from .controllers.lqr import FullStateLQR
from .controllers.passive import Passive
from .controllers.skyhook import Skyhook
from .law import DiscreteLaw
from .roads import RandomRoad
from .sensors import NO_NOISE
from .signals import MEASUREMENTS, STATES, corner_signals, model_forces, signal
from .vehicle import PAPER_VEHICLE, QuarterCar, VehicleBatch

__all__ = [
    "PRECISIONS",
    "JSON_FORMAT",
    "BODY_EXPORT_CONTROLLERS",
    "exportable_law",
    "whole_car_law",
    "c_sources",
    "write_c",
    "design_record",
    "write_json",
]

Precision = Literal["double", "float32"]
#: The floating-point types the C code can be written in.
PRECISIONS = ("double", "float32")
#: Name and version of the JSON record's layout.
JSON_FORMAT = ("suspensim-controller", 1)

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,30}")
_ISO_DATE = re.compile(r"[0-9]{4}-[0-9]{2}-[0-9]{2}")
_TIMING = (
    "Timing, at sample k (every DT seconds): travel[k] = zs - zu (m, positive when the\n"
    "suspension extends) and acceleration[k] = zs'' (m/s^2, body, positive up) are sampled\n"
    "just before the force steps, while u[k-1] still acts (eq. 7 and 20; the simulator's\n"
    "travel_measured and acc_measured); step() returns u[k] (N, positive pushes the body\n"
    "up and the wheel down), held until sample k + 1, and advances the law to k + 1."
)
_STATE_TIMING = (
    "Timing, at sample k (every DT seconds): the plant state x[k] = [zs - zu, zu - zr, zs',\n"
    "zu'] (m, m, m/s, m/s; eq. 1) is read at the sample (full-state LQR, eq. 14, which a\n"
    "car's sensors do not measure: for simulation tools); step() returns u[k] = -K x[k] (N,\n"
    "positive pushes the body up and the wheel down) and advances the law to k + 1."
)
#: The C argument of each measurement: a sensor law keeps ``travel, acceleration``.
_C_ARGUMENTS = {"sensors": ("travel", "acceleration"), "state": STATES}


def _law_and_name(controller: Controller, dt: float) -> tuple[DiscreteLaw, str]:
    if not isinstance(controller, Controller):
        raise SuspensionError(f"controller must be a Controller; got {controller!r}")
    return controller.law(dt), controller.name


def _spectral_radius(law: DiscreteLaw, car: QuarterCar, dt: float) -> float:
    loop = closed_loop(VehicleBatch.repeat(car, 1), law, RandomRoad(), NO_NOISE, dt)
    return float(vehicle_spectral_radius(loop)[0])


def _rounded(law: DiscreteLaw, dtype) -> DiscreteLaw:
    """The law with its coefficients rounded to ``dtype``, as the exported code holds them."""
    r = [np.asarray(a, dtype=dtype).astype(float) for a in (law.Ac, law.Bc, law.Cc, law.Dc)]
    return DiscreteLaw(*r, law.measures, law.dt, reads=law.reads)


def _require_stable(law: DiscreteLaw, name: str, car: QuarterCar, dt: float,
                    precision: str) -> float:
    radius = _body_spectral_radius if _is_body(car) else _spectral_radius
    rho = radius(law, car, dt)
    if rho >= 1.0:
        masses = (f"ms = {car.ms:g} kg, mu = {', '.join(f'{m:g}' for m in car.mu)} kg"
                  if _is_body(car) else f"ms = {car.ms:g} kg, mu = {car.mu:g} kg")
        raise UnstableDesignError(
            f"controller {name!r} does not stabilise the {_describe_car(car)} car ({masses}) "
            f"at dt = {dt!r} s: closed-loop spectral radius {rho:.6g} "
            ">= 1; refusing to export a law that would destabilise the car")
    if precision == "float32":
        rho32 = radius(_rounded(law, np.float32), car, dt)
        if rho32 >= 1.0:
            raise UnstableDesignError(
                f"controller {name!r} rounded to float32 does not stabilise the nominal car: "
                f"closed-loop spectral radius {rho32:.6g} >= 1; export it in double")
    return rho


#: The controllers whose law :func:`whole_car_law` builds for a half or a full car: those
#: that run on one (:data:`~suspensim.bodysim.BODY_CONTROLLERS`).
BODY_EXPORT_CONTROLLERS = BODY_CONTROLLERS


def _is_body(car) -> bool:
    return isinstance(car, (HalfCar, FullCar))


def whole_car_law(controller: Controller | DiscreteLaw, car: HalfCar | FullCar,
                  dt: float) -> DiscreteLaw:
    """The law of ``controller`` on the half or full car ``car``, one force per corner.

    A :class:`DiscreteLaw` with ``reads`` is taken as it is. Passive: no force, reading
    the car's sensors (travel at every corner, the default accelerometers). Full-state
    LQR: ``u = -K x`` on every state, designed on ``car`` with the controller's weights
    at every corner; sky-hook at every corner; the finite-state law (fslqr, h2): the
    simulator's own dispatch, :func:`~suspensim.bodysim.body_law`.

    Raises
    ------
    SuspensionError
        Another controller, or a law that is not a whole car's (argument ``controller``).
    """
    if isinstance(controller, DiscreteLaw):
        if controller.reads is None or controller.n_forces != len(car.corners):
            raise SuspensionError(
                f"controller: a {car.model} car's law reads named signals and commands "
                f"{len(car.corners)} forces ({', '.join(model_forces(car.model))})",
                argument="controller")
        if abs(controller.dt - dt) > 1e-15 * dt:
            raise SuspensionError(f"dt must equal the law's sample time {controller.dt!r}; "
                                  f"got {dt!r}", argument="dt")
        return controller
    if isinstance(controller, Passive):
        reads = (corner_signals("travel_measured", car.model)
                 + tuple(f"acc_measured_{c}" for c in DEFAULT_ACCELEROMETERS[car.model]))
        n = len(car.corners)
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, len(reads))), np.zeros((n, 0)),
                           np.zeros((n, len(reads))), "sensors", dt, reads=reads)
    return body_law(controller, car, dt)


def _body_description(controller, car: HalfCar | FullCar, law: DiscreteLaw,
                      name: str | None) -> dict:
    """What the header records of a whole car's design (the quarter car's
    ``describe()`` would give the quarter car's gain)."""
    if isinstance(controller, DiscreteLaw):
        return {"controller": name or "law"}
    out = {"controller": name or controller.name}
    if isinstance(controller, FullStateLQR):
        out["weights"] = body_lqr_weights(controller.design.weights)
    elif isinstance(controller, Skyhook):
        # u_i = -c_i v_i: the integrator's output gain, or the state law's gain on heave rate
        heave = law.reads.index("sprung_velocity") if law.measures == "state" else None
        out.update(c_sky=[-float(law.Cc[i, i]) if heave is None else -float(law.Dc[i, heave])
                          for i in range(law.n_forces)],
                   leak_hz=controller.leak_hz, measures=controller.measures)
    elif isinstance(controller, FSLQR):
        # the whole car's finite-state design (shared per car: not made again)
        out.update({k: v for k, v in body_description(controller, car, law.dt).items()
                    if k != "controller"})
    return out


def _body_spectral_radius(law: DiscreteLaw, car: HalfCar | FullCar, dt: float) -> float:
    """The spectral radius of the whole car's sampled loop under ``law``, the road still.

    The loop's state is ``[x, c, u[k-1]]``: the law reads ``m[k] = Cm x[k] + Dm u[k-1]``
    (a sensor sample carries the forces of the step before, as in the simulator), then
    ``u[k] = Cc c + Dc m``, ``x[k+1] = Phi x + Gamma u[k]``, ``c[k+1] = Ac c + Bc m``.
    The full car's road warp (``l A = 0``, ``l B = 0``: a pole at 1 that no force moves,
    :func:`~suspensim.bodies.state_space`) is left out: the loop is taken on the
    invariant subspace orthogonal to ``[l, 0, 0]``.
    """
    ss = state_space(car)
    nx, nu = ss.B.shape
    M = np.zeros((nx + nu, nx + nu))
    M[:nx, :nx], M[:nx, nx:] = ss.A, ss.B
    with one_blas_thread():
        X = scipy.linalg.expm(M * dt)
    Phi, Gam = X[:nx, :nx], X[:nx, nx:]
    rows = []
    for name in law.reads:
        if name in ss.states:
            rows.append((np.eye(nx)[ss.states.index(name)], np.zeros(nu)))
        elif name in ss.outputs:
            rows.append(ss.output(name))
        else:
            raise SuspensionError(f"the law reads {name!r}, no signal of the {car.model} car",
                                  argument="controller")
    Cm, Dm = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
    nc = law.n_states
    n = nx + nc + nu
    x, c, up = slice(0, nx), slice(nx, nx + nc), slice(nx + nc, n)
    U = np.zeros((nu, n))  # u[k] over the loop's state
    U[:, x], U[:, c], U[:, up] = law.Dc @ Cm, law.Cc, law.Dc @ Dm
    F = np.zeros((n, n))
    F[x] = Gam @ U
    F[x, x] += Phi
    F[c, x], F[c, c], F[c, up] = law.Bc @ Cm, law.Ac, law.Bc @ Dm
    F[up] = U
    fixed = scipy.linalg.null_space(np.hstack([ss.A, ss.B]).T)
    if fixed.shape[1]:
        lead = np.zeros((n, fixed.shape[1]))
        lead[x] = fixed
        V = scipy.linalg.null_space(lead.T)
        F = V.T @ F @ V
    with one_blas_thread():
        return float(np.max(np.abs(np.linalg.eigvals(F)))) if F.size else 0.0


def _describe_car(car) -> str:
    return f"nominal {car.model}" if _is_body(car) else "nominal"


def exportable_law(controller: Controller | DiscreteLaw, *, car: QuarterCar = PAPER_VEHICLE,
                   dt: float = 1e-3, precision: Precision = "double",
                   measures: tuple[str, ...] = ("sensors",),
                   name: str | None = None) -> tuple[DiscreteLaw, float]:
    """The law of ``controller`` at ``dt``, checked for export, and its spectral radius.

    Parameters
    ----------
    controller : Controller, or DiscreteLaw for a half or full car
        Designed on ``car``. A whole car's law is :func:`whole_car_law`'s.
    car : QuarterCar, HalfCar or FullCar
        The nominal car the law must stabilise.
    dt : float
        Sample time, s.
    precision : {"double", "float32"}
        The float32 law is checked again with its coefficients rounded.
    measures : tuple of str
        The kinds of law accepted: the C code reads the car's sensors only by default.
    name : str, optional
        The controller's name in messages (default its own, ``"law"`` for a law).

    Raises
    ------
    SuspensionError
        A law that reads what the export cannot give it (the full plant state), argument
        ``measures``.
    UnstableDesignError
        A law whose closed loop with the nominal car has spectral radius >= 1.
    """
    dt = check_time_step(dt)
    check_choice("precision", precision, PRECISIONS)
    if _is_body(car):
        law = whole_car_law(controller, car, dt)
        name = name or getattr(controller, "name", "law")
        if law.measures not in measures:
            raise SuspensionError(
                f"controller {name!r} cannot be exported as the {car.model} car's "
                f"step(sensors): it reads the full plant state ({len(law.reads)} states), "
                "which a car's travel sensors and accelerometers do not measure; export a "
                "sensor law, or accept state laws in measures for a simulation tool that "
                "has the plant state", argument="measures")
        return law, _require_stable(law, name, car, dt, precision)
    law, own = _law_and_name(controller, dt)
    name = name or own
    if law.measures not in measures:
        raise SuspensionError(
            f"controller {name!r} cannot be exported as step(travel, acceleration): it reads "
            "the full plant state [zs - zu, zu - zr, zs', zu'] (eq. 14), which a car's "
            "travel sensor and accelerometer do not measure; export 'fslqr', the "
            "sensor-only law of eq. 22, the state law as JSON (suspensim export json), or "
            "accept state laws in measures for a simulation tool that has the plant state",
            argument="measures")
    return law, _require_stable(law, name, car, dt, precision)


def _check_prefix(prefix: str) -> str:
    if not isinstance(prefix, str) or not _IDENTIFIER.fullmatch(prefix):
        raise SuspensionError(
            "prefix must be a C identifier of 1-31 letters, digits and underscores, not "
            f"starting with a digit; got {prefix!r}")
    return prefix


def _check_date(date) -> str:
    """``date`` as ``YYYY-MM-DD`` (today if None): a real calendar date and nothing else,
    since it is written into the generated code's comments."""
    if date is None:
        return datetime.date.today().isoformat()
    text = date.isoformat() if isinstance(date, datetime.date) else date
    try:
        if isinstance(text, str) and _ISO_DATE.fullmatch(text):
            return datetime.date.fromisoformat(text).isoformat()
    except ValueError:
        pass
    raise SuspensionError(f"date must be an ISO date YYYY-MM-DD; got {date!r}",
                          argument="date")


def _check_out(out) -> Path:
    if not str(out).strip():
        raise SuspensionError(f"the output path must not be empty; got {str(out)!r}",
                              argument="out")
    return Path(out)


def _design_lines(controller: Controller, car: QuarterCar) -> list[str]:
    desc = controller.describe()
    lines = [f"Controller: {desc['controller']}"]
    if "weights" in desc:
        lines.append("LQR weights q1..q4 (SWSc, DTLc, acceleration, force) = "
                     + ", ".join(repr(float(v)) for v in desc["weights"]))
    design = getattr(controller, "design", None)
    if isinstance(design, FSLQRDesign):
        lines.append(f"Weights optimised (eq. 15-18): f(X) = {design.objective:.6g}, "
                     f"K3 + K4 = {design.constraint_residual:.3g} N s/m, seed {design.seed}")
    if "gain" in desc:
        lines.append("LQR gain K1..K4 = " + ", ".join(repr(float(k)) for k in desc["gain"]))
    if "gains" in desc:
        lines.append("PID gains Kp, Ki, Kd = " + ", ".join(repr(float(k)) for k in desc["gains"])
                     + f"; integrator leak {desc['leak_hz']:g} Hz")
    lines.append("Vehicle (nominal, SI): " + ", ".join(
        f"{k} = {float(v)!r}" for k, v in car.to_dict().items()))
    return lines


class _Writer:
    """Literals and names of one exported law, in the chosen precision."""

    def __init__(self, prefix: str, precision: str):
        self.p = prefix
        self.P = prefix.upper()
        self.single = precision == "float32"
        self.real = f"{prefix}_real"
        self.ctype = "float" if self.single else "double"

    def lit(self, value: float) -> str:
        """The shortest literal that rounds to exactly ``value`` in the chosen type."""
        if self.single:
            text = np.format_float_scientific(np.float32(value), unique=True, trim="0")
        else:
            text = repr(float(value))
        if not any(c in text for c in ".eE"):
            text += ".0"
        return text + ("f" if self.single else "")

    def macro(self, value: float) -> str:
        """A literal safe to use as a macro body (negative values parenthesised)."""
        text = self.lit(value)
        return f"({text})" if text.startswith("-") else text

    def array(self, values) -> str:
        return "{" + ", ".join(self.lit(v) for v in values) + "}"


def _comment(lines: list[str]) -> str:
    """A C block comment of ``lines``: a ``*/`` inside them cannot end it early, nor a ``/*``
    draw the compiler's warning."""
    body = "\n".join(f" * {line}".rstrip().replace("*/", "* /").replace("/*", "/ *")
                     for text in lines for line in text.split("\n"))
    return f"/*\n{body}\n */\n"


def c_sources(
    controller: Controller | DiscreteLaw,
    *,
    car: QuarterCar = PAPER_VEHICLE,
    dt: float = 1e-3,
    precision: Precision = "double",
    prefix: str = "controller",
    date: str | None = None,
    measures: tuple[str, ...] = ("sensors",),
    name: str | None = None,
    description: dict | None = None,
) -> dict[str, str]:
    """C99 header and source of the law of ``controller``: ``{name: text}``.

    The code has no dynamic memory, no globals that change and no includes: a state
    struct, ``<prefix>_init``, ``<prefix>_output`` (``u[k]`` before the samples, for laws
    without feed-through) and ``<prefix>_step(state, travel, acceleration)``. FSLQR is
    written as eq. 22; every other sensor law as the discrete state-space form
    ``u = Cc c + Dc m``, ``c <- Ac c + Bc m``. Coefficients are printed so that they round
    to exactly the Python values (shortest round-trip literals).

    For a half or a full car (``car``) the law is :func:`whole_car_law`'s (or a
    :class:`DiscreteLaw` with ``reads``) and the code works on fixed-size arrays:
    ``<prefix>_step(state, const real m[<PREFIX>_READS], real u[<PREFIX>_FORCES])`` and
    ``<prefix>_output(state, u)``, the header naming every signal ``m`` holds and every
    corner ``u`` holds, in order (an index macro each, ``<PREFIX>_READ_ACC_MEASURED_FL``,
    ``<PREFIX>_FORCE_FL``).

    Parameters
    ----------
    controller : Controller
        A sensor law (FSLQR, PID, passive) designed on ``car``.
    car : QuarterCar
        The nominal car; the law must stabilise it.
    dt : float
        Sample time, s.
    precision : {"double", "float32"}
    prefix : str
        Prefix of every name and of the file names (``controller.h``, ``controller.c``).
    date : str, optional
        ISO date ``YYYY-MM-DD`` written in the header comment; default today. Anything
        else is refused: it would be pasted into the generated code.
    measures : tuple of str
        The kinds of law accepted. The default, the two sensors only, is what a car can
        run; ``("sensors", "state")`` also writes a full-state law (its ``step`` then reads
        the four states of eq. 1 by name), for a simulation tool that has the plant state
        (the FMU export, :mod:`suspensim.fmu`).
    name : str, optional
        The controller's name for the header (a whole car's law; default its own).
    description : dict, optional
        What the header records of the design (default ``controller.describe()``).

    Raises
    ------
    SuspensionError
        A full-state law, a bad prefix or precision; UnstableDesignError for a law that
        does not stabilise the nominal car.

    Examples
    --------
    >>> from suspensim import FSLQR, PAPER_VEHICLE
    >>> src = c_sources(FSLQR.designed(PAPER_VEHICLE), date="2024-01-01")
    >>> sorted(src)
    ['controller.c', 'controller.h']
    >>> "controller_step" in src["controller.h"]
    True
    """
    prefix = _check_prefix(prefix)
    law, rho = exportable_law(controller, car=car, dt=dt, precision=precision,
                              measures=measures, name=name)
    dt = law.dt
    date = _check_date(date)
    if _is_body(car):
        if description is None:
            description = _body_description(controller, car, law, name)
        return _body_sources(law, rho, car, description, _Writer(prefix, precision), date)
    args = _C_ARGUMENTS[law.measures]
    w = _Writer(prefix, precision)
    P, p, real = w.P, w.p, w.real
    is_fslqr = isinstance(controller, FSLQR)
    feedthrough = bool(np.any(law.Dc != 0.0))
    nc = law.n_states

    about = [
        f"{prefix}.h: active-suspension controller exported by suspensim {__version__} on {date}.",
        "",
        *_design_lines(controller, car),
        f"Sample time {dt!r} s ({1.0 / dt:.6g} Hz); arithmetic in {w.ctype}.",
        f"Closed-loop spectral radius with the nominal car: {rho:.12g} (< 1: stable).",
        "",
        (_TIMING if law.measures == "sensors" else _STATE_TIMING).replace("DT", f"{P}_DT"),
        "",
    ]
    if feedthrough:
        about.append("This law has feed-through (Dc != 0): u[k] needs the samples of step k;\n"
                     "sample, then apply what step returns.")
    else:
        about.append(f"No feed-through: u[k] is fixed before the samples of step k; sample,\n"
                     f"apply {p}_output(&state), then call {p}_step.")
    about += ["", "C99, no dynamic memory, no library calls. Regenerate rather than edit."]

    if is_fslqr:
        k1, _, k3, _ = (float(k) for k in controller.gain)
        a_travel, a_acc, a_force = controller.coefficients
        c = controller.car
        constants = [
            f"#define {P}_K1 {w.macro(k1)} /* LQR gain on the suspension travel, N/m */",
            f"#define {P}_K3 {w.macro(k3)} /* LQR gain on the body velocity, N s/m (K4 = -K3) */",
            f"#define {P}_MS {w.macro(c.ms)} /* nominal sprung mass, kg */",
            f"#define {P}_KS {w.macro(c.ks)} /* nominal suspension stiffness, N/m */",
            f"#define {P}_CS {w.macro(c.cs)} /* nominal suspension damping, N s/m */",
            "/* eq. 22: u[k+1] = A_TRAVEL travel[k] + A_ACC acceleration[k] + A_FORCE u[k] */",
            f"#define {P}_A_TRAVEL {w.macro(a_travel)} /* -(K1 - K3 ks/cs), N/m */",
            f"#define {P}_A_ACC {w.macro(a_acc)} /* K3 ms/cs, N s^2/m */",
            f"#define {P}_A_FORCE {w.macro(a_force)} /* -K3/cs */",
        ]
        struct = f"    {real} force; /* u[k], the force of the current step, N */"
    else:
        constants = [f"#define {P}_STATES {nc} /* order of the law's own state c */"]
        if nc:
            struct = f"    {real} c[{P}_STATES]; /* the law's state c[k] */"
        else:
            struct = f"    {real} force; /* the last force returned, N (a static law) */"

    params = ", ".join(f"{real} {a}" for a in args)
    read = ("travel[k] (m) and acceleration[k] (m/s^2)" if law.measures == "sensors"
            else "the state x[k] (m, m, m/s, m/s)")

    def dot(coefficients: str, row: str = "") -> str:
        return "(" + " + ".join(f"{coefficients}{row}[{i}] * {a}"
                                for i, a in enumerate(args)) + ")"

    header = _comment(about) + f"""#ifndef {P}_H
#define {P}_H

#ifdef __cplusplus
extern "C" {{
#endif

/* The floating-point type of every value. */
typedef {w.ctype} {real};

#define {P}_DT {w.macro(dt)} /* sample time, s */
#define {P}_SAMPLE_RATE_HZ {w.macro(1.0 / dt)}
#define {P}_FEEDTHROUGH {int(feedthrough)} /* 1 if u[k] depends on the samples of step k */
#define {P}_MEASUREMENTS {len(args)} /* arguments of {p}_step after the state */
{chr(10).join(constants)}

typedef struct {{
{struct}
}} {p}_state;

/* Start (or restart) the law: the state the simulator starts from. */
void {p}_init({p}_state *state);

/* u[k] before the samples of step k (the whole force when {P}_FEEDTHROUGH is 0), N. */
{real} {p}_output(const {p}_state *state);

/* Read {read}, return u[k] (N), advance to k + 1. */
{real} {p}_step({p}_state *state, {params});

#ifdef __cplusplus
}}
#endif

#endif /* {P}_H */
"""

    if is_fslqr:
        body = f"""void {p}_init({p}_state *state)
{{
    state->force = {w.lit(0.0)};
}}

{real} {p}_output(const {p}_state *state)
{{
    return state->force;
}}

{real} {p}_step({p}_state *state, {real} travel, {real} acceleration)
{{
    const {real} force = state->force;
    /* eq. 22, with the nominal ms, ks, cs folded into the three coefficients */
    state->force = ({P}_A_TRAVEL * travel + {P}_A_ACC * acceleration) + {P}_A_FORCE * force;
    return force;
}}
"""
    elif nc:
        rows = ",\n    ".join(w.array(r) for r in law.Ac)
        brows = ",\n    ".join(w.array(r) for r in law.Bc)
        body = f"""/* c[k+1] = Ac c[k] + Bc m[k], u[k] = Cc c[k] + Dc m[k], m = [{", ".join(args)}] */
static const {real} {p}_Ac[{P}_STATES][{P}_STATES] = {{
    {rows}
}};
static const {real} {p}_Bc[{P}_STATES][{P}_MEASUREMENTS] = {{
    {brows}
}};
static const {real} {p}_Cc[{P}_STATES] = {w.array(law.Cc[0])};
static const {real} {p}_Dc[{P}_MEASUREMENTS] = {w.array(law.Dc[0])};

void {p}_init({p}_state *state)
{{
    int i;
    for (i = 0; i < {P}_STATES; ++i) {{
        state->c[i] = {w.lit(0.0)};
    }}
}}

{real} {p}_output(const {p}_state *state)
{{
    {real} force = {w.lit(0.0)};
    int i;
    for (i = 0; i < {P}_STATES; ++i) {{
        force += {p}_Cc[i] * state->c[i];
    }}
    return force;
}}

{real} {p}_step({p}_state *state, {params})
{{
    const {real} force = {p}_output(state)
        + {dot(f"{p}_Dc")};
    {real} next[{P}_STATES];
    int i, j;
    for (i = 0; i < {P}_STATES; ++i) {{
        {real} sum = {w.lit(0.0)};
        for (j = 0; j < {P}_STATES; ++j) {{
            sum += {p}_Ac[i][j] * state->c[j];
        }}
        next[i] = sum + {dot(f"{p}_Bc", "[i]")};
    }}
    for (i = 0; i < {P}_STATES; ++i) {{
        state->c[i] = next[i];
    }}
    return force;
}}
"""
    else:
        body = f"""/* u[k] = Dc m[k];  m = [{", ".join(args)}] (a static law, no state) */
static const {real} {p}_Dc[{P}_MEASUREMENTS] = {w.array(law.Dc[0])};

void {p}_init({p}_state *state)
{{
    state->force = {w.lit(0.0)};
}}

{real} {p}_output(const {p}_state *state)
{{
    (void)state;
    return {w.lit(0.0)};
}}

{real} {p}_step({p}_state *state, {params})
{{
    state->force = {dot(f"{p}_Dc")};
    return state->force;
}}
"""
    source = (_comment([(f"{prefix}.c: the law described in {prefix}.h (suspensim "
                        f"{__version__}, {date}).")])
              + f'#include "{prefix}.h"\n\n' + body)
    return {f"{prefix}.h": header, f"{prefix}.c": source}


_BODY_TIMING = (
    "Timing, at sample k (every DT seconds): m[k] holds the signals below, sampled just\n"
    "before the forces step, while u[k-1] still acts: travel_measured_<c> = body minus\n"
    "wheel at corner c (m, positive when the suspension extends), acc_measured_<c> = the\n"
    "body's vertical acceleration at corner c (m/s^2, positive up) with the forces of the\n"
    "step before (the simulator's samples of the same names). step() writes u[k], one force\n"
    "per corner (N, positive pushes the body up and the wheel down), held until sample\n"
    "k + 1, and advances the law to k + 1."
)
_BODY_STATE_TIMING = (
    "Timing, at sample k (every DT seconds): m[k] is the plant state x[k] (the names below)\n"
    "read at the sample (full-state LQR, which a car's sensors do not measure: for\n"
    "simulation tools); step() writes u[k] = -K x[k], one force per corner (N, positive\n"
    "pushes the body up and the wheel down), and advances the law to k + 1."
)


def _value(v) -> str:
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(_value(x) for x in v) + ")"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return repr(float(v))
    return str(v)


def _body_sources(law: DiscreteLaw, rho: float, car: HalfCar | FullCar, description: dict,
                  w: _Writer, date: str) -> dict[str, str]:
    """The C99 header and source of a whole car's law, on fixed-size arrays."""
    P, p, real, dt = w.P, w.p, w.real, law.dt
    reads, forces = law.reads, model_forces(car.model)
    nc, nm, nu = law.n_states, len(reads), len(forces)
    feedthrough = bool(np.any(law.Dc != 0.0))
    design = [f"Controller: {description.get('controller', 'law')}"] + [
        f"{key} = {_value(value)}" for key, value in description.items() if key != "controller"]
    about = [
        (f"{p}.h: active-suspension controller of a {car.model} car exported by suspensim "
        f"{__version__} on {date}."),
        "",
        *design,
        "Vehicle (nominal, SI): " + ", ".join(f"{k} = {_value(v)}"
                                               for k, v in car.to_dict().items()),
        f"Sample time {dt!r} s ({1.0 / dt:.6g} Hz); arithmetic in {w.ctype}.",
        f"Closed-loop spectral radius with the nominal car: {rho:.12g} (< 1: stable).",
        "",
        (_BODY_TIMING if law.measures == "sensors" else _BODY_STATE_TIMING).replace(
            "DT", f"{P}_DT"),
        "",
        f"m[] ({P}_READS): " + ", ".join(reads) + ".",
        f"u[] ({P}_FORCES): " + ", ".join(forces) + " (corners " + ", ".join(
            c.upper() for c in car.corners) + ").",
        "",
    ]
    if feedthrough:
        about.append("This law has feed-through (Dc != 0): u[k] needs the samples of step k;\n"
                     "sample, then apply what step writes.")
    else:
        about.append(f"No feed-through: u[k] is fixed before the samples of step k; sample,\n"
                     f"apply what {p}_output(&state, u) writes, then call {p}_step.")
    about += ["", "C99, no dynamic memory, no library calls. Regenerate rather than edit."]
    read_macros = "\n".join(
        f"#define {P}_READ_{n.upper()} {i} /* {signal(n).unit}, {signal(n).description} */"
        for i, n in enumerate(reads))
    force_macros = "\n".join(f"#define {P}_{n.upper()} {i} /* N, corner {n[6:].upper()} */"
                              for i, n in enumerate(forces))
    if nc:
        struct = f"    {real} c[{P}_STATES]; /* the law's state c[k] */"
    else:
        struct = f"    {real} force[{P}_FORCES]; /* the last forces written, N (a static law) */"
    header = _comment(about).replace("\n * m[]", "\n * m[]") + f"""#ifndef {P}_H
#define {P}_H

#ifdef __cplusplus
extern "C" {{
#endif

/* The floating-point type of every value. */
typedef {w.ctype} {real};

#define {P}_DT {w.macro(dt)} /* sample time, s */
#define {P}_SAMPLE_RATE_HZ {w.macro(1.0 / dt)}
#define {P}_FEEDTHROUGH {int(feedthrough)} /* 1 if u[k] depends on the samples of step k */
#define {P}_READS {nm} /* signals in m[], the samples step reads */
#define {P}_FORCES {nu} /* forces in u[], one per corner */
#define {P}_STATES {nc} /* order of the law's own state c */

/* The index in m[] of each signal read. */
{read_macros}

/* The index in u[] of each corner's force. */
{force_macros}

typedef struct {{
{struct}
}} {p}_state;

/* Start (or restart) the law: the state the simulator starts from. */
void {p}_init({p}_state *state);

/* u[k] before the samples of step k (the whole force when {P}_FEEDTHROUGH is 0), N. */
void {p}_output(const {p}_state *state, {real} u[{P}_FORCES]);

/* Read m[k], write u[k] (N per corner), advance to k + 1. */
void {p}_step({p}_state *state, const {real} m[{P}_READS], {real} u[{P}_FORCES]);

#ifdef __cplusplus
}}
#endif

#endif /* {P}_H */
"""

    def table(rows) -> str:
        return "{\n    " + ",\n    ".join(w.array(r) for r in rows) + "\n}"

    dc = f"static const {real} {p}_Dc[{P}_FORCES][{P}_READS] = {table(law.Dc)};\n"
    if nc:
        tables = (
            f"/* c[k+1] = Ac c[k] + Bc m[k], u[k] = Cc c[k] + Dc m[k] */\n"
            f"static const {real} {p}_Ac[{P}_STATES][{P}_STATES] = {table(law.Ac)};\n"
            f"static const {real} {p}_Bc[{P}_STATES][{P}_READS] = {table(law.Bc)};\n"
            f"static const {real} {p}_Cc[{P}_FORCES][{P}_STATES] = {table(law.Cc)};\n" + dc)
        body = f"""{tables}
void {p}_init({p}_state *state)
{{
    int i;
    for (i = 0; i < {P}_STATES; ++i) {{
        state->c[i] = {w.lit(0.0)};
    }}
}}

void {p}_output(const {p}_state *state, {real} u[{P}_FORCES])
{{
    int i, j;
    for (i = 0; i < {P}_FORCES; ++i) {{
        {real} sum = {w.lit(0.0)};
        for (j = 0; j < {P}_STATES; ++j) {{
            sum += {p}_Cc[i][j] * state->c[j];
        }}
        u[i] = sum;
    }}
}}

void {p}_step({p}_state *state, const {real} m[{P}_READS], {real} u[{P}_FORCES])
{{
    {real} next[{P}_STATES];
    int i, j;
    {p}_output(state, u);
    for (i = 0; i < {P}_FORCES; ++i) {{
        {real} sum = {w.lit(0.0)};
        for (j = 0; j < {P}_READS; ++j) {{
            sum += {p}_Dc[i][j] * m[j];
        }}
        u[i] += sum;
    }}
    for (i = 0; i < {P}_STATES; ++i) {{
        {real} sum = {w.lit(0.0)};
        {real} read = {w.lit(0.0)};
        for (j = 0; j < {P}_STATES; ++j) {{
            sum += {p}_Ac[i][j] * state->c[j];
        }}
        for (j = 0; j < {P}_READS; ++j) {{
            read += {p}_Bc[i][j] * m[j];
        }}
        next[i] = sum + read;
    }}
    for (i = 0; i < {P}_STATES; ++i) {{
        state->c[i] = next[i];
    }}
}}
"""
    else:
        body = f"""/* u[k] = Dc m[k] (a static law, no state) */
{dc}
void {p}_init({p}_state *state)
{{
    int i;
    for (i = 0; i < {P}_FORCES; ++i) {{
        state->force[i] = {w.lit(0.0)};
    }}
}}

void {p}_output(const {p}_state *state, {real} u[{P}_FORCES])
{{
    int i;
    (void)state;
    for (i = 0; i < {P}_FORCES; ++i) {{
        u[i] = {w.lit(0.0)};
    }}
}}

void {p}_step({p}_state *state, const {real} m[{P}_READS], {real} u[{P}_FORCES])
{{
    int i, j;
    for (i = 0; i < {P}_FORCES; ++i) {{
        {real} sum = {w.lit(0.0)};
        for (j = 0; j < {P}_READS; ++j) {{
            sum += {p}_Dc[i][j] * m[j];
        }}
        u[i] = sum;
        state->force[i] = sum;
    }}
}}
"""
    source = (_comment([(f"{p}.c: the law described in {p}.h (suspensim "
                        f"{__version__}, {date}).")])
              + f'#include "{p}.h"\n\n' + body)
    return {f"{p}.h": header, f"{p}.c": source}


def write_c(controller: Controller, out_dir, **options) -> list[Path]:
    """Write :func:`c_sources` into ``out_dir`` (created if missing); the paths written."""
    out = _check_out(out_dir)
    files = c_sources(controller, **options)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in files.items():
        path = out / name
        path.write_text(text, encoding="utf-8")
        paths.append(path)
    return paths


def design_record(
    controller: Controller | DiscreteLaw,
    *,
    car: QuarterCar = PAPER_VEHICLE,
    dt: float = 1e-3,
    date: str | None = None,
    name: str | None = None,
    description: dict | None = None,
) -> dict:
    """The design as a JSON-ready dict, for tools other than the C compiler.

    Holds the discrete law (``Ac, Bc, Cc, Dc``, what it measures, ``dt``), the design
    (weights, gains), the nominal car, the spectral radius, the timing contract, and for
    FSLQR the three coefficients of eq. 22. Full-state laws are accepted here (their
    measurements are the four plant states); unstable ones are not.

    For a half or a full car (``car``; the law :func:`whole_car_law`'s) ``law`` lists
    the signals it reads as ``measurements`` and adds ``forces``, one per corner in corner
    order; ``vehicle`` is the whole car's parameters, per corner. ``name`` and
    ``description`` as in :func:`c_sources`.

    Examples
    --------
    >>> from suspensim import FSLQR, PAPER_VEHICLE
    >>> rec = design_record(FSLQR.designed(PAPER_VEHICLE), date="2024-01-01")
    >>> rec["law"]["measurements"]
    ['suspension_travel', 'sprung_acceleration']
    """
    law, rho = exportable_law(controller, car=car, dt=dt, measures=("sensors", "state"),
                              name=name)
    body = _is_body(car)
    if body:
        timing = _BODY_TIMING if law.measures == "sensors" else _BODY_STATE_TIMING
        design = description or _body_description(controller, car, law, name)
    else:
        timing, design = _TIMING, controller.describe()
    record = {
        "format": JSON_FORMAT[0],
        "format_version": JSON_FORMAT[1],
        "suspensim_version": __version__,
        "date": _check_date(date),
        "design": design,
        "vehicle": car.to_dict(),
        "dt": law.dt,
        "sample_rate_hz": 1.0 / law.dt,
        "spectral_radius": rho,
        "timing": " ".join(timing.replace("DT", "dt").split()),
        "law": {
            "measures": law.measures,
            "measurements": list(law.reads if body else MEASUREMENTS[law.measures]),
            **({"forces": list(model_forces(car.model))} if body else {}),
            "states": law.n_states,
            "feedthrough": bool(np.any(law.Dc != 0.0)),
            "Ac": law.Ac.tolist(),
            "Bc": law.Bc.tolist(),
            "Cc": law.Cc.tolist(),
            "Dc": law.Dc.tolist(),
        },
    }
    if body:
        return record
    fslqr = getattr(controller, "design", None)
    if isinstance(fslqr, FSLQRDesign):
        record["design"].update(objective=fslqr.objective,
                                constraint_residual=fslqr.constraint_residual,
                                seed=fslqr.seed)
    if isinstance(controller, FSLQR):
        a_travel, a_acc, a_force = controller.coefficients
        record["eq22"] = {"a_travel": a_travel, "a_acc": a_acc, "a_force": a_force}
    return record


def write_json(controller: Controller, path, **options) -> Path:
    """Write :func:`design_record` to ``path`` as JSON; the path."""
    path = _check_out(path)
    path.write_text(json.dumps(design_record(controller, **options), indent=2) + "\n",
                    encoding="utf-8")
    return path
