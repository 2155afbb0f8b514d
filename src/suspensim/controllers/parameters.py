"""The description of a controller family's settings: name, units, default, bounds, help."""

from __future__ import annotations

from dataclasses import dataclass

from .._checks import SuspensionError, check_vector

__all__ = ["Parameter", "lqr_weights_parameter"]


@dataclass(frozen=True)
class Parameter:
    """One setting of a controller family, as ``make_controller`` takes it.

    The command line (``--weights``, ``--gains``), the HTTP API's request fields and the
    browser page's form are all built from these descriptions, so a bound or a default is
    written once.

    Parameters
    ----------
    name : str
        The keyword of :func:`~suspensim.controllers.make_controller` (``"weights"``), the
        request field and, with dashes, the command-line option.
    labels : tuple of str
        One label per component, e.g. ``"Ki"``.
    units : tuple of str
        One unit per component (``"1"`` for a pure number).
    default : tuple of float
        The family's default, one value per component.
    minimum, maximum : float
        Bounds of every component, inclusive.
    help : str
        One sentence for a person: what the setting does.

    Examples
    --------
    >>> p = Parameter("gains", ("Kp", "Ki"), ("N s²/m", "N s/m"), (0.0, 1.0), -1e9, 1e9, "")
    >>> p.check([0, 8e4])
    (0.0, 80000.0)
    """

    name: str
    labels: tuple[str, ...]
    units: tuple[str, ...]
    default: tuple[float, ...]
    minimum: float
    maximum: float
    help: str

    def __post_init__(self):
        if not len(self.labels) == len(self.units) == len(self.default):
            raise SuspensionError(f"{self.name}: labels, units and default must have one "
                                  "entry per component", argument="labels")
        self.check(self.default)

    @property
    def size(self) -> int:
        """Number of components."""
        return len(self.labels)

    def check(self, value) -> tuple[float, ...]:
        """``value`` as a tuple of floats, refused unless it has :attr:`size` components
        inside the bounds."""
        numbers = check_vector(self.name, value, self.size)
        for i, x in enumerate(numbers):
            if not self.minimum <= x <= self.maximum:
                raise SuspensionError(
                    f"{self.name}[{i}] ({self.labels[i]}) must be between {self.minimum:g} "
                    f"and {self.maximum:g}; got {x!r}", argument=f"{self.name}[{i}]")
        return numbers

    def describe(self) -> dict:
        """JSON-ready description (the page builds its fields from it)."""
        return {"name": self.name, "labels": list(self.labels), "units": list(self.units),
                "default": list(self.default), "minimum": self.minimum,
                "maximum": self.maximum, "help": self.help}


# J = int q1 SWSc^2 + q2 DTLc^2 + q3 acc^2 + q4 u^2 dt (eq. 10): SWSc and DTLc are pure
# numbers, so q3 is per (m/s^2)^2 and q4 per N^2
_WEIGHT_LABELS = ("q1 (SWSc)", "q2 (DTLc)", "q3 (acc.)", "q4 (force)")
_WEIGHT_UNITS = ("1", "1", "s⁴/m²", "1/N²")


def lqr_weights_parameter(default, help: str) -> Parameter:
    """The weights q1..q4 of eq. 10, with a family's default and what they weigh in it."""
    return Parameter("weights", _WEIGHT_LABELS, _WEIGHT_UNITS, tuple(float(x) for x in default),
                     0.0, 1e12, help)

