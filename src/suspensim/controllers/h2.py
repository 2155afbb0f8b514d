"""H2-optimal laws: the eq. 22 sensor-only law and static output feedback, tuned to eq. 10."""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._checks import SuspensionError, check_choice, check_vector, warn_renamed
from ..law import DiscreteLaw
from ..roads import RandomRoad
from ..sensors import DEFAULT_NOISE, SensorNoise
from ..signals import IDEAL_SIGNALS
from ..vehicle import PAPER_VEHICLE, QuarterCar, VehicleBatch
from ._h2problem import DEFAULT_ROAD, LawFamily, h2_cost
from ._optimise import H2Design, Model, optimise_family
from .base import Controller
from .parameters import Parameter, lqr_weights_parameter
from .fslqr import FSLQR
from .lqr import PAPER_LQR_WEIGHTS

__all__ = [
    "H2Design",
    "H2FSLQR",
    "StaticOutputFeedback",
    "LawFamily",
    "fslqr_family",
    "output_family",
    "h2_cost",
    "h2_design",
    "optimise_family",
    "DEFAULT_ROAD",
    "cached_h2",
]


def fslqr_family(car: QuarterCar) -> LawFamily:
    """The law of eq. 22 with free K1 (travel) and K3 (travel rate): what FSLQR runs.

    It reads the noisy travel and acceleration sensors and its own last force; K2 = 0
    and K4 = -K3 as in the paper, with the nominal car's ms, ks, cs (eq. 21-22).
    """

    def make_law(theta, dt):
        k1, k3 = theta
        return FSLQR(np.array([k1, 0.0, k3, -k3]), car).law(dt)

    return LawFamily("fslqr", ("K1", "K3"), make_law, np.array([1e4, 1e3]),
                     C=np.array([IDEAL_SIGNALS["suspension_travel"], IDEAL_SIGNALS["travel_rate"]]))


def output_family(signals: Sequence[str] = ("suspension_travel", "travel_rate")) -> LawFamily:
    """Static output feedback ``u = -sum_i K_i s_i`` on ideal signals of :data:`IDEAL_SIGNALS`.

    Raises
    ------
    SuspensionError
        No signal, a repeated one or an unknown name.
    """
    signals = tuple(signals)
    if not signals:
        raise SuspensionError("outputs must name at least one signal; allowed: "
                              f"{', '.join(IDEAL_SIGNALS)}", argument="outputs")
    for s in signals:
        if s not in IDEAL_SIGNALS:
            raise SuspensionError(f"output must be one of {', '.join(IDEAL_SIGNALS)}; got {s!r}",
                                  argument="outputs")
    if len(set(signals)) != len(signals):
        raise SuspensionError(f"outputs must not repeat a signal; got {list(signals)}",
                              argument="outputs")
    C = np.array([IDEAL_SIGNALS[s] for s in signals])
    if np.linalg.matrix_rank(C) < len(signals):
        raise SuspensionError(
            f"outputs {list(signals)} are linearly dependent (travel_rate is "
            "sprung_velocity - unsprung_velocity); drop one",
            argument="outputs",
        )
    typical = {"suspension_travel": 1e4, "tyre_deflection": 1e4}

    def make_law(theta, dt):
        return DiscreteLaw(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)),
                           -(np.asarray(theta) @ C)[None, :], "state", dt)

    scale = np.array([typical.get(s, 1e3) for s in signals])
    return LawFamily("output", signals, make_law, scale, C=C)


def h2_design(
    car: QuarterCar = PAPER_VEHICLE,
    *,
    structure: Literal["fslqr", "output"] = "fslqr",
    outputs: Sequence[str] = ("suspension_travel", "travel_rate"),
    weights=PAPER_LQR_WEIGHTS,
    road: RandomRoad = DEFAULT_ROAD,
    noise: SensorNoise = DEFAULT_NOISE,
    dt: float = 1e-3,
    model: Model = "discrete",
    min_damping: float | None = None,
    initial=None,
    max_iter: int = 200,
) -> H2Design:
    """The H2-optimal gain of a law structure on the nominal car.

    ``structure="fslqr"`` optimises K1, K3 of the eq. 22 law that FSLQR runs (noisy
    travel and acceleration sensors, one-step delay); ``structure="output"`` a static
    feedback on the ideal ``outputs`` (names of :data:`IDEAL_SIGNALS`; all four states give
    unrestricted static state feedback, whose optimum is the LQR gain in continuous time).
    The cost is eq. 10 (Q, N, R of :func:`~suspensim.controllers.lqr_weights`) per unit
    time under the random road and the sensor noise.

    Examples
    --------
    >>> d = h2_design()
    >>> d.cost < d.baselines["fslqr"]
    True
    """
    check_choice("structure", structure, ("fslqr", "output"))
    family = fslqr_family(car) if structure == "fslqr" else output_family(outputs)
    return optimise_family(family, VehicleBatch.repeat(car, 1), weights=weights, road=road,
                           noise=noise, dt=dt, model=model, min_damping=min_damping,
                           initial=initial, max_iter=max_iter)


