"""Request and response models of the HTTP API, named as the command line's options."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_serializer

from ..bodyloop import TRACKS
from ..controllers import (
    CONTROLLER_NAMES,
    CONTROLLER_PARAMETERS,
    DEFAULT_LOWER,
    DEFAULT_UPPER,
    PAPER_LQR_WEIGHTS,
    SEMI_ACTIVE_NAMES,
)
from ..dampers import BumpStops, SemiActiveDamper
from ..roads import BUMP_SIDES, ROAD_CLASSES
from ..sensors import DEFAULT_NOISE
from ..signals import INSTANTS
from ..vehicle import PAPER_VEHICLE

__all__ = [
    "ControllerName",
    "WEB_PARAMETERS",
    "RoadClass",
    "CarFields",
    "VehicleFields",
    "BodyFields",
    "WholeCarFields",
    "NoiseFields",
    "DamperFields",
    "BumpStopFields",
    "ControllerSpec",
    "Scenario",
    "LQRDesignRequest",
    "FSLQRDesignRequest",
    "AnalyzeRequest",
    "SimulateRequest",
    "CompareRequest",
    "FrequencyRequest",
    "LQRDesignResponse",
    "FSLQRDesignResponse",
    "AnalyzeResponse",
    "BodyAnalyzeResponse",
    "BodySimulationPayload",
    "BodyCompareResponse",
    "BodyFrequencyPayload",
    "SimulationPayload",
    "CompareResponse",
    "FrequencyPayload",
    "JobStatus",
    "ErrorDetail",
    "ErrorResponse",
    "MessageResponse",
    "ConfigResponse",
    "ProfileInfo",
]

# Read when the web layer is imported, so controllers registered by other modules appear.
ControllerName = Literal[tuple(CONTROLLER_NAMES + SEMI_ACTIVE_NAMES)]  # type: ignore[valid-type]
#: The settings of the families the app runs: the linear laws and the semi-active laws
#: (these only with ``damper.kind`` "semi-active").
WEB_PARAMETERS = {name: CONTROLLER_PARAMETERS[name]
                  for name in CONTROLLER_NAMES + SEMI_ACTIVE_NAMES}
RoadClass = Literal[tuple(ROAD_CLASSES)]  # type: ignore[valid-type]

# Bounds that keep a request inside what the model means physically; the core checks
# the rest (e.g. low <= high of a range) and its message comes back as a 422.
Weight = Annotated[float, Field(ge=0.0, le=1e12)]
Gain = Annotated[float, Field(ge=-1e9, le=1e9)]
RangeMass = Annotated[float, Field(ge=0.1, le=1e5)]
# as --actuator-bandwidth; None is the paper's ideal actuator
ActuatorBandwidth = Annotated[float | None, Field(
    None, gt=0.0, le=1e6, description="First-order actuator bandwidth, Hz (default ideal).")]


class _Request(BaseModel):
    # strict: JSON false is not the number 0, "1" is not 1 (the spec says so)
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class CarFields(_Request):
    """The nominal quarter car (paper Table 1 by default)."""

    ms: float = Field(PAPER_VEHICLE.ms, ge=1.0, le=1e5, description="Sprung mass, kg.")
    mu: float = Field(PAPER_VEHICLE.mu, ge=0.1, le=1e4, description="Unsprung mass, kg.")
    ks: float = Field(PAPER_VEHICLE.ks, ge=1.0, le=1e8,
                      description="Suspension stiffness, N/m.")
    cs: float = Field(PAPER_VEHICLE.cs, ge=1e-3, le=1e6,
                      description="Suspension damping, N s/m.")
    kt: float = Field(PAPER_VEHICLE.kt, ge=1.0, le=1e8, description="Tyre stiffness, N/m.")
    ct: float = Field(PAPER_VEHICLE.ct, ge=0.0, le=1e6, description="Tyre damping, N s/m.")
    z_max: float = Field(PAPER_VEHICLE.z_max, ge=1e-4, le=10.0,
                         description="Suspension travel limit, m.")


class VehicleFields(CarFields):
    """The quarter car (paper Table 1 by default) and the ranges of its uncertain masses."""

    ms_range: list[RangeMass] | None = Field(
        None, min_length=2, max_length=2,
        description="Range of the sampled sprung mass [low, high], kg (default Table 1's "
                    "+-1.25 % about ms; analyze: the corners of the ranges given).")
    mu_range: list[RangeMass] | None = Field(
        None, min_length=2, max_length=2,
        description="Range of the sampled unsprung mass [low, high], kg (default Table 1's "
                    "+-3.5 % about mu; analyze: the corners of the ranges given).")


def _per_corner(low: float, high: float, what: str):
    """A per-corner field of a whole car: one number for every corner, or a list in corner
    order (its length is the core's to check, so that the message says which corners)."""
    item = Annotated[float, Field(ge=low, le=high)]
    return Annotated[item | list[item] | None, Field(
        None, description=f"{what}: one number for every corner or a list in corner order "
                          "(half car F, R; full car FL, FR, RL, RR).")]


_Width = Annotated[float, Field(ge=1e-3, le=100.0)]


def _body_scalar(low: float, high: float, what: str):
    return Annotated[float | None, Field(None, ge=low, le=high, description=what)]


class BodyFields(_Request):
    """A half or a full car: the keys of a vehicle TOML (``--vehicle``, docs/vehicle.md),
    those left out at the example car's values (``examples/vehicles/half.toml``,
    ``full.toml``)."""

    model: str = Field(max_length=16, description='"half" or "full".')
    ms: _body_scalar(1.0, 1e5, "Sprung mass, kg.")
    iy: _body_scalar(1e-3, 1e6, "Pitch inertia about the CG, kg m^2.")
    ix: _body_scalar(1e-3, 1e6, "Roll inertia about the CG, kg m^2 (full car).")
    a: _body_scalar(1e-3, 100.0, "CG to front axle, m.")
    b: _body_scalar(1e-3, 100.0, "CG to rear axle, m.")
    track: Annotated[_Width | list[_Width] | None, Field(
        None, description="Track width, m, or [front, rear] (full car).")]
    mu: _per_corner(0.1, 1e4, "Unsprung masses, kg")
    ks: _per_corner(1.0, 1e8, "Suspension stiffness, N/m")
    cs: _per_corner(1e-3, 1e6, "Suspension damping, N s/m")
    kt: _per_corner(1.0, 1e8, "Tyre stiffness, N/m")
    ct: _per_corner(0.0, 1e6, "Tyre damping, N s/m")
    z_max: _per_corner(1e-4, 10.0, "Suspension travel limit, m")
    anti_roll_front: _body_scalar(0.0, 1e8, "Front anti-roll bar roll stiffness, N m/rad "
                                            "(full car).")
    anti_roll_rear: _body_scalar(0.0, 1e8, "Rear anti-roll bar roll stiffness, N m/rad "
                                           "(full car).")
    g: _body_scalar(0.1, 100.0, "Gravity, m/s^2.")


class WholeCarFields(_Request):
    """A half or a full car in place of the quarter car, as ``--vehicle`` and ``--tracks``."""

    vehicle: BodyFields | None = Field(
        None, description="A half or a full car, the keys of a vehicle TOML; its parameters "
                          "replace the quarter car's fields, which are then not given.")
    tracks: Literal[TRACKS] = Field(  # type: ignore[valid-type]
        "independent", description="A full car's left and right tracks.")


class NoiseFields(_Request):
    """Sensor noise, as ``--travel-noise`` (or ``--travel-noise-density``), ``--acc-noise``
    (or ``--acc-noise-density``), ``--sensor-bandwidth`` and ``--no-noise``."""

    travel_noise: float = Field(
        DEFAULT_NOISE.std[0], ge=0.0, le=1.0, description="Travel sensor noise RMS over the "
        "sensor bandwidth (the std of every sample, at any dt), m.")
    acc_noise: float = Field(
        DEFAULT_NOISE.std[1], ge=0.0, le=100.0, description="Accelerometer noise RMS over "
        "the sensor bandwidth (the std of every sample, at any dt), m/s^2.")
    travel_noise_density: float | None = Field(
        None, ge=0.0, le=1.0, description="Travel sensor noise density, m/sqrt(Hz) (instead "
        "of travel_noise, which is then not given).")
    acc_noise_density: float | None = Field(
        None, ge=0.0, le=100.0, description="Accelerometer noise density, (m/s^2)/sqrt(Hz) "
        "(instead of acc_noise, which is then not given).")
    sensor_bandwidth_hz: float = Field(DEFAULT_NOISE.bandwidth_hz, gt=0.0, le=1e6,
                                       description="Corner of each sensor's first-order "
                                                   "low-pass, Hz.")
    no_noise: bool = Field(False, description="Ideal sensors.")


_DAMPER = SemiActiveDamper()
_STOPS = BumpStops()


class DamperFields(_Request):
    """The car's damper, as ``--damper``, ``--c-min``, ``--c-max`` and ``--damper-bandwidth``."""

    kind: Literal["passive", "semi-active"] = Field(
        "passive", description="passive: the car's cs, with the law's actuator beside it; "
        "semi-active: a controlled damper in place of cs, every active law by the "
        "clipped-optimal rule (needed by the semi-active laws).")
    c_min: float = Field(_DAMPER.c_min, gt=0.0, le=1e6,
                         description="Softest damping of the semi-active damper, N s/m.")
    c_max: float = Field(_DAMPER.c_max, gt=0.0, le=1e6,
                         description="Hardest damping of the semi-active damper, N s/m.")
    bandwidth_hz: float | None = Field(
        _DAMPER.bandwidth_hz, gt=0.0, le=1e6, description="Bandwidth of the damping command, "
        "Hz (null: the damping follows the command at once).")


class BumpStopFields(_Request):
    """Bump and rebound stops, as ``--bump-clearance``, ``--rebound-clearance`` and
    ``--bump-stop-stiffness``."""

    bump_clearance: float = Field(_STOPS.bump_clearance, gt=0.0, le=10.0,
                                  description="Free travel in compression, m.")
    rebound_clearance: float | None = Field(
        None, gt=0.0, le=10.0, description="Free travel in extension, m (default that of "
        "bump_clearance).")
    stiffness: float = Field(_STOPS.stiffness, gt=0.0, le=1e9,
                             description="The stops' rate at contact, N/m (progressive).")


def _setting(setting: str):
    """The request field of a controller setting, from the families' descriptions (the
    same the command line and make_controller use): length, bounds, units, defaults."""
    taking = [(name, p) for name, ps in WEB_PARAMETERS.items() for p in ps
              if p.name == setting]
    first = taking[0][1]
    component = Annotated[float, Field(ge=first.minimum, le=first.maximum)]
    components = ", ".join(f"{label} ({unit})" for label, unit in zip(first.labels, first.units))
    defaults = "; ".join(f"{name} {list(p.default)}" for name, p in taking)
    what = first.help if len(taking) == 1 else ""
    return Annotated[list[component] | None, Field(
        None, min_length=first.size, max_length=first.size,
        description=f"{components} of {', '.join(n for n, _ in taking)}. {what}"
                    f"Default: {defaults}.")]


class ControllerSpec(_Request):
    """One controller, as ``--controller``, ``--weights`` and ``--gains``."""

    controller: ControllerName = Field(description="Controller to run.")
    weights: _setting("weights")
    gains: _setting("gains")


class Scenario(VehicleFields, NoiseFields, WholeCarFields):
    """Road, time and Monte Carlo settings shared by ``simulate`` and the comparisons."""

    road: Literal["bump", "random", "profile"] = Field(
        "random", description="Road excitation (profile: one uploaded with POST /api/profiles).")
    profile: str | None = Field(None, max_length=64, description="For road profile: the id "
                                "that POST /api/profiles returned.")
    track: str | None = Field(None, max_length=200, description="The CSV profile's track "
                              "(column name, e.g. left; default the first).")
    offset: float | None = Field(None, ge=-1000.0, le=1000.0, description="OpenCRG profile: "
                                 "lateral position, m left of the reference line (default 0).")
    repeat: bool = Field(False, description="Drive the profile again when the run is longer "
                                            "than it (else refused).")
    road_class: RoadClass = Field("C", description="ISO 8608 class of the random road.")
    speed_kmh: float = Field(35.0, gt=0.0, le=300.0, description="Speed, km/h.")
    bump_height: float = Field(0.05, ge=-1.0, le=1.0, description="Bump height A_b, m.")
    bump_length: float = Field(6.0, gt=0.0, le=1000.0, description="Bump length L, m.")
    bump_side: Literal[BUMP_SIDES] = Field(  # type: ignore[valid-type]
        "both", description="Under which track of a full car the bump lies (a quarter "
        "car's wheel and a half car's track meet it on any side).")
    duration: float | None = Field(
        None, gt=0.0, le=3600.0,
        description="Simulated time, s (default 3 for the bump, 10 for the random road).")
    warmup: float = Field(0.0, ge=0.0, le=3600.0, description="Time simulated before recording, s.")
    start: Literal["stationary", "rest"] = Field(
        "stationary", description="Each car starts in its loop's stationary state on a "
        "random road (no warm-up bias), or at rest.")
    dt: float = Field(1e-3, ge=1e-5, le=0.1, description="Time step, s.")
    instant: Literal[INSTANTS] = Field(  # type: ignore[valid-type]
        "continuous", description="What a half or full car's rms is: over all time "
        "(continuous, the plant moving between samples) or at the samples alone; "
        "rms_at_samples is returned either way. The quarter car's rms is over all time.")
    samples: int = Field(1, ge=1, le=100_000, description="Number of sampled cars.")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="Monte Carlo seed.")
    no_uncertainty: bool = Field(False, description="Every car at the nominal masses.")
    allow_unstable: bool = Field(False, description="Simulate a non-stabilising design.")
    force_limit: float | None = Field(None, gt=0.0, le=1e7,
                                      description="Actuator force limit (saturation), N "
                                                  "(default none).")
    actuator_bandwidth: ActuatorBandwidth
    rate_limit: float | None = Field(None, gt=0.0, le=1e9,
                                     description="Actuator rate limit, N/s (default none).")
    damper: DamperFields = Field(default_factory=DamperFields,
                                 description="The car's damper (default passive).")
    bump_stops: bool | BumpStopFields = Field(
        False, description="Bump and rebound stops: true for the default ones "
        f"({_STOPS.bump_clearance:g} m clearance, {_STOPS.stiffness:g} N/m), or their settings.")
    lift_off: bool = Field(True, description="The tyre leaves the road instead of pulling "
                                             "(DTLc <= 1); false: the linear tyre.")
    comfort: bool = Field(True, description="ISO 2631-1 aw, VDV, crest factor and category "
                                            "(computed when dt <= 2.5 ms).")
    series: bool = Field(True, description="Return the time series of the first car.")
    # the uploaded profile's road, set by the app once it has found the profile
    _profile_road: object = PrivateAttr(None)


