"""Every signal by name, with its unit, the named groups of them, and the per-car status.

One place names what the toolkit measures: the simulator's outputs, the statistics' keys,
the frequency responses, the measurements a law reads, the columns of a CSV or a study
table and the keys of every JSON payload all come from here. A model with several corners
names its signals by suffix (:func:`corner_signal`: ``swsc_fl``, ``force_r``); the quarter
car's are the bare names.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "ACCELEROMETERS",
    "Signal",
    "SIGNALS",
    "signal",
    "corner_signal",
    "corner_signals",
    "CORNERS",
    "MODELS",
    "BODY_MOTIONS",
    "BODY_VELOCITY",
    "BODY_ACCELERATION",
    "model_states",
    "model_outputs",
    "model_forces",
    "model_road_inputs",
    "metric_signals",
    "STATES",
    "SENSORS",
    "MEASUREMENTS",
    "IDEAL_SIGNALS",
    "OUTPUTS",
    "COMFORT_OUTPUTS",
    "DAMPER_OUTPUTS",
    "LIMIT_EVENTS",
    "PERFORMANCE",
    "METRICS",
    "INSTANTS",
    "Instant",
    "Status",
]


@dataclass(frozen=True)
class Signal:
    """A named quantity with its SI unit ("1" for a ratio) and what it is."""

    name: str
    unit: str
    description: str


def _table(*signals: Signal) -> dict[str, Signal]:
    table = {s.name: s for s in signals}
    if len(table) != len(signals):
        # one name, one definition: a second one would silently replace the first
        names = [s.name for s in signals]
        raise RuntimeError(f"signals defined twice: {sorted({n for n in names if names.count(n) > 1})}")
    return table


#: Every signal of the quarter car (a model with corners adds suffixed ones).
SIGNALS: dict[str, Signal] = _table(
    # performance outputs yr of eq. 5, the force, the sensors (eq. 6-7 plus noise), the road
    Signal("swsc", "1", "suspension work stroke coefficient, (zs - zu) / z_max"),
    Signal("dtlc", "1", "dynamic tyre load coefficient, kt (zu - zr) / ((ms + mu) g)"),
    Signal("acc", "m/s^2", "sprung-mass (body) vertical acceleration"),
    Signal("force", "N", "force acting on the car, up on the body, down on the wheel"),
    Signal("travel_measured", "m", "suspension-travel sensor, with noise"),
    Signal("acc_measured", "m/s^2", "body accelerometer, with noise"),
    Signal("road_height", "m", "road height under the wheel, zr"),
    Signal("road_velocity", "m/s", "zr', the road's vertical velocity under the wheel (w, eq. 3)"),
    Signal("acc_weighted", "m/s^2", "ISO 2631-1 Wk-weighted body acceleration a_w"),
    # a semi-active damper in place of the passive one (dampers.SemiActiveDamper)
    Signal("damper_force", "N", "semi-active damper's force, up on the body, -c (zs' - zu')"),
    Signal("damper_power", "W", "power the semi-active damper absorbs, c (zs' - zu')^2 >= 0"),
    Signal("damping_command", "N s/m", "damping coefficient the law commands, in [c_min, c_max]"),
    # the plant state x of eq. 1 and what a law may read ideally
    Signal("suspension_travel", "m", "zs - zu"),
    Signal("tyre_deflection", "m", "zu - zr"),
    Signal("sprung_velocity", "m/s", "zs', the body's absolute vertical velocity"),
    Signal("unsprung_velocity", "m/s", "zu', the wheel's absolute vertical velocity"),
    Signal("travel_rate", "m/s", "zs' - zu', the suspension's relative velocity"),
    Signal("sprung_acceleration", "m/s^2", "zs'', what a body accelerometer measures"),
    # the body of a half or full car: its rotations (theta front up, phi left up)
    Signal("pitch_rate", "rad/s", "theta', the body's pitch rate, front up"),
    Signal("roll_rate", "rad/s", "phi', the body's roll rate, left up"),
    Signal("pitch_acc", "rad/s^2", "theta'', the body's pitch acceleration, front up"),
    Signal("roll_acc", "rad/s^2", "phi'', the body's roll acceleration, left up"),
)

#: Corner suffixes of each model, in the order FL, FR, RL, RR (half car F, R).
CORNERS: dict[str, tuple[str, ...]] = {
    "quarter": ("",),
    "half": ("f", "r"),
    "full": ("fl", "fr", "rl", "rr"),
}

#: The body accelerometers a whole car carries by default, by corner (the one sensor set of
#: docs/vehicle.md): three on the full car (FL, FR, RL: three points not on one line fix
#: heave, pitch and roll), one per axle on the half car (heave and pitch). Every corner
#: also has a suspension-travel sensor.
ACCELEROMETERS: dict[str, tuple[str, ...]] = {"half": ("f", "r"), "full": ("fl", "fr", "rl")}

#: The models, by the name a vehicle file gives them (``model = "full"``).
MODELS = tuple(CORNERS)
#: The body's degrees of freedom of each model, in order: heave z at the centre of
#: gravity, pitch theta (front up), roll phi (left up).
BODY_MOTIONS: dict[str, tuple[str, ...]] = {
    "quarter": ("heave",),
    "half": ("heave", "pitch"),
    "full": ("heave", "pitch", "roll"),
}
#: The state and the output that name each body motion's velocity and acceleration.
BODY_VELOCITY = {"heave": "sprung_velocity", "pitch": "pitch_rate", "roll": "roll_rate"}
BODY_ACCELERATION = {"heave": "acc", "pitch": "pitch_acc", "roll": "roll_acc"}

#: The plant state x of eq. 1, in order.
STATES = ("suspension_travel", "tyre_deflection", "sprung_velocity", "unsprung_velocity")
#: The sensor outputs ys of eq. 6-7, in order.
SENSORS = ("suspension_travel", "sprung_acceleration")
#: What a law reads, in order, for each kind of law (:data:`~suspensim.law.Measured`).
MEASUREMENTS: dict[str, tuple[str, ...]] = {"state": STATES, "sensors": SENSORS}
#: Ideal signals a static output-feedback law may read, as rows over the state x.
IDEAL_SIGNALS: dict[str, tuple[float, float, float, float]] = {
    "suspension_travel": (1.0, 0.0, 0.0, 0.0),
    "tyre_deflection": (0.0, 1.0, 0.0, 0.0),
    "sprung_velocity": (0.0, 0.0, 1.0, 0.0),
    "unsprung_velocity": (0.0, 0.0, 0.0, 1.0),
    "travel_rate": (0.0, 0.0, 1.0, -1.0),
}

#: The outputs of every quarter-car closed loop, in order.
OUTPUTS = ("swsc", "dtlc", "acc", "force", "travel_measured", "acc_measured", "road_height")
#: The outputs of a closed loop built with comfort: a_w after the others.
COMFORT_OUTPUTS = OUTPUTS + ("acc_weighted",)
#: The outputs a semi-active damper adds after the others (or after a_w), in order.
DAMPER_OUTPUTS = ("damper_force", "damper_power", "damping_command")
#: What the hard limits report per car (and, in a summary, over the cars): bump-stop
#: hits (engagements of either stop), the peak stop force (N), the share of samples with
#: the wheel off the ground and the longest flight (s).
LIMIT_EVENTS = ("bump_stop_hits", "peak_stop_force", "lift_off_fraction", "longest_flight")
#: The performance outputs yr of eq. 5: the metrics of the paper's Tables 3-4, the ones an
#: improvement over passive is reported for, and the frequency responses.
PERFORMANCE = ("swsc", "dtlc", "acc")
#: The performance outputs and the force: the RMS and peaks every summary reports.
METRICS = PERFORMANCE + ("force",)

#: When an RMS or a response of a sampled-data loop is taken: "continuous", over all time
#: (the mean over each step, the default), or "samples", at the sample instants only
#: (just after each force step). See docs/conventions.md.
Instant = Literal["continuous", "samples"]
INSTANTS: tuple[str, ...] = ("continuous", "samples")


def signal(name: str) -> Signal:
    """The signal called ``name``, a corner's included (``swsc_fl`` is a swsc).

    Raises
    ------
    KeyError
        For a name that is no signal.
    """
    if name in SIGNALS:
        return SIGNALS[name]
    base, _, corner = name.rpartition("_")
    if base in SIGNALS and any(corner in c for c in CORNERS.values()):
        s = SIGNALS[base]
        return Signal(name, s.unit, f"{s.description}, corner {corner.upper()}")
    raise KeyError(name)


def corner_signal(name: str, corner: str) -> str:
    """``name`` at ``corner`` (``"swsc", "fl"`` -> ``"swsc_fl"``; the quarter car's ``""``
    leaves it bare)."""
    return f"{name}_{corner}" if corner else name


def corner_signals(name: str, model: str) -> tuple[str, ...]:
    """``name`` at every corner of ``model``, in the order FL, FR, RL, RR (half car F, R).

    >>> corner_signals("swsc", "half")
    ('swsc_f', 'swsc_r')
    >>> corner_signals("swsc", "quarter")
    ('swsc',)
    """
    return tuple(corner_signal(name, c) for c in CORNERS[model])


def model_states(model: str) -> tuple[str, ...]:
    """The plant state of ``model``, in order: the suspension travel and the tyre deflection
    at every corner, the body's velocities (:data:`BODY_VELOCITY`), the wheels' velocities.

    The quarter car's is :data:`STATES` (eq. 1).

    >>> model_states("quarter") == STATES
    True
    >>> model_states("half")[4:6]
    ('sprung_velocity', 'pitch_rate')
    """
    return (corner_signals("suspension_travel", model) + corner_signals("tyre_deflection", model)
            + tuple(BODY_VELOCITY[m] for m in BODY_MOTIONS[model])
            + corner_signals("unsprung_velocity", model))


def model_outputs(model: str) -> tuple[str, ...]:
    """The plant's outputs of ``model``, in order: SWSc and DTLc at every corner, the
    body's accelerations (:data:`BODY_ACCELERATION`), the body's vertical acceleration
    at every corner (not for the quarter car, whose one corner is ``acc``), the force at
    every corner, and the sensors (travel and body accelerometer at every corner, ideal:
    the closed loop adds the noise).

    The quarter car's are :data:`OUTPUTS` without the road height.

    >>> model_outputs("quarter") == OUTPUTS[:-1]
    True
    """
    corner_acc = () if model == "quarter" else corner_signals("acc", model)
    return (corner_signals("swsc", model) + corner_signals("dtlc", model)
            + tuple(BODY_ACCELERATION[m] for m in BODY_MOTIONS[model]) + corner_acc
            + corner_signals("force", model) + corner_signals("travel_measured", model)
            + corner_signals("acc_measured", model))


def model_forces(model: str) -> tuple[str, ...]:
    """The control inputs of ``model``: one actuator force per corner."""
    return corner_signals("force", model)


def model_road_inputs(model: str) -> tuple[str, ...]:
    """The disturbance inputs of ``model``: the road velocity under every wheel."""
    return corner_signals("road_velocity", model)


def metric_signals(metrics, model: str) -> tuple[str, ...]:
    """The signals that report each of ``metrics`` (:data:`METRICS`) on ``model``, in order.

    The quarter car's are the metrics themselves. On a half or full car SWSc, DTLc and the
    force are reported at every corner; ``acc`` by the body's accelerations
    (:data:`BODY_ACCELERATION`: heave at the CG, pitch, roll) and the body's vertical
    acceleration at every corner, where the passengers sit.

    >>> metric_signals(("swsc", "acc"), "half")
    ('swsc_f', 'swsc_r', 'acc', 'pitch_acc', 'acc_f', 'acc_r')
    >>> metric_signals(METRICS, "quarter") == METRICS
    True
    """
    out = []
    for m in metrics:
        if model == "quarter":
            out.append(m)
        elif m == "acc":
            out += [BODY_ACCELERATION[b] for b in BODY_MOTIONS[model]]
            out += corner_signals("acc", model)
        else:
            out += corner_signals(m, model)
    return tuple(out)


class Status(enum.StrEnum):
    """What became of one car of a batch; each member carries its message.

    A :class:`~enum.StrEnum`: a member equals its value (``Status.OK == "ok"``), so status
    arrays, tables and JSON hold the plain strings.
    """

    OK = "ok"
    DIVERGED = "diverged"
    UNSTABLE = "unstable"

    @property
    def message(self) -> str:
        return _STATUS_MESSAGES[self]


_STATUS_MESSAGES = {
    Status.OK: "finished with finite outputs",
    Status.DIVERGED: "a value, an RMS or a peak became non-finite (the run blew up)",
    Status.UNSTABLE: "the closed loop is unstable for this car (spectral radius >= 1), "
                     "simulated because unstable designs were allowed",
}
