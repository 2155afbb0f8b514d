"""The measured outputs (eq. 6-7) and the noise of the sensors that measure them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_nonnegative, renamed_fields

__all__ = ["SensorNoise", "DEFAULT_NOISE", "NO_NOISE"]


@renamed_fields(travel_std="travel_noise", acc_std="acc_noise")
@dataclass(frozen=True)
class SensorNoise:
    """White Gaussian noise on each sensor, one independent sample per time step.

    Parameters
    ----------
    travel_noise : float
        Standard deviation of the suspension-travel sensor, m. Default 0.1 mm: a
        12-bit ride-height sensor over +-100 mm has a 0.05 mm step, plus analogue noise.
    acc_noise : float
        Standard deviation of the body accelerometer, m/s^2. Default 0.03 m/s^2: an
        automotive MEMS accelerometer with 150 ug/sqrt(Hz) noise density read at 1 kHz
        (500 Hz bandwidth): 150e-6 * 9.81 * sqrt(500) = 0.033 m/s^2.
    enabled : bool
        False switches the noise off (the standard deviations are kept for reference).

    Examples
    --------
    >>> SensorNoise().std
    (0.0001, 0.03)
    >>> SensorNoise(enabled=False).std
    (0.0, 0.0)
    """

    travel_noise: float = 1e-4
    acc_noise: float = 0.03
    enabled: bool = True

    def __post_init__(self):
        object.__setattr__(self, "travel_noise",
                           check_nonnegative("travel_noise", self.travel_noise))
        object.__setattr__(self, "acc_noise", check_nonnegative("acc_noise", self.acc_noise))

    @property
    def std(self) -> tuple[float, float]:
        """Standard deviations in force, in the order of ``ys`` (travel, acceleration)."""
        if not self.enabled:
            return (0.0, 0.0)
        return (self.travel_noise, self.acc_noise)

    def covariance(self) -> np.ndarray:
        return np.diag(np.square(self.std))

    def off(self) -> SensorNoise:
        return SensorNoise(self.travel_noise, self.acc_noise, enabled=False)


DEFAULT_NOISE = SensorNoise()
NO_NOISE = SensorNoise(enabled=False)