class LQRDesignRequest(VehicleFields):
    """``suspensim design lqr``."""

    weights: list[Weight] = Field(list(PAPER_LQR_WEIGHTS), min_length=4, max_length=4,
                                 description="q1..q4: weights of SWSc, DTLc, acceleration, force.")


class FSLQRDesignRequest(VehicleFields):
    """``suspensim design fslqr``."""

    lower: list[Weight] = Field(list(DEFAULT_LOWER), min_length=4, max_length=4,
                               description="Lower bounds of q1..q4 (eq. 18).")
    upper: list[Weight] = Field(list(DEFAULT_UPPER), min_length=4, max_length=4,
                               description="Upper bounds of q1..q4 (eq. 18).")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="Seed of the random starting points.")
    starts: int = Field(16, ge=1, le=256, description="Random starting points.")


class AnalyzeRequest(ControllerSpec, VehicleFields, NoiseFields, WholeCarFields):
    """``suspensim analyze``: exact stationary statistics on a random road."""

    road_class: RoadClass = Field("C", description="ISO 8608 road class.")
    speed_kmh: float = Field(35.0, gt=0.0, le=300.0, description="Speed, km/h.")
    dt: float = Field(1e-3, ge=1e-5, le=0.1, description="Time step, s.")
    actuator_bandwidth: ActuatorBandwidth