@dataclass(frozen=True, eq=False)
class H2FSLQR(FSLQR):
    """The eq. 22 sensor-only law with H2-optimal K1, K3 (see :func:`h2_design`)."""

    name = "h2"

    @classmethod
    def parameters(cls) -> tuple[Parameter, ...]:
        return (lqr_weights_parameter(PAPER_LQR_WEIGHTS, "Weights of the eq. 10 cost that K1, K3 of the sensor law minimise (class-C road, 35 km/h)."),)

    @classmethod
    def designed(cls, car: QuarterCar = PAPER_VEHICLE, *, weights=PAPER_LQR_WEIGHTS,
                 **options) -> H2FSLQR:
        """K1, K3 that minimise eq. 10 for ``weights`` on ``car`` (see :func:`h2_design`).

        Without further options the design is made once per car and weights and then
        shared: the registry asks for it often, and the law is frozen.
        """
        q = check_vector("weights", weights, 4)
        if not options:
            return _shared_h2(cls, car, q)
        d = h2_design(car, structure="fslqr", weights=q, **options)
        return cls(d.gain, car, d)


@functools.lru_cache(maxsize=32)
def _shared_h2(cls: type[H2FSLQR], car: QuarterCar, weights: tuple) -> H2FSLQR:
    d = h2_design(car, structure="fslqr", weights=weights)
    return cls(d.gain, car, d)


@dataclass(frozen=True, eq=False)
class StaticOutputFeedback(Controller):
    """``u = -sum_i K_i s_i`` on ideal signals (names of :data:`IDEAL_SIGNALS`)."""

    gains: np.ndarray
    outputs: tuple[str, ...]
    design: H2Design | None = None
    name = "sof"

    @classmethod
    def designed(cls, car: QuarterCar = PAPER_VEHICLE, *,
                 outputs: Sequence[str] = ("suspension_travel", "travel_rate"),
                 weights=PAPER_LQR_WEIGHTS, **options) -> StaticOutputFeedback:
        """The gains on ``outputs`` that minimise eq. 10 for ``weights`` on ``car``.

        See :func:`h2_design` (``structure="output"``) for the options.
        """
        d = h2_design(car, structure="output", outputs=outputs, weights=weights, **options)
        return cls(d.gains, d.gain_names, d)

    def __post_init__(self):
        fam = output_family(self.outputs)
        object.__setattr__(self, "outputs", fam.names)
        object.__setattr__(self, "gains",
                           np.array(check_vector("gains", self.gains, fam.size)))

    @property
    def gain(self) -> np.ndarray:
        """As a full-state row K, u = -K x."""
        return self.gains @ np.array([IDEAL_SIGNALS[s] for s in self.outputs])

    def law(self, dt: float) -> DiscreteLaw:
        return output_family(self.outputs).make_law(self.gains, dt)

    def describe(self) -> dict:
        out = {"controller": self.name, "outputs": list(self.outputs),
               "gains": self.gains.tolist(), "gain": self.gain.tolist()}
        if self.design is not None:
            out["weights"] = list(self.design.weights)
            out["cost"] = self.design.cost
        return out


def cached_h2(car: QuarterCar, weights: tuple) -> H2FSLQR:
    """Deprecated: :meth:`H2FSLQR.designed` shares the default design itself."""
    warn_renamed("cached_h2(car, weights)", "H2FSLQR.designed(car, weights=weights)",
                 "suspensim.controllers.h2")
    return H2FSLQR.designed(car, weights=weights)
