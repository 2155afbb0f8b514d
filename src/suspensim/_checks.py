"""Input checks shared by every module: one helper, one kind of message."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "SuspensionError",
    "UnstableDesignError",
    "check_positive",
    "check_nonnegative",
    "check_finite",
    "check_shape",
    "check_choice",
    "check_vector",
    "check_int",
]


class SuspensionError(ValueError):
    """Bad input or an impossible request; the message names the argument."""


class UnstableDesignError(SuspensionError):
    """A controller that does not stabilise the car it is asked to drive."""


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float, refusing NaN, infinities and non-numbers."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SuspensionError(f"{name} must be a number; got {value!r}") from None
    if not math.isfinite(number):
        raise SuspensionError(f"{name} must be finite; got {value!r}")
    return number


def check_positive(name: str, value) -> float:
    number = check_finite(name, value)
    if number <= 0:
        raise SuspensionError(f"{name} must be > 0; got {value!r}")
    return number


def check_nonnegative(name: str, value) -> float:
    number = check_finite(name, value)
    if number < 0:
        raise SuspensionError(f"{name} must be >= 0; got {value!r}")
    return number


def check_int(name: str, value, *, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SuspensionError(f"{name} must be an integer >= {minimum}; got {value!r}")
    if value < minimum:
        raise SuspensionError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def check_choice(name: str, value, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise SuspensionError(
            f"{name} must be one of {', '.join(map(str, allowed))}; got {value!r}"
        )
    return value


def check_shape(name: str, array, shape: tuple[int, ...]) -> np.ndarray:
    """Return ``array`` as a finite float array of exactly ``shape``."""
    arr = np.asarray(array, dtype=float)
    if arr.shape != tuple(shape):
        raise SuspensionError(
            f"Incompatible dimensions of {name}; expected {tuple(shape)}, found {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise SuspensionError(f"{name} must be finite; got {arr.tolist()!r}")
    return arr


def check_vector(name: str, values, length: int) -> tuple[float, ...]:
    """A sequence of ``length`` finite numbers, as a tuple of floats."""
    try:
        items = list(values)
    except TypeError:
        raise SuspensionError(f"{name} must be {length} numbers; got {values!r}") from None
    if len(items) != length:
        raise SuspensionError(f"{name} must be {length} numbers; got {len(items)} ({values!r})")
    return tuple(check_finite(f"{name}[{i}]", v) for i, v in enumerate(items))