class SimulateRequest(ControllerSpec, Scenario):
    """``suspensim simulate``: one controller on a batch of sampled cars."""


class CompareRequest(Scenario):
    """Several controllers on the same cars, roads and noise (same seed)."""

    controllers: list[ControllerSpec] = Field(min_length=1, max_length=16,
                                              description="The controllers to compare.")


class FrequencyRequest(CarFields, WholeCarFields):
    """``suspensim frequency``: closed-loop responses from the road to the outputs."""

    controllers: list[ControllerSpec] = Field(
        default_factory=lambda: [ControllerSpec(controller=n) for n in ("passive", "lqr", "fslqr")],
        min_length=1, max_length=16, description="The controllers (default passive, lqr, fslqr).")
    road_input: Literal["height", "velocity"] = Field(
        "height", description="Road height (m) or velocity (m/s) as the input.")
    fmin: float = Field(0.1, gt=0.0, le=1e4, description="Lowest frequency, Hz.")
    fmax: float = Field(50.0, gt=0.0, le=1e4, description="Highest frequency, Hz.")
    points: int = Field(200, ge=2, le=2000, description="Log-spaced frequencies.")
    dt: float = Field(1e-3, ge=1e-5, le=0.1, description="Time step, s.")
    speed_kmh: float | None = Field(
        None, gt=0.0, le=300.0, description="Speed of a half or full car (vehicle), km/h: "
        "the wheelbase delay (default 100; a quarter car has none).")


