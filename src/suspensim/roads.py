"""Road excitations: the bump of eq. 23, the ISO 8608 random road of eq. 24, measured profiles."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np
from scipy.signal import lfilter

from ._checks import (
    Range,
    SuspensionError,
    check_choice,
    check_positive,
    renamed_fields,
    warn_renamed,
)

__all__ = [
    "ROAD_CLASSES",
    "ROAD_LIMITS",
    "BUMP_SIDES",
    "Bump",
    "RandomRoad",
    "MeasuredProfile",
    "PROFILE_ENDS",
    "Profile",
    "WAVINESS_RANGE",
    "Road",
    "iso8608_psd",
]

#: ISO 8608 geometric-mean roughness Gq(n0) at n0 = 0.1 cycles/m, m^3.
ROAD_CLASSES: dict[str, float] = {
    c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")
}

#: The plausible value of each road parameter; docs/limits.md gives the reasons.
ROAD_LIMITS = MappingProxyType({
    "speed_kmh": Range(0.1, 500.0, "km/h", "walking pace / 50 to above any road vehicle's "
                       "top speed"),
    "height": Range(-1.0, 1.0, "m", "a bump (> 0) or a pothole (< 0)"),
    "length": Range(1e-3, 1e4, "m", "a 1 mm ridge to a 10 km swell"),
    "start": Range(0.0, 1e6, "s", "within a run"),
    "f0": Range(1e-3, 10.0, "Hz", "the random road's low-frequency cut-off"),
    "n0": Range(1e-3, 10.0, "cycles/m", "a reference spatial frequency"),
    "gq": Range(1e-10, 1.0, "m^3", "ISO 8608 roughness, 1e5 times smoother than class A to "
                "beyond class H"),
    # measured roads: Dodds and Robson, J. Sound Vib. 31(2), 1973; ISO 8608 Annex C
    "waviness": Range(1.7, 3.3, "", "the waviness of measured roads"),
})

#: The waviness w a RandomRoad accepts (ROAD_LIMITS["waviness"]).
WAVINESS_RANGE = (ROAD_LIMITS["waviness"].lo, ROAD_LIMITS["waviness"].hi)

#: The most points a synthesised profile may have (80 MB of heights).
MAX_SYNTHESIS_POINTS = 10**7

#: One-sided PSD of the driving white noise w(t) of eq. 24 ("power spectrum 1").
#: Its autocorrelation is therefore 0.5 delta(t): the intensity used below.
WHITE_NOISE_INTENSITY = 0.5


def iso8608_psd(n, road_class: str = "C", *, n0: float = 0.1, waviness: float = 2.0):
    """One-sided spatial displacement PSD Gq(n0) (n / n0)^-w of ISO 8608, m^3."""
    check_choice("road_class", road_class, tuple(ROAD_CLASSES))
    n = np.asarray(n, dtype=float)
    return ROAD_CLASSES[road_class] * (n / n0) ** (-waviness)


class _DeterministicRoad:
    """A road whose height is a known function of time (same for every car)."""

    kind: ClassVar[str]

    def profile(self, t: np.ndarray) -> np.ndarray:
        """The road height zr under the wheel at times ``t``, m."""
        raise NotImplementedError

    def velocity_input(self, dt: float, n_steps: int, start: float = 0.0) -> np.ndarray:
        """zr' over each step for a road taken as piecewise linear between samples.

        With this reading the zero-order-hold discretisation of the plant's input
        w = zr' is exact, and the road is the sampled profile at every step.
        """
        t = start + dt * np.arange(n_steps + 1)
        return np.diff(self.profile(t)) / dt


#: Where a bump lies across a whole car's road: under the left track, the right one, or
#: both. A quarter car (one wheel) and a half car (one track) have it under their track.
BUMP_SIDES = ("left", "right", "both")


@renamed_fields(height_m="height", length_m="length", start_s="start")
@dataclass(frozen=True)
class Bump(_DeterministicRoad):
    """A single cosine bump (eq. 23).

    Parameters
    ----------
    height : float
        A_b, the bump height, m (paper: 50 mm).
    length : float
        L, the bump length, m. The paper prints 6 mm, which at 35 km/h lasts 0.6 ms,
        shorter than one 1 ms step; we read it as 6 m (see the report).
    speed_kmh : float
        Vehicle speed, km/h.
    start : float
        When the wheel reaches the bump, s (a whole car's front wheels; its rear wheels
        ``(a + b) / V`` later).
    side : {"left", "right", "both"}
        Under which track of a full car the bump lies (:data:`BUMP_SIDES`); a quarter
        car's wheel and a half car's track meet it whatever the side.
    """

    height: float = 0.05
    length: float = 6.0
    speed_kmh: float = 35.0
    start: float = 0.0
    side: str = "both"
    kind: ClassVar[str] = "bump"

    def __post_init__(self):
        for name in ("height", "length", "speed_kmh", "start"):
            object.__setattr__(self, name, ROAD_LIMITS[name].check(name, getattr(self, name)))
        check_choice("side", self.side, BUMP_SIDES)

    @property
    def speed(self) -> float:
        return self.speed_kmh / 3.6

    @property
    def duration(self) -> float:
        """L / V, how long the wheel is on the bump, s."""
        return self.length / self.speed

    @property
    def duration_s(self) -> float:
        """Deprecated spelling of :attr:`duration`."""
        warn_renamed("duration_s", "duration", "Bump")
        return self.duration

    def profile(self, t):
        t = np.asarray(t, dtype=float) - self.start
        on = (t >= 0) & (t <= self.duration)
        z = 0.5 * self.height * (1.0 - np.cos(2.0 * np.pi * self.speed / self.length * t))
        return np.where(on, z, 0.0)  # eq. 23


#: What a :class:`Profile` is beyond its last point: the end height kept ("hold"), the
#: profile again ("repeat") or no road at all, so that a run longer than it is refused.
PROFILE_ENDS = ("hold", "repeat", "refuse")


@renamed_fields(distance_m="distance", height_values_m="heights")
@dataclass(frozen=True)
class Profile(_DeterministicRoad):
    """A road given by its heights: ``heights`` (m) at ``distance`` (m), driven at ``speed_kmh``.

    The wheel is at ``x = V t`` (so a run samples the road at its own speed and time
    step); between the given points the road is linear, before the first point it keeps the
    first height. :func:`suspensim.profiles.read_profile` reads one from a CSV or OpenCRG
    file, its distance starting at 0.

    Parameters
    ----------
    distance, heights : sequence of float
        Distance along the track (strictly increasing) and the road height there, m.
    speed_kmh : float
        Vehicle speed, km/h.
    ends : {"hold", "repeat", "refuse"}
        Beyond the last point: keep the last height (default, for an obstacle given by a
        few points), start again from the first point (the last point joins the first over
        one mean spacing, before the first point too), or refuse a run that drives past it
        (what a measured road read from a file does unless asked to repeat).
    """

    distance: tuple[float, ...]
    heights: tuple[float, ...]
    speed_kmh: float = 35.0
    ends: str = "hold"
    kind: ClassVar[str] = "profile"

    def __post_init__(self):
        d = np.asarray(self.distance, dtype=float)
        z = np.asarray(self.heights, dtype=float)
        if d.ndim != 1 or d.shape != z.shape or d.size < 2:
            raise SuspensionError(
                "distance and heights must be 1-D of one length >= 2; "
                f"got shapes {d.shape} and {z.shape}", argument="heights"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(z))):
            raise SuspensionError("distance and heights must be finite", argument="heights")
        if np.any(np.diff(d) <= 0):
            raise SuspensionError("distance must be strictly increasing", argument="distance")
        object.__setattr__(self, "distance", tuple(d))
        object.__setattr__(self, "heights", tuple(z))
        object.__setattr__(self, "speed_kmh",
                           ROAD_LIMITS["speed_kmh"].check("speed_kmh", self.speed_kmh))
        check_choice("ends", self.ends, PROFILE_ENDS)

    @property
    def length(self) -> float:
        """From the first point to the last, m."""
        return self.distance[-1] - self.distance[0]

    @property
    def period(self) -> float:
        """The distance after which a repeated profile starts again: its length and one
        mean spacing (the join from the last point to the first), m."""
        return self.length * len(self.distance) / (len(self.distance) - 1)

    def profile(self, t):
        x = np.asarray(t, dtype=float) * self.speed_kmh / 3.6
        if self.ends == "repeat":
            return np.interp(x, self.distance, self.heights, period=self.period)
        return np.interp(x, self.distance, self.heights)

    def velocity_input(self, dt: float, n_steps: int, start: float = 0.0) -> np.ndarray:
        """As :meth:`_DeterministicRoad.velocity_input`; with ``ends="refuse"``, refuses a
        run that drives past the last point (a warm-up before the first keeps its height)."""
        self.require_length(start + dt * n_steps)
        return super().velocity_input(dt, n_steps, start)

    def require_length(self, end: float) -> None:
        """Refuse, when ``ends="refuse"``, a run that drives past the last point by time
        ``end`` (s)."""
        if self.ends != "refuse":
            return
        driven, last = end * self.speed, self.distance[-1]
        if driven > last * (1 + 1e-12):
            raise SuspensionError(
                f"the profile ends at {last:.6g} m ({last / self.speed:.4g} s at "
                f"{self.speed_kmh:g} km/h) but the run drives {driven:.6g} m "
                f"({end:.4g} s): a shorter duration, a longer profile, or repeat it",
                argument="duration")

    @property
    def digest(self) -> str:
        """SHA-256 of the distances and heights (float64): what a study's seed and hash
        hold of a profile, whatever its file is called."""
        data = np.concatenate([np.asarray(self.distance), np.asarray(self.heights)])
        return hashlib.sha256(data.astype("<f8").tobytes()).hexdigest()

    @property
    def speed(self) -> float:
        return self.speed_kmh / 3.6


#: The earlier name of :class:`Profile` (the same class).
MeasuredProfile = Profile


@dataclass(frozen=True)
class RandomRoad:
    """ISO 8608 random road as filtered white noise (eq. 24).

    ``zr' = -2 pi f0 zr + 2 pi n0 sqrt(Gq(n0) V) w(t)``, ``w`` white with one-sided PSD 1.
    The paper prints ``sqrt(Gq(n0)) V``; that form is not dimensionally consistent and
    gives a profile whose PSD grows with speed, so we use ``sqrt(Gq(n0) V)``, the form
    whose spatial PSD is ``Gq(n0) n0^2 / (n^2 + (f0/V)^2)``, i.e. ISO 8608 above the cut-off.

    Parameters
    ----------
    road_class : {"A", ..., "H"}
        ISO 8608 class; Gq(n0) is the class's geometric mean.
    speed_kmh : float
        Vehicle speed, km/h.
    f0 : float
        Lower cut-off frequency, Hz (paper: 0.0628).
    n0 : float
        Reference spatial frequency, cycles/m (0.1).
    gq : float, optional
        Roughness Gq(n0) in m^3, overriding the class value.
    waviness : float
        ISO 8608's exponent w of ``Gq(n0) (n / n0)^-w``, between 1.7 and 3.3 (measured
        roads; default 2, the class's). Only w = 2 is the first-order filter of eq. 24, so
        only then do the exact statistics (:func:`~suspensim.analysis.stationary_stats`)
        apply; for another w the PSD is ``Gq(n0) n0^w / (n^2 + nc^2)^(w/2)`` with the same
        cut-off ``nc = f0 / V``, and :func:`~suspensim.simulation.simulate` drives one
        profile of it made by :meth:`realisation` (docs/roads.md).
    """

    road_class: str = "C"
    speed_kmh: float = 35.0
    f0: float = 0.0628
    n0: float = 0.1
    gq: float | None = None
    waviness: float = 2.0
    kind: ClassVar[str] = "random"

    def __post_init__(self):
        check_choice("road_class", self.road_class, tuple(ROAD_CLASSES))
        for name in ("speed_kmh", "f0", "n0", "waviness") + (() if self.gq is None else ("gq",)):
            object.__setattr__(self, name, ROAD_LIMITS[name].check(name, getattr(self, name)))

    @property
    def rational(self) -> bool:
        """Whether eq. 24's first-order filter has this road's PSD (w = 2): the exact
        statistics and the simulator's road state need it."""
        return self.waviness == 2.0

    def _require_rational(self, what: str) -> None:
        if not self.rational:
            raise SuspensionError(
                f"{what} needs waviness 2, the first-order road filter of eq. 24; got "
                f"{self.waviness:g}: simulate drives a profile of any waviness, the exact "
                "statistics only w = 2", argument="waviness")

    @property
    def speed(self) -> float:
        return self.speed_kmh / 3.6

    @property
    def roughness(self) -> float:
        """Gq(n0), m^3."""
        return self.gq if self.gq is not None else ROAD_CLASSES[self.road_class]

    @property
    def pole(self) -> float:
        """a = 2 pi f0 of ``zr' = -a zr + b w``, 1/s."""
        return 2.0 * math.pi * self.f0

    @property
    def gain(self) -> float:
        """b = 2 pi n0 sqrt(Gq V) of eq. 24 (with the square root over V too)."""
        return 2.0 * math.pi * self.n0 * math.sqrt(self.roughness * self.speed)

    @property
    def height_std(self) -> float:
        """Stationary standard deviation of zr, m (w = 2)."""
        self._require_rational("the road filter")
        return math.sqrt(self.gain**2 * WHITE_NOISE_INTENSITY / (2.0 * self.pole))

    def spatial_psd(self, n):
        """The exact one-sided spatial PSD of the road, m^3: of the filtered noise for
        w = 2, ``Gq(n0) n0^w / (n^2 + (f0/V)^2)^(w/2)`` for any w."""
        n = np.asarray(n, dtype=float)
        w = self.waviness
        return self.roughness * self.n0**w / (n**2 + (self.f0 / self.speed) ** 2) ** (w / 2)

    def realisation(self, length: float, dx: float, rng: np.random.Generator, *,
                    start: float = 0.0, ends: str = "refuse") -> Profile:
        """One profile of this road by spectral synthesis, ``length`` m at spacing ``dx``.

        A sum of cosines at ``n_k = k / length`` (``k = 1 .. N/2 - 1``, ``N = length / dx``)
        with amplitudes ``sqrt(2 G(n_k) / length)`` and phases uniform on [0, 2 pi)
        (Shinozuka and Jan, J. Sound Vib. 25(1), 1972; ISO 8608 Annex F), summed by an
        inverse FFT: its PSD is :meth:`spatial_psd` at every bin, for any waviness, and the
        profile is periodic over ``length``. The mean of the heights is 0 by construction.

        Parameters
        ----------
        length, dx : float
            Length of the profile and spacing of its points, m (``dx`` at most a quarter
            of the length).
        rng : numpy.random.Generator
            Draws the phases.
        start : float
            Distance of the first point, m.
        ends : {"refuse", "repeat", "hold"}
            The profile's :attr:`Profile.ends`.
        """
        length = check_positive("length", length)
        dx = check_positive("dx", dx)
        n = int(round(length / dx))
        if n < 4:
            raise SuspensionError(f"a profile needs at least 4 points; length {length:g} m at "
                                  f"dx {dx:g} m gives {n}", argument="dx")
        if n > MAX_SYNTHESIS_POINTS:
            raise SuspensionError(f"a profile of {n} points ({length:g} m at dx {dx:g} m) is "
                                  f"more than the {MAX_SYNTHESIS_POINTS:.0e} allowed: a larger "
                                  "dx or a shorter length", argument="length")
        span = n * dx
        k = np.arange(n // 2 + 1)
        amplitude = np.zeros(k.size)
        amplitude[1:-1] = np.sqrt(2.0 * self.spatial_psd(k[1:-1] / span) / span)
        phase = rng.uniform(0.0, 2.0 * math.pi, k.size)
        z = np.fft.irfft(0.5 * n * amplitude * np.exp(1j * phase), n)
        return Profile(tuple(start + dx * np.arange(n)), tuple(z), self.speed_kmh, ends=ends)

    def ar1(self, dt: float) -> tuple[float, float]:
        """Exact discretisation ``zr[k+1] = phi zr[k] + sigma e[k]``, e ~ N(0, 1) (w = 2)."""
        self._require_rational("the exact discretisation of the road")
        phi = math.exp(-self.pole * dt)
        sigma = self.height_std * math.sqrt(1.0 - phi * phi)
        return phi, sigma

    def profile(self, dt: float, n_steps: int, rng: np.random.Generator) -> np.ndarray:
        """One realisation of zr at ``n_steps + 1`` samples, started stationary."""
        phi, sigma = self.ar1(dt)
        e = rng.standard_normal(n_steps + 1)
        z = np.empty(n_steps + 1)
        z[0] = self.height_std * e[0]
        z[1:] = lfilter([1.0], [1.0, -phi], sigma * e[1:], zi=[phi * z[0]])[0]
        return z


Road = Bump | RandomRoad | Profile