# ---- responses -------------------------------------------------------------------------

Number = float | None  # None where the result is not finite (a diverged car)
Poles = list[list[float | None]]  # [[real, imag], ...] in 1/s


class _Response(BaseModel):
    model_config = ConfigDict(extra="allow")


class LQRDesignResponse(_Response):
    controller: str
    weights: list[float]
    gain: list[float]
    closed_loop_poles: Poles


class FSLQRDesignResponse(LQRDesignResponse):
    objective: float
    constraint_residual: float
    law_poles: Poles
    lower: list[float]
    upper: list[float]
    seed: int
    starts: int
    feasible_starts: int


class AnalyzeResponse(_Response):
    controller: str
    road_class: str
    speed_kmh: float
    # lqg's description overwrites the sensor-noise flag with the stds its filter assumes
    noise: bool | list[float]
    rms: dict[str, Number]
    improvement_over_passive: dict[str, Number]
    closed_loop_poles: Poles


class ProfileInfo(_Response):
    id: str
    name: str
    source: Literal["csv", "crg"]
    tracks: list[str]
    points: int
    length: float
    spacing: float
    trimmed: int


class SimulationPayload(_Response):
    controller: str
    road: str
    samples: int
    seed: int
    duration: float
    dt: float
    rms: dict[str, Number]
    peak: dict[str, Number]
    within_limits: bool
    diverged: int
    closed_loop_poles: Poles
    # the damper and the hard limits, as simulate --json (summaries.simulation_summary)
    lift_off: bool = False
    damper: dict | None = None
    damper_rms: dict[str, Number] | None = None
    damper_peak: dict[str, Number] | None = None
    bump_stops: dict | None = None
    bump_stop_hits: int | None = None
    peak_stop_force: Number = None
    lift_off_fraction: Number = None
    longest_flight: Number = None
    time: list[float] | None = None
    series: dict[str, list[Number]] | None = None
    series_stride: int = 1

    @model_serializer(mode="wrap")
    def _as_the_cli_gives_it(self, handler):
        # a run without a damper has no damper keys, in the CLI's JSON as here (one payload)
        data = handler(self)
        for key in ("damper", "damper_rms", "damper_peak"):
            if data.get(key) is None:
                data.pop(key, None)
        return data


class CompareResponse(_Response):
    results: dict[str, SimulationPayload]
    improvement_over_passive: dict[str, dict[str, Number]]
    passive_baseline_added: bool


class BodyAnalyzeResponse(_Response):
    """``analyze`` of a half or a full car (``summaries.body_analysis_summary``)."""

    controller: str
    model: str
    rms: dict[str, Number]
    rms_instant: str
    improvement_over_passive: dict[str, Number]


class BodySimulationPayload(_Response):
    """``simulate`` of a half or a full car (``summaries.body_simulation_summary``), with
    ``series``: car 0's time series by signal name (``swsc_fl``, ``roll_acc``, ...)."""

    controller: str
    model: str
    samples: int
    rms: dict[str, Number]
    peak: dict[str, Number]
    rms_instant: str
    within_limits: bool
    diverged: int
    time: list[float] | None = None
    series: dict[str, list[Number]] | None = None
    series_stride: int | None = None

    @model_serializer(mode="wrap")
    def _as_the_cli_gives_it(self, handler):
        # without series, the CLI's JSON itself: no keys for what was not asked for
        data = handler(self)
        for key in ("time", "series", "series_stride"):
            if data.get(key) is None:
                data.pop(key, None)
        return data


class BodyCompareResponse(_Response):
    results: dict[str, BodySimulationPayload]
    improvement_over_passive: dict[str, dict[str, Number]]
    passive_baseline_added: bool


class BodyFrequencyPayload(_Response):
    """``frequency`` of a half or a full car (``summaries.body_frequency_summary``)."""

    model: str
    frequency_hz: list[float]
    speed_kmh: float
    magnitude: dict[str, dict[str, list[Number]]]


class FrequencyPayload(_Response):
    frequency_hz: list[float]
    road_input: str
    invariant_frequencies_hz: dict[str, float]
    magnitude: dict[str, dict[str, list[Number]]]


class JobStatus(_Response):
    id: str
    status: Literal["queued", "running", "done", "cancelled", "failed"]
    done: int
    total: int
    progress: float
    error: str | None = None
    error_loc: list[str | int] | None = None
    result: CompareResponse | BodyCompareResponse | None = None


class ErrorDetail(BaseModel):
    loc: list[str | int]
    msg: str
    type: str


class ErrorResponse(BaseModel):
    """A refused request: the same shape as FastAPI's own validation errors."""

    detail: list[ErrorDetail]


class MessageResponse(BaseModel):
    """A refusal that is not about a field: unknown job, unreadable body."""

    detail: str


class ConfigResponse(_Response):
    controllers: list[str]
    semi_active_controllers: list[str] = []
    road_classes: dict[str, float]
    outputs: list[str]
    defaults: dict
    limits: dict
    fields: dict[str, dict]
    parameters: dict[str, list[dict]]
    models: dict[str, dict] = {}
